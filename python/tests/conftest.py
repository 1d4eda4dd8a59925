"""Shared fixtures: the `peri` command line (to compare with) and a real Dask cluster on
127.0.0.1 (a scheduler and two worker processes, started and stopped here)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def missing(what: str) -> None:
    """A tool a test needs is missing: the test fails in CI and is skipped, loudly, elsewhere."""
    if os.environ.get("CI"):
        pytest.fail(f"{what} is missing (CI requires it)")
    print(f"\nSKIPPED: {what} is missing", file=sys.stderr)
    pytest.skip(f"{what} is missing")


@pytest.fixture(scope="session")
def peri_bin() -> str:
    exe = os.environ.get("PERI_BIN", str(ROOT / "target" / "release" / "peri"))
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        missing(f"the peri command line ({exe}; build it with `cargo build --release`)")
    return exe


def run_cli(exe: str, *args: str) -> str:
    out = subprocess.run([exe, *args], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return out.stdout


class Cluster:
    """A scheduler and worker processes on 127.0.0.1, each `dask` command a process of its own."""

    def __init__(self, tmp: Path, workers: int = 2, threads: int = 1):
        dask = shutil.which("dask", path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
        if dask is None:
            missing("dask (pip install 'dask[distributed]')")
        self.dask = dask
        self.tmp = tmp
        self.file = tmp / "scheduler.json"
        self.logs = []
        self.scheduler = self._start(
            "scheduler", [dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                          "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(self.file)]
        )
        deadline = time.monotonic() + 60
        while not self.file.exists():
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                raise RuntimeError(f"the Dask scheduler did not start: {self.log('scheduler')}")
            time.sleep(0.1)
        import json

        self.address = json.loads(self.file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:"), self.address
        self.workers = [self.add_worker(threads) for _ in range(workers)]
        from distributed import Client

        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(workers, timeout=60)

    def _start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        log = open(self.tmp / f"{name}-{len(self.logs)}.log", "w")
        self.logs.append(log)
        env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)

    def add_worker(self, threads: int = 1) -> subprocess.Popen:
        # No nanny: killing the worker process kills the worker (nothing restarts it).
        return self._start("worker", [self.dask, "worker", "--scheduler-file", str(self.file),
                                      "--host", "127.0.0.1", "--nthreads", str(threads),
                                      "--no-nanny", "--dashboard-address", "127.0.0.1:0"])

    def log(self, name: str) -> str:
        return "\n".join(p.read_text()[-2000:] for p in sorted(self.tmp.glob(f"{name}-*.log")))

    def close(self) -> None:
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        for log in self.logs:
            log.close()


@pytest.fixture
def cluster(tmp_path: Path):
    c = Cluster(tmp_path)
    try:
        yield c
    finally:
        c.close()
