"""pendulum.simulation._cache: compiled C is built once, verified before loading, rebuilt when damaged.

A tiny generated function, f(x) = x**2 + 1, stands in for the integrator so that a build takes a
fraction of a second.  The compiler is a wrapper around the system compiler that appends one line
per call to the file named by $PENDULUM_TEST_COMPILER_CALLS, so that the tests count compilations
without looking inside the module.  Damage that used to kill the interpreter is tried in a child
process, whose exit status is the evidence.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import pytest

from pendulum.errors import PendulumError
from pendulum.simulation import _cache as cache

ROOT = Path(__file__).resolve().parents[1]
SYSTEM_COMPILER = cache.find_compiler()

pytestmark = pytest.mark.skipif(SYSTEM_COMPILER is None, reason="needs a C compiler (gcc or cc)")

# A child process: load f from the cache named by the environment, evaluate it at 3, and print the
# value and the number of warnings raised (the source and compiler come as arguments).
CHILD = """
import sys, warnings
from pathlib import Path
from pendulum.simulation._cache import library_path, load_function
source, compiler = Path(sys.argv[1]).read_text(), sys.argv[2]
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    f = load_function("f", source, compiler)
print(float(f(3.0)), len(caught), library_path("f", source, compiler))
for warning in caught:
    print(warning.message, file=sys.stderr)
"""


def generated_source(name: str, expression) -> str:
    x = ca.SX.sym("x")
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    generator.add(ca.Function(name, [x], [expression(x)]))
    return generator.dump()


SOURCE = generated_source("f", lambda x: x**2 + 1)


@pytest.fixture(scope="module")
def compiler(tmp_path_factory) -> str:
    """The system compiler behind a wrapper that logs each call."""
    wrapper = tmp_path_factory.mktemp("bin") / "counting-cc"
    wrapper.write_text(
        f'#!/bin/sh\necho "$*" >> "${{PENDULUM_TEST_COMPILER_CALLS:-/dev/null}}"\nexec "{SYSTEM_COMPILER}" "$@"\n'
    )
    wrapper.chmod(0o755)
    return str(wrapper)


@pytest.fixture
def calls(tmp_path, monkeypatch):
    """Number of compiler calls so far (in this process and its children) in this test."""
    log = tmp_path / "compiler-calls.log"
    monkeypatch.setenv("PENDULUM_TEST_COMPILER_CALLS", str(log))
    return lambda: len(log.read_text().splitlines()) if log.exists() else 0


@pytest.fixture
def cache_path(tmp_path, monkeypatch) -> Path:
    directory = tmp_path / "cache"
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(directory))
    return directory


@pytest.fixture(scope="module")
def good_entry(tmp_path_factory, compiler) -> dict[str, bytes]:
    """File name -> bytes of a good cache entry for SOURCE, built once for the module."""
    directory = tmp_path_factory.mktemp("template")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PENDULUM_CACHE_DIR", str(directory))
        cache.load_function("f", SOURCE, compiler)
        library = cache.library_path("f", SOURCE, compiler)
    return {path.name: path.read_bytes() for path in (library, library.with_name(library.name + ".json"))}


def install(entry: dict[str, bytes], directory: Path) -> Path:
    """Copy a cache entry into ``directory``; return the path of its library."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, data in entry.items():
        (directory / name).write_bytes(data)
    return directory / next(name for name in entry if name.endswith(".so"))


