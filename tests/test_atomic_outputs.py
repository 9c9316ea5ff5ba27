"""Nothing lost: a failed or interrupted write leaves the old file whole, and a partial file is refused by name.

Before the fix (issue 17): ``ulimit -f 30`` during ``--save old.nc`` printed 16 h5py tracebacks and
segfaulted, leaving a 30 KB ``old.nc`` that no longer opened; Ctrl-C during ``animate -o old.gif``
left a truncated GIF; ``load`` accepted a partial ``.nc`` with 7 of 8 variables and a zarr store with
deleted chunks (read as fill values); ``--save /sys/x.nc`` failed after the whole study had run; a
study loaded from zarr could not be saved again; 361 animation frames took 409 MB.
"""

import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from pendulum._files import atomic_path, is_temporary, save_figure
from pendulum.cli import main
from pendulum.studies import RunSettings, _io, basin, load, save
from tests.peak_memory import cli_peak_bytes
from tests.processes import sigint_as_a_terminal_gives_it

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture(scope="module")
def study():
    return basin((4, 4), settings=RunSettings(t_final=1.0), progress=False)


def _snapshot(path: Path) -> dict[str, bytes]:
    """Every file under ``path`` (or the file itself) and its bytes."""
    if path.is_file():
        return {path.name: path.read_bytes()}
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def _temporaries(folder: Path) -> list[str]:
    return [name for name in os.listdir(folder) if is_temporary(name) or ".probe-" in name or ".old-" in name]


def _wait_for_temporary(folder: Path, process: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not _temporaries(folder):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no temporary file appeared"
        time.sleep(0.005)


# --- a failed save leaves the old study as it was -----------------------------------------------------


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
@pytest.mark.parametrize("failure", [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt()])
def test_a_save_that_fails_half_way_leaves_the_old_study_whole_and_no_temporary(tmp_path, monkeypatch, study, suffix,
                                                                                failure):  # fmt: skip
    target = tmp_path / f"old{suffix}"
    save(study, target)
    before = _snapshot(target)

    def half_a_write(dataset, path, mark):
        Path(path, "partial" if suffix == ".zarr" else "").write_bytes(b"x" * 1000)  # a file, or one in the store
        raise failure

    monkeypatch.setattr(_io, "_write_netcdf" if suffix == ".nc" else "_write_zarr", half_a_write)
    with pytest.raises(ValueError if isinstance(failure, OSError) else KeyboardInterrupt) as raised:
        save(study.isel(theta0=slice(2)), target)
    if isinstance(failure, OSError):
        assert str(raised.value) == f"cannot write {str(target)!r}: No space left on device"
    assert _snapshot(target) == before
    assert _temporaries(tmp_path) == []
    xr.testing.assert_identical(load(target), study)


def test_a_study_save_past_the_file_size_limit_is_one_line_and_keeps_the_old_file(tmp_path, study):
    # The case: ulimit -f 30 made h5py print 16 tracebacks and segfault (exit 139).
    target = tmp_path / "old.nc"
    save(study, target)
    before = target.read_bytes()
    limit = 30 * 1024
    result = subprocess.run(
        [sys.executable, "-m", "pendulum", "study", "basin", "--grid", "20x20", "--t-final", "1", "--quiet",
         "--save", str(target)],
        capture_output=True, text=True, cwd=tmp_path, env=ENV, timeout=120,
        preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)),
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert result.stderr == f"error: --save: cannot write {str(target)!r}: File too large\n"
    assert target.read_bytes() == before
    assert _temporaries(tmp_path) == []


SYNTHETIC = """
import sys
import numpy as np, xarray as xr
from pendulum.studies import save
n = int(sys.argv[2])
rng = np.random.default_rng(0)
ds = xr.Dataset(coords={"theta0": np.linspace(-3, 3, n), "thetadot0": np.linspace(-3, 3, n)})
ds["status"] = (("theta0", "thetadot0"), np.full((n, n), "converged", dtype="<U10"))
for name in ("swing_up_time", "settling_time", "peak_force", "peak_x", "final_error", "t_stop"):
    ds[name] = (("theta0", "thetadot0"), rng.random((n, n)))
print("saving", flush=True)
try:
    save(ds, sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
except ValueError as error:
    print(f"error: {error}", flush=True)
    sys.exit(2)
"""


