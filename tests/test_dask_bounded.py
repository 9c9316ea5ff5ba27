"""Every wait of a study on a cluster is bounded, and each failure is one line that says what happened.

The cluster's failures are real: loopback servers that are not dask schedulers, a ``dask scheduler`` and
a ``dask worker --no-nanny`` started here and killed mid-study, and Ctrl-C sent to the whole process
group of ``pendulum study --workers 1`` as a terminal sends it.
"""

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path

import pytest

pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from pendulum.studies import ClusterError, RunSettings, basin  # noqa: E402
from tests.processes import sigint_as_a_terminal_gives_it  # noqa: E402

DASK = Path(sys.executable).with_name("dask")
STUDY = [sys.executable, "-m", "pendulum", "study", "basin", "--quiet", "--t-final", "30"]


@contextlib.contextmanager
def fake_server(reply: bytes | None, lifetime: float = 30.0):
    """A loopback TCP server: accepts, reads, then sends ``reply`` and closes, or (None) never answers."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.2)
    stop = threading.Event()
    held = []

    def serve():
        end = time.monotonic() + lifetime
        while not stop.is_set() and time.monotonic() < end:
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            held.append(conn)
            if reply is not None:
                conn.settimeout(1.0)
                with contextlib.suppress(OSError):
                    conn.recv(65536)
                    conn.sendall(reply)
                conn.close()
        for conn in held:
            conn.close()
        server.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield server.getsockname()[1]
    finally:
        stop.set()
        thread.join(5)


def run_cli(args, timeout: float):
    start = time.monotonic()
    result = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    return result, time.monotonic() - start


@pytest.mark.parametrize(
    ("reply", "words"),
    [
        (None, "no answer from tcp://127.0.0.1:{port} in 2 s"),
        (
            b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
            "tcp://127.0.0.1:{port} did not answer as a dask scheduler (is it the dashboard's HTTP port?",
        ),
    ],
    ids=["silent", "http-400"],
)
def test_a_server_that_is_not_a_dask_scheduler_fails_in_one_line_within_the_dask_timeout(reply, words):
    with fake_server(reply) as port:
        args = [*STUDY[:-2], "--grid", "3x3", "--t-final", "1"]
        result, elapsed = run_cli([*args, "--dask-scheduler", f"tcp://127.0.0.1:{port}", "--dask-timeout", "2"], 20)
    assert result.returncode == 2
    assert elapsed < 15
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --dask-scheduler: {words.format(port=port)}"), lines
    assert "memory" not in result.stderr


@contextlib.contextmanager
def dask_cluster():
    """``dask scheduler`` on a loopback port and one ``dask worker --no-nanny``; both killed at the end."""
    scheduler = subprocess.Popen(
        [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
        stderr=subprocess.PIPE,
        text=True,
    )
    worker = drain = None
    try:
        address, end = None, time.monotonic() + 30
        while address is None and time.monotonic() < end:
            found = re.search(r"Scheduler at:\s+(tcp://\S+)", scheduler.stderr.readline())
            address = found and found.group(1)
        assert address, "the dask scheduler did not start in 30 s"
        drain = threading.Thread(target=scheduler.stderr.read, daemon=True)  # its log, so that it never blocks
        drain.start()
        worker = subprocess.Popen(
            [str(DASK), "worker", address, "--no-nanny", "--nthreads", "1", "--no-dashboard"],
            stderr=subprocess.DEVNULL,
        )
        yield address, scheduler, worker
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.kill()
                process.wait(10)
        if drain is not None:
            drain.join(10)
        scheduler.stderr.close()


def wait_until_busy(process: psutil.Process, cpu_seconds: float, timeout: float = 40.0) -> None:
    """Until ``process`` has used ``cpu_seconds`` of CPU (past its imports: simulating)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        times = process.cpu_times()
        if times.user + times.system >= cpu_seconds:
            return
        time.sleep(0.2)
    raise AssertionError(f"process {process.pid} did not start simulating in {timeout} s")


@pytest.mark.parametrize(
    ("victim", "words", "bound"),
    [
        ("worker", "has had no workers for 2 s", 12.0),  # the grace shortened through dask's config
        ("scheduler", "lost the connection to the dask scheduler at", 15.0),
    ],
)
def test_a_cluster_that_loses_its_workers_or_scheduler_mid_study_fails_in_one_line(victim, words, bound):
    with dask_cluster() as (address, scheduler, worker):
        cli = subprocess.Popen(
            [*STUDY, "--grid", "101x101", "--dask-scheduler", address],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "DASK_PENDULUM__NO_WORKERS_GRACE": "2"},
        )
        try:
            wait_until_busy(psutil.Process(worker.pid), 1.0)
            (worker if victim == "worker" else scheduler).kill()
            killed = time.monotonic()
            _, stderr = cli.communicate(timeout=bound + 20)
            elapsed = time.monotonic() - killed
        finally:
            cli.kill()
    assert cli.returncode == 1
    assert elapsed < bound
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0] and address in lines[0], stderr


def test_ctrl_c_with_workers_shuts_the_local_cluster_down_and_exits_130_without_tracebacks():
    cli = subprocess.Popen(
        [*STUDY, "--grid", "201x201", "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's foreground job
        preexec_fn=sigint_as_a_terminal_gives_it,
    )
    try:
        parent = psutil.Process(cli.pid)
        end = time.monotonic() + 40
        workers = []
        while not workers and time.monotonic() < end:
            workers = [p for p in parent.children() if "spawn_main" in " ".join(p.cmdline())]
            time.sleep(0.2)
        assert workers, "no worker process started in 40 s"
        wait_until_busy(workers[0], 3.0)
        os.killpg(cli.pid, signal.SIGINT)  # Ctrl-C: the whole group, workers included
        _, stderr = cli.communicate(timeout=30)
    finally:
        cli.kill()
    assert cli.returncode == 130
    assert "Traceback" not in stderr
    assert stderr.strip().splitlines() == ["interrupted; the local dask cluster was shut down"]
    assert not any(worker.is_running() and worker.status() != psutil.STATUS_ZOMBIE for worker in workers)


class SilentExecutor(Executor):
    """An executor that takes every chunk and never runs it: a cluster that has gone quiet."""

    def submit(self, fn, /, *args, **kwargs):
        return Future()


def test_an_executor_that_gives_no_result_within_chunk_timeout_fails_the_study_naming_the_chunk():
    start = time.monotonic()
    with pytest.raises(ClusterError, match=r"no result from the executor for chunk 0 \(of 2\) in 0.5 s"):
        settings = RunSettings(t_final=30.0, chunk_size=8)
        basin((4, 4), settings=settings, executor=SilentExecutor(), chunk_timeout=0.5, progress=False)
    assert time.monotonic() - start < 5


def test_a_thread_pool_executor_gives_the_same_study_as_this_process():
    with ThreadPoolExecutor(2) as executor:
        pooled = basin((4, 4), settings=RunSettings(t_final=10.0, chunk_size=5), executor=executor, progress=False)
    local = basin((4, 4), settings=RunSettings(t_final=10.0, chunk_size=5), progress=False)
    assert pooled.identical(local)