def start_child(source_file: Path, compiler: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", CHILD, str(source_file), compiler],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def run_child(source_file: Path, compiler: str) -> subprocess.CompletedProcess:
    child = start_child(source_file, compiler)
    out, err = child.communicate(timeout=120)
    return subprocess.CompletedProcess(child.args, child.returncode, out, err)


def assert_entry_is_whole(library: Path) -> None:
    record = json.loads(library.with_name(library.name + ".json").read_text())
    data = library.read_bytes()
    assert record == {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def test_fresh_cache_compiles_the_source_loads_it_and_it_evaluates_x_squared_plus_one(cache_path, compiler, calls):
    f = cache.load_function("f", SOURCE, compiler)
    assert [float(f(x)) for x in (0.0, 3.0, -0.5)] == [1.0, 10.0, 1.25]
    library = cache.library_path("f", SOURCE, compiler)
    assert library.parent == cache_path and calls() == 1
    assert_entry_is_whole(library)
    assert not [p for p in cache_path.iterdir() if p.name.startswith(".build-")]  # build dir removed


def test_library_name_is_the_name_and_16_hex_digits_of_source_compiler_flags_and_casadi_version(cache_path):
    key = "\0".join([SOURCE, "gcc", *cache.CFLAGS, ca.__version__]).encode()
    assert cache.library_path("f", SOURCE, "gcc") == cache_path / f"f_{hashlib.sha256(key).hexdigest()[:16]}.so"
    assert cache.library_path("f", SOURCE, "cc") != cache.library_path("f", SOURCE, "gcc")


def test_second_load_in_this_process_or_in_a_new_one_does_not_recompile(cache_path, compiler, calls, tmp_path):
    first = cache.load_function("f", SOURCE, compiler)
    assert cache.load_function("f", SOURCE, compiler) is first and calls() == 1
    source_file = tmp_path / "f.c.txt"
    source_file.write_text(SOURCE)
    child = run_child(source_file, compiler)
    assert child.returncode == 0, child.stderr
    assert child.stdout.split()[:2] == ["10.0", "0"] and calls() == 1


def _empty(library: Path) -> None:
    library.write_bytes(b"")


def _random(library: Path) -> None:
    library.write_bytes(os.urandom(library.stat().st_size))


def _no_checksum(library: Path) -> None:
    library.with_name(library.name + ".json").unlink()


def _garbage_with_a_matching_checksum(library: Path) -> None:
    # What a library built for another machine looks like: whole, but refused by the loader.
    data = os.urandom(20000)
    library.write_bytes(data)
    library.with_name(library.name + ".json").write_text(
        json.dumps({"size": len(data), "sha256": hashlib.sha256(data).hexdigest()})
    )


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (_empty, "0 bytes"),
        (_random, "SHA-256"),
        (_no_checksum, "checksum file"),
        (_garbage_with_a_matching_checksum, "casadi.external cannot load it"),
    ],
)
def test_damaged_entry_gives_one_warning_and_is_rebuilt(damage, reason, good_entry, cache_path, compiler, calls):
    # Damage that casadi.external survives (an error, not a signal): tried in this process.
    library = install(good_entry, cache_path)
    damage(library)
    with pytest.warns(RuntimeWarning) as record:
        f = cache.load_function("f", SOURCE, compiler)
    assert len(record) == 1
    message = str(record[0].message)
    assert str(library) in message and "rebuilding" in message and reason in message and "\n" not in message
    assert float(f(3.0)) == 10.0 and calls() == 1
    assert_entry_is_whole(library)


def test_truncated_library_used_to_kill_the_interpreter_and_now_is_rebuilt_in_a_process_that_survives(
    good_entry, cache_path, compiler, calls, tmp_path
):
    library = install(good_entry, cache_path)
    assert library.stat().st_size > 4096
    os.truncate(library, 4096)  # as `truncate -s 4096` in the report

    # The damage is real: handed straight to casadi.external, it kills the process (with glibc: SIGBUS,
    # returncode -7, the reported exit status 135; other loaders may refuse it with an error instead).
    bare = tmp_path / "bare.so"
    shutil.copyfile(library, bare)
    naive = subprocess.run(
        [sys.executable, "-c", f"import casadi; casadi.external('f', {str(bare)!r})"], capture_output=True, timeout=120
    )
    assert naive.returncode != 0

    source_file = tmp_path / "f.c.txt"
    source_file.write_text(SOURCE)
    child = run_child(source_file, compiler)
    assert child.returncode == 0, child.stderr
    value, warnings_raised, path = child.stdout.split()
    assert (value, warnings_raised, path) == ("10.0", "1", str(library))
    assert "4096 bytes" in child.stderr and "rebuilding" in child.stderr and calls() == 1
    assert_entry_is_whole(library)
    again = run_child(source_file, compiler)  # and the next run finds a good entry
    assert again.returncode == 0 and again.stdout.split()[:2] == ["10.0", "0"] and calls() == 1


