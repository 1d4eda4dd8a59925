#!/usr/bin/env python3
"""A design study of Peri from Python: the trade-off between forward travel D and turning
curvature κ over the bellows stiffness k_b, as designed and as built (the P10–P90 band of each
design's fabrication scatter), the Pareto-optimal stiffnesses marked; then the same study on a
local Dask cluster (a scheduler and two worker processes on 127.0.0.1), which must give the
same numbers bit for bit.

    python examples/design_study.py --out study/      # writes study/bellows.png, bellows.csv

Needs the peri package (pip install ./python), matplotlib and dask[distributed].
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def study(values: np.ndarray, samples: int, **cluster):
    import peri
    import peri.distributed as pdist

    key = "bellows.stiffness_n_per_m"
    sweep = pdist.sweep if cluster else peri.sweep
    nominal = sweep(peri.Design(), key, values, **cluster)
    built = sweep(peri.Design(), key, values, samples=samples, stat="mean", **cluster)
    return nominal, built


def plot(values, nominal, built, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_d, ax_k, ax_f) = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, key, label in ((ax_d, "forward_mm", "forward travel D per cycle (mm)"),
                           (ax_k, "curvature_per_m", "turning curvature κ (1/m)")):
        ax.fill_between(values, built[f"{key}_p10"], built[f"{key}_p90"], color="tab:blue",
                        alpha=0.2, label="as built, P10–P90")
        ax.plot(values, built[key], color="tab:blue", label="as built, mean")
        ax.plot(values, nominal[key], color="black", lw=1, ls="--", label="as designed")
        ax.set_xlabel("bellows stiffness k_b (N/m)")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    front = built["pareto"]
    sc = ax_f.scatter(built["forward_mm"], built["curvature_per_m"], c=values, cmap="viridis", s=12)
    fig.colorbar(sc, ax=ax_f, label="k_b (N/m)")
    ax_f.scatter(built["forward_mm"][front], built["curvature_per_m"][front], facecolors="none",
                 edgecolors="red", s=60, label="Pareto-optimal (mean as built)")
    ax_f.set_xlabel("mean D as built (mm)")
    ax_f.set_ylabel("mean κ as built (1/m)")
    ax_f.legend(fontsize=8)
    fig.suptitle("Peri: bellows stiffness, as designed and as built")
    fig.savefig(path, dpi=100)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="design-study", help="folder for bellows.png and bellows.csv")
    ap.add_argument("--designs", type=int, default=64, help="bellows stiffnesses over 0–50 N/m")
    ap.add_argument("--samples", type=int, default=64, help="tolerance samples per design")
    ap.add_argument("--no-cluster", action="store_true", help="skip the Dask half")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    values = np.linspace(0.0, 50.0, a.designs)

    t = time.monotonic()
    nominal, built = study(values, a.samples)
    print(f"local: {a.designs} designs × {a.samples} samples in {time.monotonic() - t:.1f} s")
    best = values[built["pareto"]]
    print("Pareto-optimal k_b as built (N/m):", ", ".join(f"{v:.1f}" for v in best))
    plot(values, nominal, built, os.path.join(a.out, "bellows.png"))
    with open(os.path.join(a.out, "bellows.csv"), "w", encoding="utf-8") as f:
        cols = ["forward_mm", "forward_mm_p10", "forward_mm_p90", "curvature_per_m",
                "curvature_per_m_p10", "curvature_per_m_p90", "p_stall", "pareto"]
        f.write("k_b_n_per_m,nominal_forward_mm,nominal_curvature_per_m," + ",".join(cols) + "\n")
        for i, v in enumerate(values):
            row = [v, nominal["forward_mm"][i], nominal["curvature_per_m"][i]] + [built[c][i] for c in cols]
            f.write(",".join(repr(bool(x)) if isinstance(x, np.bool_) else repr(float(x)) for x in row) + "\n")
    print(f"wrote {a.out}/bellows.png and {a.out}/bellows.csv")
    if a.no_cluster:
        return 0

    from distributed import Client, LocalCluster

    t = time.monotonic()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = study(values, a.samples, client=client)
    print(f"Dask, 2 worker processes: the same study in {time.monotonic() - t:.1f} s")
    for local_part, remote_part in zip((nominal, built), remote):
        for k, v in local_part.items():
            if k == "error":
                same = v == remote_part[k]
            else:
                same = np.array_equal(np.asarray(v), np.asarray(remote_part[k]), equal_nan=True)
            if not same:
                print(f"the cluster's {k} differs from the local one", file=sys.stderr)
                return 1
    print("the cluster's results equal the local ones bit for bit")
    return 0


if __name__ == "__main__":
    sys.exit(main())
