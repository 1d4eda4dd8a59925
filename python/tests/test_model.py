"""The Python surface: designs, the parameter table, gaits, traces, batches, statistics as
built, images and figures — each compared with the command line where it prints the same."""

from __future__ import annotations

import csv
import io
import math
import os
import pickle
import signal
import threading
import time
from decimal import ROUND_HALF_UP, Decimal

import numpy as np
import pytest

import peri
from conftest import missing, run_cli


def r6(v: float) -> float | None:
    """A value as the command line prints it: rounded to 1e-6 half away from zero (Rust's
    `f64::round` of v × 1e6), exactly; None where it prints nothing (not finite)."""
    if not math.isfinite(v):
        return None
    r = float(Decimal(v * 1e6).quantize(Decimal(1), rounding=ROUND_HALF_UP)) / 1e6
    return 0.0 if r == 0 else r


def cli_rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


def cli_float(s: str) -> float | None:
    return None if s == "" else float(s)


# --- Designs and the parameter table


def test_defaults_and_overrides():
    d = peri.Design()
    assert d == peri.Design.from_toml("")
    assert repr(d) == "peri.Design()"
    k = peri.Design(bellows__stiffness_n_per_m=20)
    assert k["bellows.stiffness_n_per_m"] == 20.0
    assert k == peri.Design({"bellows.stiffness_n_per_m": 20.0})
    assert k == d.replace(bellows__stiffness_n_per_m=20)
    assert k != d
    assert k.changed() == ["bellows.stiffness_n_per_m=20"]
    # Tolerances as `--set` takes them.
    t = peri.Design({"tolerance.drive.stiffness_nmm_per_rad": "5%"})
    assert t.tolerances()["drive.stiffness_nmm_per_rad"] != d.tolerances()["drive.stiffness_nmm_per_rad"]


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"feet.mu": -1}, "feet.mu"),
        ({"drive.speed_rpm": float("nan")}, "drive.speed_rpm"),
        ({"bellows.nonsense": 1}, "bellows.nonsense"),
        ({"tolerance.feet.mu": "200%"}, "feet.mu"),
    ],
)
def test_bad_values_name_the_field(overrides, field):
    with pytest.raises(peri.ParameterError) as e:
        peri.Design(overrides)
    assert field in str(e.value)
    assert isinstance(e.value, ValueError)


def test_round_trips():
    d = peri.Design({"drive.stiffness_nmm_per_rad": 13.7 + 1e-9, "feet.mu": 0.3, "tolerance.feet.mu": "4%"})
    assert peri.Design.from_toml(d.to_toml()) == d
    assert peri.Design.from_link(d.to_link()) == d
    assert pickle.loads(pickle.dumps(d)) == d
    assert d.to_link().startswith("http://localhost:8000/#")


def test_parameter_table_is_the_files():
    table = peri.parameters()
    keys = [p["key"] for p in table]
    values = peri.Design().values()
    assert set(values) <= set(keys)
    mu = next(p for p in table if p["key"] == "feet.mu")
    assert mu["symbol"] == "μ" and mu["unit"] == "" and mu["min"] == 0.0 and mu["max"] == 2.0
    assert mu["default"] == values["feet.mu"]
    for p in table:
        assert p["doc"] and p["kind"] in ("real", "integer", "order")


# --- Bit for bit with the command line


@pytest.mark.parametrize("preset", ["forward", "left", "right"])
def test_gait_equals_cli(peri_bin, preset):
    d = peri.Design(feet__mu=0.4)
    g = peri.gait(d, preset)
    rows = cli_rows(run_cli(peri_bin, "gait", "--preset", preset, "--set", "feet.mu=0.4", "--format", "csv"))
    assert len(rows) == len(g["step"]) == 5
    for i, row in enumerate(rows):
        for k, v in row.items():
            assert r6(float(g[k][i])) == cli_float(v), (k, i)


def test_trace_equals_cli(peri_bin):
    t = peri.trace(peri.Design(), "left", dt_ms=5.0)
    rows = cli_rows(run_cli(peri_bin, "trace", "--preset", "left", "--dt-ms", "5", "--format", "csv"))
    assert len(rows) == len(t["t_s"]) > 50
    for i, row in enumerate(rows):
        for k, v in row.items():
            if k.startswith("stuck"):
                assert bool(t[k][i]) == (v == "true"), (k, i)
            else:
                assert r6(float(t[k][i])) == cli_float(v), (k, i)


MAP = ["--x", "bellows.stiffness_n_per_m", "--x-range", "0:50", "--y", "feet.mu",
       "--y-range", "0.2:0.8", "--steps", "5,4"]


def python_map(**kw):
    xs = peri.axis_values("bellows.stiffness_n_per_m", 5, (0.0, 50.0))
    ys = peri.axis_values("feet.mu", 4, (0.2, 0.8))
    return peri.design_map(None, "bellows.stiffness_n_per_m", xs, "feet.mu", ys, **kw)