def test_uncreatable_cache_dir_falls_back_to_a_private_directory_with_one_warning(tmp_path, monkeypatch, compiler):
    blocker = tmp_path / "file"
    blocker.write_text("a regular file: nothing can be created below it, not even by root")
    configured = blocker / "cache"
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(configured))
    cube_source = generated_source("cube", lambda x: x**3)
    with pytest.warns(RuntimeWarning) as record:
        f = cache.load_function("f", SOURCE, compiler)
        cube = cache.load_function("cube", cube_source, compiler)
    assert len(record) == 1
    message = str(record[0].message)
    assert str(configured) in message and "PENDULUM_CACHE_DIR" in message and "\n" not in message
    assert float(f(3.0)) == 10.0 and float(cube(-2.0)) == -8.0
    private = cache.library_path("f", SOURCE, compiler).parent
    assert private.is_dir() and str(private) in message and blocker not in private.parents
    assert_entry_is_whole(cache.library_path("cube", cube_source, compiler))


def test_private_directory_is_removed_when_the_process_exits(tmp_path, monkeypatch, compiler):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(blocker / "cache"))
    source_file = tmp_path / "f.c.txt"
    source_file.write_text(SOURCE)
    child = run_child(source_file, compiler)
    assert child.returncode == 0, child.stderr
    value, warnings_raised, path = child.stdout.split()
    assert (value, warnings_raised) == ("10.0", "1")
    assert not Path(path).parent.exists()


def test_compiler_failure_is_a_one_line_compiler_error_with_the_full_output_kept(cache_path, compiler):
    broken = SOURCE + "\nint broken(void) { return 1 }\n"
    with pytest.raises(cache.CompilerError) as caught:
        cache.load_function("f", broken, compiler)
    message = str(caught.value)
    assert "\n" not in message and "failed to compile f.c" in message and "error" in message
    assert "expected" in caught.value.output and isinstance(caught.value, PendulumError)
    assert not list(cache_path.glob("*.so")) and not list(cache_path.glob("*.json"))


def test_missing_compiler_is_a_one_line_compiler_error(cache_path, tmp_path):
    with pytest.raises(cache.CompilerError, match="cannot run the C compiler") as caught:
        cache.load_function("f", SOURCE, str(tmp_path / "no-such-cc"))
    assert "\n" not in str(caught.value)


def test_function_absent_from_a_fresh_build_is_a_one_line_compiler_error_without_a_rebuild(cache_path, compiler, calls):
    with pytest.raises(cache.CompilerError, match="function 'g' cannot be loaded") as caught:
        cache.load_function("g", SOURCE, compiler)
    assert "\n" not in str(caught.value) and calls() == 1


def test_processes_filling_one_cache_at_once_all_succeed_and_compile_it_once(cache_path, compiler, calls, tmp_path):
    source_file = tmp_path / "f.c.txt"
    source_file.write_text(SOURCE)
    children = [start_child(source_file, compiler) for _ in range(4)]
    results = [(*child.communicate(timeout=120), child.returncode) for child in children]
    assert all(code == 0 and out.split()[:2] == ["10.0", "0"] for out, _, code in results), results
    assert calls() == 1
    assert_entry_is_whole(cache.library_path("f", SOURCE, compiler))


