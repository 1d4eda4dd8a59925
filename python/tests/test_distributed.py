"""Design studies on a real Dask cluster on 127.0.0.1 (a scheduler and two worker processes):
the same results as a local run, bit for bit, also when a worker dies mid-run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import peri
import peri.distributed as pdist
from conftest import run_cli


def assert_same(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for k in a:
        if k == "error":
            assert a[k] == b[k]
        else:
            assert np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=True), k


XS = peri.axis_values("bellows.stiffness_n_per_m", 6, (0.0, 50.0))
YS = peri.axis_values("feet.mu", 5, (0.2, 0.8))


def test_robust_map_on_the_cluster_equals_local(cluster):
    local = peri.design_map(None, "bellows.stiffness_n_per_m", XS, "feet.mu", YS, samples=8, stat="mean")
    seen = []
    remote = pdist.design_map(
        None, "bellows.stiffness_n_per_m", XS, "feet.mu", YS, samples=8, stat="mean",
        address=cluster.address, task_seconds=0.05, progress=lambda d, n: seen.append((d, n)),
    )
    assert_same(local, remote)
    assert seen[-1] == (30, 30) and len(seen) > 2  # several tasks, progress as they finished


def test_nominal_batch_with_bad_rows_equals_local(cluster):
    designs = {"feet.mu": np.array([0.3, -1.0, 0.5, 0.7, 5.0, 0.2])}
    local = peri.evaluate(designs)
    remote = pdist.evaluate(designs, address=cluster.address, task_seconds=1e-4)
    assert_same(local, remote)
    assert remote["ok"].tolist() == [True, False, True, True, False, True]


def test_a_killed_worker_does_not_change_the_map(cluster):
    xs = peri.axis_values("bellows.stiffness_n_per_m", 8, (0.0, 50.0))
    local = peri.design_map(None, "bellows.stiffness_n_per_m", xs, "feet.mu", YS, samples=16, stat="p10")
    killed = threading.Event()

    def kill_one(done: int, n: int) -> None:
        # After the first results, while most tasks are still queued or running.
        if not killed.is_set() and done > 0:
            victim = cluster.workers[0]
            os.killpg(victim.pid, signal.SIGKILL)
            victim.wait()
            killed.set()

    remote = pdist.design_map(
        None, "bellows.stiffness_n_per_m", xs, "feet.mu", YS, samples=16, stat="p10",
        address=cluster.address, task_seconds=0.1, progress=kill_one,
    )
    assert killed.is_set() and cluster.workers[0].poll() is not None
    assert_same(local, remote)


def test_command_line_map_equals_peri_map(cluster, peri_bin, tmp_path):
    out = tmp_path / "map.csv"
    args = ["--x-range", "0:50", "--y-range", "0.2:0.8", "--steps", "4,3", "--samples", "4"]
    p = subprocess.run(
        [sys.executable, "-m", "peri.distributed", "map", *args, "--address", cluster.address,
         "--out", str(out)], capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert out.read_text() == run_cli(peri_bin, "map", *args, "--format", "csv")
    # Bad input: exit 2, the field named, nothing written.
    bad = tmp_path / "bad.csv"
    p = subprocess.run(
        [sys.executable, "-m", "peri.distributed", "map", "--set", "feet.mu=-3", "--address",
         cluster.address, "--out", str(bad)], capture_output=True, text=True, timeout=120,
    )
    assert p.returncode == 2 and "feet.mu" in p.stderr and not bad.exists()


def test_no_cluster_is_a_clear_error():
    with pytest.raises(peri.ParameterError, match="client"):
        pdist.evaluate([peri.Design()])
    with pytest.raises(peri.ParameterError, match="task_seconds"):
        pdist.evaluate([peri.Design()], address="tcp://127.0.0.1:1", task_seconds=0)


def test_a_task_that_keeps_failing_names_its_designs(cluster, monkeypatch):
    def broken(designs, *args):
        raise RuntimeError("this task cannot run here")

    monkeypatch.setattr(pdist, "_run_shard", broken)
    with pytest.raises(peri.PeriError) as e:
        pdist.evaluate({"feet.mu": np.linspace(0.2, 0.8, 10)}, address=cluster.address, retries=1)
    text = str(e.value)
    assert "designs 0..3" in text and "after 1 retries" in text and "cannot run here" in text