def test_a_zarr_save_past_the_file_size_limit_keeps_the_old_store(tmp_path, study):
    target = tmp_path / "old.zarr"
    save(study, target)
    before = _snapshot(target)
    limit = 30 * 1024  # a chunk of 100 x 100 random float64 is 80 kB
    result = subprocess.run(
        [sys.executable, "-c", SYNTHETIC, str(target), "100"],
        capture_output=True, text=True, env=ENV, timeout=120,
        preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)),
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert result.stdout.splitlines()[-1] == f"error: cannot write {str(target)!r}: File too large"
    assert _snapshot(target) == before
    assert _temporaries(tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_ctrl_c_while_a_large_study_is_saved_leaves_the_old_file_and_no_temporary(tmp_path, study, suffix):
    target = tmp_path / f"old{suffix}"
    save(study, target)
    before = _snapshot(target)
    process = subprocess.Popen(
        [sys.executable, "-c", SYNTHETIC, str(target), "1000"],  # about 90 MB: the write takes a second or so
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
        preexec_fn=sigint_as_a_terminal_gives_it,
    )  # fmt: skip
    _wait_for_temporary(tmp_path, process)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert out.splitlines()[-1] == "interrupted" and "Traceback" not in err
    assert _snapshot(target) == before
    assert _temporaries(tmp_path) == []


def test_a_figure_whose_save_fails_half_way_leaves_the_old_figure(tmp_path):
    target = tmp_path / "figure.png"
    target.write_bytes(b"old figure")

    class HalfFigure:
        def savefig(self, path, **options):
            Path(path).write_bytes(b"half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        save_figure(HalfFigure(), target, dpi=50, option="--output")
    assert target.read_bytes() == b"old figure"
    assert os.listdir(tmp_path) == ["figure.png"]


def test_a_directory_swap_puts_the_new_store_in_place_and_removes_the_old(tmp_path):
    target = tmp_path / "store.zarr"
    target.mkdir()
    (target / "old").write_text("old")
    with atomic_path(target, directory=True) as temporary:
        Path(temporary, "new").write_text("new")
    assert os.listdir(target) == ["new"] and os.listdir(tmp_path) == ["store.zarr"]


# --- load refuses a partial or corrupt file by name --------------------------------------------------


def _damaged(kind: str, tmp_path: Path, study) -> Path:
    """A study file damaged as ``kind`` says."""
    path = tmp_path / ("broken.zarr" if kind == "deleted chunk" else "broken.nc")
    if kind == "deleted chunk":
        save(study, path)
        chunks = [p for p in (path / "peak_x").rglob("*") if p.is_file() and p.name != "zarr.json"]
        chunks[0].unlink()
    elif kind == "truncated":
        save(study, tmp_path / "whole.nc")
        data = (tmp_path / "whole.nc").read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "random bytes":
        path.write_bytes(np.random.default_rng(1).bytes(5000))
    elif kind == "missing variable":
        save(study.drop_vars("peak_x"), path)
    elif kind == "no completeness mark":
        study.to_netcdf(path, engine="h5netcdf")  # written whole, but not by save: no mark
    return path


DAMAGE = {
    "truncated": "is not a netCDF file that can be read",
    "empty": "is not a netCDF file that can be read",
    "random bytes": "is not a netCDF file that can be read",
    "missing variable": "is incomplete: no variable 'peak_x' (an interrupted save?)",
    "no completeness mark": "is incomplete: it has no completeness mark 'pendulum_saved'",
    "deleted chunk": "is incomplete: variable 'peak_x' has 0 of its 1 chunks",
}


@pytest.mark.parametrize("kind", DAMAGE)
def test_load_refuses_a_damaged_study_file_in_one_line_naming_it(tmp_path, study, kind):
    path = _damaged(kind, tmp_path, study)
    with pytest.raises(ValueError) as raised:
        load(path)
    message = str(raised.value)
    assert message.startswith(f"study file {str(path)!r} ") and DAMAGE[kind] in message, message
    assert "\n" not in message


@pytest.mark.parametrize("kind", DAMAGE)
def test_study_plot_of_a_damaged_file_exits_2_with_one_line(tmp_path, study, kind, capsys):
    path = _damaged(kind, tmp_path, study)
    assert main(["study", "plot", str(path), "-o", str(tmp_path / "figure.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: study file {str(path)!r}") and DAMAGE[kind] in err
    assert not (tmp_path / "figure.png").exists()


# --- an output path that cannot be written fails before any run ---------------------------------------


def _unwritable(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    (tmp_path / "adir.nc").mkdir()
    (tmp_path / "afile.zarr").write_text("")
    return {
        "/sys": (["--save", "/sys/x.nc"], "--save: cannot write '/sys/x.nc': Permission denied"),
        "read-only directory": (["--save", "/sys/kernel/x.zarr"], "--save: cannot write '/sys/kernel/x.zarr'"),
        "directory as .nc": (["--save", str(tmp_path / "adir.nc")], "is a directory"),
        "file as .zarr": (["--save", str(tmp_path / "afile.zarr")], "is a file, not a directory store"),
        "figure in /sys": (["-o", "/sys/x.png"], "--output: cannot write '/sys/x.png': Permission denied"),
    }


@pytest.mark.parametrize("case", ["/sys", "read-only directory", "directory as .nc", "file as .zarr", "figure in /sys"])
def test_an_unwritable_output_fails_at_once_before_the_study_runs(tmp_path, capsys, case):
    options, message = _unwritable(tmp_path)[case]
    start = time.perf_counter()
    # a 2000 x 2000 grid would run for hours: failing in well under a second shows nothing ran
    assert main(["study", "basin", "--grid", "2000x2000", "--quiet", *options]) == 2
    assert time.perf_counter() - start < 3.0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_a_directory_without_write_permission_is_refused_before_the_study_runs(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into a directory of mode 0o500 (the /sys cases stand in for it)")
    folder = tmp_path / "locked"
    folder.mkdir(mode=0o500)
    assert main(["study", "basin", "--grid", "2000x2000", "--quiet", "--save", str(folder / "x.nc")]) == 2
    assert "Permission denied" in capsys.readouterr().err


def test_animate_to_an_unwritable_place_fails_before_the_simulation(capsys):
    start = time.perf_counter()
    assert main(["animate", "--t-final", "1000", "-o", "/sys/x.gif"]) == 2
    assert time.perf_counter() - start < 3.0
    assert capsys.readouterr().err == "error: --output: cannot write '/sys/x.gif': Permission denied\n"


# --- a study loaded from zarr saves again (item 13) ---------------------------------------------------


@pytest.mark.parametrize("first", [".nc", ".zarr"])
@pytest.mark.parametrize("second", [".nc", ".zarr"])
def test_a_loaded_study_saves_again_identical_in_either_format(tmp_path, study, first, second):
    once = load(save(study, tmp_path / f"once{first}"))
    twice = load(save(once, tmp_path / f"twice{second}"))
    xr.testing.assert_identical(twice, study)
    assert isinstance(twice.attrs["base_state"], np.ndarray)  # zarr gave a list, which netCDF cannot store
    np.testing.assert_array_equal(twice.attrs["base_state"], study.attrs["base_state"])
    assert {k: type(v) for k, v in twice.attrs.items()} == {k: type(v) for k, v in study.attrs.items()}
    assert "pendulum_saved" not in twice.attrs
    assert json.loads(twice.attrs["plane"]) == ["theta0", "thetadot0"]


# --- animations: streamed, atomic, bounded ------------------------------------------------------------


def test_a_streamed_gif_has_every_frame_and_durations_that_add_up_to_the_run(tmp_path):
    import pendulum
    from pendulum.paper import save_animation

    traj = pendulum.simulate([0.01, np.pi, 0, 0], 1.0, n_points=301)
    path = tmp_path / "run.gif"
    frames = save_animation([("law (9)", traj)], str(path), fps=30.0, dpi=30.0)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == len(frames) == 31 and gif.info["loop"] == 0
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
        last = np.asarray(gif.convert("RGB"))
    assert set(durations) == {30, 40} and sum(durations) == 1030  # 31 frames of 1/30 s, in 10 ms units
    assert tuple(last[2, 2]) == (255, 255, 255)  # the background is exactly white on the shared palette
    assert os.listdir(tmp_path) == ["run.gif"]


def test_a_frame_larger_than_the_cap_is_refused_naming_dpi(capsys):
    assert main(["animate", "--t-final", "0.1", "--dpi", "1200", "-o", "/tmp/never-written.gif"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: --dpi 1200 makes frames of ") and "use --dpi " in err
    assert not os.path.exists("/tmp/never-written.gif")


@pytest.mark.slow
def test_ctrl_c_during_animate_leaves_the_old_gif_and_says_so(tmp_path):
    target = tmp_path / "old.gif"
    target.write_bytes(b"GIF89a the old animation")
    process = subprocess.Popen(
        [sys.executable, "-m", "pendulum", "animate", "--t-final", "20", "--dpi", "40", "-o", str(target)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
        preexec_fn=sigint_as_a_terminal_gives_it,
    )  # fmt: skip
    _wait_for_temporary(tmp_path, process)
    time.sleep(0.3)  # some frames written
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert err == f"interrupted; {target} left as it was\n"
    assert target.read_bytes() == b"GIF89a the old animation"
    assert os.listdir(tmp_path) == ["old.gif"]


def _peak_rss_mb(argv: list[str], folder: Path) -> float:
    return cli_peak_bytes(argv, folder, ENV) / 2**20


@pytest.mark.slow
def test_animation_memory_does_not_grow_with_the_number_of_frames(tmp_path):
    # matplotlib's PillowWriter kept every frame (184 kB each at dpi 40): 150 more frames, 28 MB more.
    short = _peak_rss_mb(["animate", "--t-final", "1", "--dpi", "40", "-o", "short.gif"], tmp_path)
    long = _peak_rss_mb(["animate", "--t-final", "6", "--dpi", "40", "-o", "long.gif"], tmp_path)
    with Image.open(tmp_path / "long.gif") as gif:
        assert gif.n_frames == 181
    assert long - short < 15, (short, long)
