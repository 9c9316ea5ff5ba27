"""``pendulum plot region|rootlocus``: files written, errors one line with exit status 2."""

import subprocess
import sys

import pytest

from pendulum.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


def test_region_writes_a_png(tmp_path, capsys):
    out = tmp_path / "region.png"
    assert (
        main(
            [
                "plot",
                "region",
                "--x",
                "k2",
                "--y",
                "k4",
                "--fix",
                "k1=2,k3=6",
                "--params",
                "M=1,m=1,l=0.3",
                "--resolution",
                "31",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.read_bytes()[:8] == PNG
    assert capsys.readouterr().out.strip() == f"wrote {out}"


def test_rootlocus_writes_a_pdf(tmp_path):
    out = tmp_path / "locus.pdf"
    assert main(["plot", "rootlocus", "--gain", "k4", "--range", "1:300", "--points", "50", "-o", str(out)]) == 0
    assert out.read_bytes()[:5] == b"%PDF-"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["region", "--x", "k2", "--y", "k2"], "--x and --y must be different"),
        (["region", "--xlim", "5:1"], "--xlim: expected low:high"),
        (["region", "--fix", "k9=1"], "--fix: unknown name 'k9'"),
        (["region", "--x", "c"], "invalid choice"),
        (["rootlocus", "--range", "a:b"], "--range: expected low:high"),
        (["rootlocus", "--points", "1"], "--points must be from 2 to 100000"),
        (["region", "--resolution", "2"], "resolution must be an integer from 3 to"),
    ],
)
def test_bad_options_give_one_line_and_exit_status_2(tmp_path, capsys, argv, message):
    assert main(["plot", *argv, "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_real_process_reports_an_unwritable_output_without_traceback(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pendulum",
            "plot",
            "rootlocus",
            "--points",
            "20",
            "-o",
            str(tmp_path / "missing" / "x.png"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith("error: -o/--output: the directory")
