#!/usr/bin/env python3
"""The Python package's costs, measured (needs the peri package, dask[distributed]):

1. Python over the command line: `peri.design_map` against `peri map --format csv` on the same
   4096 designs (64 × 64, as designed), best of --runs, both on every core.
2. A robust map of 262 144 evaluations (64 × 64 designs × 63 samples + each design's nominal)
   on a local Dask cluster with 1 and with 2 worker processes (one thread each), started here
   on 127.0.0.1: wall times, speed-up and the per-task overhead (wall × workers − Σ task
   compute) / tasks.

Usage: python benches/python_dask.py [--peri target/release/peri] [--runs 3] [--quick]
"""

from __future__ import annotations

import argparse
import subprocess
import time

import numpy as np

import peri
import peri.distributed as pdist

X, Y = "bellows.stiffness_n_per_m", "feet.mu"


def overhead(exe: str, runs: int) -> None:
    xs, ys = peri.axis_values(X, 64), peri.axis_values(Y, 64)
    cli, py = [], []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run([exe, "map", "--steps", "64,64", "--format", "csv"], check=True,
                       capture_output=True)
        cli.append(time.perf_counter() - t)
        t = time.perf_counter()
        m = peri.design_map(None, X, xs, Y, ys)
        peri.map_csv(m, False)
        py.append(time.perf_counter() - t)
    print(f"4096 designs as designed: peri map {min(cli):.3f} s, Python {min(py):.3f} s "
          f"(best of {runs}): overhead {100 * (min(py) / min(cli) - 1):+.1f} %")


def cluster_run(workers: int, n: int, samples: int) -> tuple[float, list]:
    from distributed import Client, LocalCluster

    xs, ys = peri.axis_values(X, n), peri.axis_values(Y, n)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cl, Client(cl) as c:
        c.run(lambda: __import__("peri"))  # every worker imports peri before the clock starts
        timings: list = []
        t = time.perf_counter()
        pdist.design_map(None, X, xs, Y, ys, samples=samples, stat="mean", client=c,
                         timings=timings)
        return time.perf_counter() - t, timings


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--peri", default="target/release/peri")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="16 × 16 designs instead of 64 × 64")
    a = ap.parse_args()
    overhead(a.peri, a.runs)
    n, samples = (16, 63) if a.quick else (64, 63)
    evaluations = n * n * (samples + 1)
    walls = {}
    for workers in (1, 2):
        wall, timings = cluster_run(workers, n, samples)
        compute = sum(s for _, _, s in timings)
        per_task = (wall * workers - compute) / len(timings)
        walls[workers] = wall
        print(f"robust map, {evaluations} evaluations, {workers} worker process(es): {wall:.1f} s, "
              f"{len(timings)} tasks of {np.median([hi - lo for lo, hi, _ in timings]):.0f} designs, "
              f"{compute / evaluations * 1e6:.0f} µs per evaluation on a worker, "
              f"overhead {per_task * 1e3:.1f} ms per task")
    print(f"speed-up 1 → 2 workers: {walls[1] / walls[2]:.2f}×")


if __name__ == "__main__":
    main()