@pytest.mark.skipif(not Path("/proc/locks").exists(), reason="needs Linux /proc/locks to see a process wait")
def test_entry_published_by_another_process_while_waiting_for_the_lock_is_used_not_deleted(
    good_entry, cache_path, compiler, calls, tmp_path
):
    import fcntl

    library = install(good_entry, cache_path)
    library.write_bytes(b"")  # damaged ...
    lock = os.open(f"{library}.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(lock, fcntl.LOCK_EX)  # ... while "another process" (this test) holds the entry's lock
    source_file = tmp_path / "f.c.txt"
    source_file.write_text(SOURCE)
    child = start_child(source_file, compiler)
    try:
        waiter = f":{os.stat(f'{library}.lock').st_ino} "
        deadline = time.monotonic() + 60
        while not any("->" in line and waiter in line for line in Path("/proc/locks").read_text().splitlines()):
            assert child.poll() is None and time.monotonic() < deadline, "the child never waited for the lock"
            time.sleep(0.02)
        # The child found the entry bad and waits; meanwhile a good entry is published, atomically.
        for name, data in good_entry.items():
            (cache_path / f"{name}.new").write_bytes(data)
            os.replace(cache_path / f"{name}.new", cache_path / name)
    finally:
        os.close(lock)
    out, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    assert out.split()[:2] == ["10.0", "0"] and calls() == 0
    assert library.read_bytes() == good_entry[library.name]


def test_name_must_be_a_c_identifier(cache_path, compiler):
    for name in ("", "2f", "f-g", "../f"):
        with pytest.raises(ValueError, match="C identifier"):
            cache.load_function(name, SOURCE, compiler)


def test_cache_dir_honours_pendulum_cache_dir_then_xdg_cache_home_then_home(monkeypatch, tmp_path):
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(tmp_path / "a"))
    assert cache.cache_dir() == tmp_path / "a"
    monkeypatch.delenv("PENDULUM_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "pendulum"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "pendulum"


# --- compiled_library: any C, extra flags, called through ctypes ------------------------------------------

VALUE_SOURCE = "int value(void) { return VALUE; }\n"


def test_compiled_library_builds_c_with_its_flags_once_and_names_the_library_by_them(cache_path, compiler, calls):
    import ctypes

    path = cache.compiled_library("value", VALUE_SOURCE, compiler, ("-DVALUE=7",))
    assert path == cache.library_path("value", VALUE_SOURCE, compiler, ("-DVALUE=7",)) and path.parent == cache_path
    assert_entry_is_whole(path)
    assert ctypes.CDLL(str(path)).value() == 7 and calls() == 1
    other = cache.compiled_library("value", VALUE_SOURCE, compiler, ["-DVALUE=8"])  # other flags: another library
    assert other != path and ctypes.CDLL(str(other)).value() == 8 and calls() == 2
    assert cache.compiled_library("value", VALUE_SOURCE, compiler, ("-DVALUE=7",)) == path and calls() == 2
    key = "\0".join([VALUE_SOURCE, compiler, *cache.CFLAGS, "-DVALUE=7", ca.__version__]).encode()
    assert path.name == f"value_{hashlib.sha256(key).hexdigest()[:16]}.so"


def test_compiled_library_that_the_loader_refuses_gives_one_warning_and_is_rebuilt(
    cache_path, compiler, calls, tmp_path_factory
):
    import ctypes

    with pytest.MonkeyPatch.context() as patch:  # a good entry, built elsewhere (this process maps that file)
        patch.setenv("PENDULUM_CACHE_DIR", str(tmp_path_factory.mktemp("value-template")))
        built = cache.compiled_library("value", VALUE_SOURCE, compiler, ("-DVALUE=3",))
    entry = {p.name: p.read_bytes() for p in (built, built.with_name(built.name + ".json"))}
    library = install(entry, cache_path)
    _garbage_with_a_matching_checksum(library)
    with pytest.warns(RuntimeWarning) as record:
        path = cache.compiled_library("value", VALUE_SOURCE, compiler, ("-DVALUE=3",))
    assert len(record) == 1 and "dynamic loader cannot load it" in str(record[0].message)
    assert path == library and ctypes.CDLL(str(path)).value() == 3 and calls() == 2
    assert_entry_is_whole(path)


def test_compiled_library_with_an_option_the_compiler_refuses_is_a_one_line_compiler_error(cache_path, compiler):
    with pytest.raises(cache.CompilerError, match=r"failed to compile value\.c") as caught:
        cache.compiled_library("value", VALUE_SOURCE, compiler, ("-fno-such-option-at-all",))
    assert "\n" not in str(caught.value) and "no-such-option" in caught.value.output
    assert not list(cache_path.glob("*.so"))


@pytest.mark.parametrize(
    ("flags", "message"), [("-O2", "sequence of compiler options"), (("O2",), "starting with '-'"), ((2,), "'-'")]
)
def test_compiled_library_flags_must_be_a_sequence_of_options(cache_path, compiler, flags, message):
    with pytest.raises(ValueError, match=message):
        cache.compiled_library("value", VALUE_SOURCE, compiler, flags)
