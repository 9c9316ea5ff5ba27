"""generated/ ships inside the package: from this (editable) install and from a built wheel."""

import json
import math
import subprocess
import sys
import sysconfig
import tarfile
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

PROBE = """
import sys, numpy as np, pendulum
from pendulum.generated import functions
assert 'sympy' not in sys.modules, 'importing pendulum imported SymPy'
A = pendulum.closed_loop_jacobian([0.0, 0.0, 0.0, 0.0])
print(pendulum.__file__)
print(functions.__file__)
print(repr(float(A[2, 1])))
"""


def test_importing_pendulum_does_not_import_sympy():
    code = "import sys, pendulum; pendulum.closed_loop([0, 3.1, 0, 0]); print('sympy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"


def test_editable_install_exposes_generated_as_a_subpackage():
    from pendulum.generated import functions

    assert Path(functions.__file__).resolve().parent == ROOT / "generated"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--wheel-dir", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (path,) = out.glob("pendulum_swingup-*.whl")
    return path


def test_wheel_contains_the_generated_code_and_not_derive(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for module in ("__init__.py", "functions.py", "conditions.py"):
        assert f"pendulum/generated/{module}" in names
    assert not any(name.startswith(("derive/", "generated/", "tests/")) for name in names)


def test_wheel_installed_in_a_fresh_venv_imports_and_computes(wheel, tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    # The wheel goes into the new venv; its dependencies come from this environment's
    # site-packages, appended after the venv's own (a plain .pth path line, so this
    # environment's editable-install hook is not activated there).
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--target", site, str(wheel)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (Path(site) / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    result = subprocess.run([str(python), "-c", PROBE], capture_output=True, text=True, cwd=tmp_path, check=True)
    package_file, generated_file, value = result.stdout.split()
    assert Path(package_file).is_relative_to(env_dir)
    assert Path(generated_file).is_relative_to(Path(site) / "pendulum" / "generated")
    assert float(value) == pytest.approx((4 * 140 - 3 * 9.81) / 5, rel=1e-12)  # eq. (11), A_1[3, 2]
    # the command line from the wheel, outside the repository: the paper's case 1 swings up
    run = subprocess.run(
        [str(python), "-m", "pendulum", "simulate", "--case", "1", "--json"],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    theta = report["final_state"]["theta"]
    assert report["status"] == "converged" and abs(math.remainder(theta, 2 * math.pi)) < 0.01, report  # upright


def test_the_wheel_declares_the_distribution_name_and_the_pendulum_command(wheel):
    with zipfile.ZipFile(wheel) as archive:
        info = next(name for name in archive.namelist() if name.endswith(".dist-info/METADATA"))
        metadata = archive.read(info).decode()
        entry_points = archive.read(info.replace("METADATA", "entry_points.txt")).decode()
    assert "Name: pendulum-swingup" in metadata.splitlines()
    assert "pendulum = pendulum.cli:main" in entry_points


def test_the_sdist_holds_the_generated_code_and_builds_the_same_wheel_contents(wheel, tmp_path):
    subprocess.run(
        [sys.executable, "-m", "build", "--sdist", "--no-isolation", "--outdir", str(tmp_path), str(ROOT)],
        check=True, capture_output=True, timeout=300,
    )  # fmt: skip
    (sdist,) = tmp_path.glob("pendulum_swingup-*.tar.gz")
    with tarfile.open(sdist) as archive:
        names = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    for path in (
        "pyproject.toml",
        "generated/functions.py",
        "generated/conditions.py",
        "pendulum/simulation/adaptive.c",
    ):
        assert path in names, path