def test_map_equals_cli(peri_bin):
    m = python_map()
    assert all(e is None for e in m["error"])
    assert peri.map_csv(m, False) == run_cli(peri_bin, "map", *MAP, "--format", "csv")


def test_map_as_built_equals_cli(peri_bin):
    m = python_map(samples=8, stat="p10", seed=3)
    cli = run_cli(peri_bin, "map", *MAP, "--samples", "8", "--stat", "p10", "--seed", "3", "--format", "csv")
    assert peri.map_csv(m, True) == cli
    # The front is non-dominated in the statistic: here some designs are on it, not all.
    assert 0 < m["pareto"].sum() < len(m["pareto"])


def test_robust_equals_cli(peri_bin):
    import json

    r = peri.robust(peri.Design(), samples=32, seed=1)
    cli = json.loads(run_cli(peri_bin, "robust", "--samples", "32", "--seed", "1", "--format", "json"))
    for metric in ("forward_mm", "heading_deg", "curvature_per_m"):
        for k in ("mean", "sd", "p10", "p50", "p90"):
            assert r6(r[metric][k]) == cli[metric][k], (metric, k)
    assert r6(r["stall"]["p"]) == cli["stall"]["p"]


# --- Batches: per-row errors, progress, threads, the GIL, Ctrl+C


def test_one_bad_row_is_one_error_entry():
    out = peri.evaluate({"feet.mu": np.array([0.3, -1.0, 0.5]), "bellows.stiffness_n_per_m": [10, 10, 10]})
    assert out["ok"].tolist() == [True, False, True]
    assert out["error"][0] is None and out["error"][2] is None
    assert "feet.mu" in out["error"][1] and "-1" in out["error"][1]
    assert math.isnan(out["forward_mm"][1]) and not math.isnan(out["forward_mm"][0])
    # The good rows are what they are alone.
    alone = peri.evaluate([peri.Design(feet__mu=0.5, bellows__stiffness_n_per_m=10)])
    assert alone["forward_mm"][0] == out["forward_mm"][2]


def test_bad_batches_are_refused_whole():
    with pytest.raises(peri.ParameterError, match="every column"):
        peri.evaluate({"feet.mu": [0.3, 0.4], "bellows.stiffness_n_per_m": [1.0]})
    with pytest.raises(peri.ParameterError, match="threads = 0"):
        peri.evaluate([peri.Design()], threads=0)
    with pytest.raises(peri.ParameterError, match="stat"):
        peri.evaluate_robust([peri.Design()], stat="median")


def test_pareto_never_marks_a_row_without_numbers():
    front = peri.pareto([10.0, float("nan"), 12.0, 5.0], [3.0, 99.0, 1.0, float("inf")])
    assert front.tolist() == [True, False, True, False]


def test_dataframe_like_input():
    class Frame:  # what pandas offers: columns and column lookup
        columns = ["feet.mu"]

        def __getitem__(self, k):
            return np.array([0.3, 0.6])

    out = peri.evaluate(Frame())
    assert out["ok"].all() and len(out["forward_mm"]) == 2


def test_progress_threads_and_the_gil():
    designs = {"feet.mu": np.linspace(0.2, 0.9, 400)}
    calls = []
    ticks = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    th = threading.Thread(target=spin)
    th.start()
    try:
        one = peri.evaluate(designs, threads=1, progress=lambda d, n: calls.append((d, n)))
    finally:
        stop.set()
        th.join()
    # Another Python thread ran while the batch did (the GIL was released).
    assert ticks[0] > 20
    assert calls[-1] == (400, 400)
    assert all(n == 400 and 0 <= d <= 400 for d, n in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    both = peri.evaluate(designs)
    for k in ("forward_mm", "curvature_per_m"):
        assert np.array_equal(one[k], both[k])


def test_ctrl_c_stops_a_batch_promptly():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach only the main thread")
    designs = {"feet.mu": np.full(200_000, 0.5)}  # about a minute on two cores
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        peri.evaluate(designs)
    assert time.monotonic() - start < 5.0


# --- Images and figures


def test_render_is_an_rgba_array():
    try:
        img = peri.render(peri.Design(), width=160, height=120, preset="forward", step=4)
    except peri.PeriError as e:
        if "adapter" in str(e).lower():
            missing(f"a GPU adapter (Mesa's lavapipe): {e}")
        raise
    assert img.shape == (120, 160, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()
    # The robot stands out from the background: many distinct colours.
    assert len(np.unique(img.reshape(-1, 4), axis=0)) > 50
    with pytest.raises(peri.ParameterError, match="camera"):
        peri.render(peri.Design(), camera="fisheye")


def test_figure_as_svg():
    svg = peri.figure_svg("gait_expansion", peri.Design())
    assert svg.lstrip().startswith("<svg") and svg.rstrip().endswith("</svg>")
    with pytest.raises(peri.ParameterError, match="allowed"):
        peri.figure_svg("nonsense", peri.Design())
