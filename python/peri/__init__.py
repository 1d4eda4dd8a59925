"""Peri Studio's model of Peri, the origami crawling robot, from Python.

The same model, parameter table and errors as the ``peri`` command line and the window (the
numbers come from the same compiled code), with numpy arrays in and out::

    import peri
    d = peri.Design(bellows__stiffness_n_per_m=20)
    peri.evaluate([peri.Design(), d])["forward_mm"]      # D of both designs, mm
    peri.design_map(d, "bellows.stiffness_n_per_m", [0, 25, 50],
                    "feet.mu", [0.2, 0.5], samples=32)   # a small map as built

Errors are ``peri.ParameterError`` (bad input: the message names the field, the value and what
is allowed) and ``peri.ModelError`` (the model could not run a design), both ``ValueError``s.
``peri.distributed`` runs the batches on a Dask cluster.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import _peri
from ._peri import (
    Design,
    axis_values,
    ModelError,
    ParameterError,
    PeriError,
    evaluate_robust,
    figure_svg,
    gait,
    map_csv,
    pareto,
    parameters,
    render,
    robust,
    stats,
    trace,
)

__version__ = _peri.__version__

__all__ = [
    "Design",
    "axis_values",
    "ModelError",
    "ParameterError",
    "PeriError",
    "design_map",
    "evaluate",
    "evaluate_robust",
    "figure_svg",
    "gait",
    "map_csv",
    "grid",
    "pareto",
    "parameters",
    "render",
    "robust",
    "stats",
    "sweep",
    "trace",
]

Progress = Callable[[int, int], Any]


def _columns(designs: Any) -> Any:
    """A pandas DataFrame (or anything with ``columns``) as a dict of column arrays; anything
    else as it is."""
    if hasattr(designs, "columns") and not isinstance(designs, Mapping):
        return {str(k): np.asarray(designs[k], dtype=float) for k in designs.columns}
    if isinstance(designs, Mapping):
        return {str(k): np.asarray(v, dtype=float) for k, v in designs.items()}
    return designs


def evaluate(
    designs: Sequence[Design] | Mapping[str, Any] | Any,
    base: Design | None = None,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """D, ψ, κ of many designs as designed, in parallel, with one error entry per bad row.

    ``designs`` is a list of :class:`Design`, or a mapping (or DataFrame) of parameter key →
    1-D array of values over ``base`` (default: the defaults). Returns a dict of arrays
    ``forward_mm``, ``heading_deg``, ``radius_mm`` (inf where the gait does not turn),
    ``curvature_per_m``, ``stalled``, ``loop_open``, ``ok`` and a list ``error`` (None, or the
    message of a row that could not be evaluated; its numbers are NaN). Runs on all cores
    (``threads`` bounds them) with the GIL released; ``progress(done, total)`` is called about
    every 100 ms; Ctrl+C stops it promptly (KeyboardInterrupt).
    """
    return _peri.evaluate(_columns(designs), base, progress, threads)


def grid(x_values: Sequence[float], y_values: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The points of a map in its order (x fastest, as ``peri map`` lists them)."""
    xs = np.asarray(x_values, dtype=float)
    ys = np.asarray(y_values, dtype=float)
    return np.tile(xs, len(ys)), np.repeat(ys, len(xs))


def _batch(
    columns: dict[str, np.ndarray],
    base: Design | None,
    samples: int,
    stat: str,
    seed: int,
    progress: Progress | None,
    threads: int | None,
) -> dict[str, Any]:
    if stat == "nominal" or samples == 0:
        if stat != "nominal":
            raise ParameterError(f"samples = 0: stat = {stat!r} needs samples; use stat='nominal'")
        return _peri.evaluate(columns, base, progress, threads)
    return evaluate_robust(columns, samples, seed, stat, base, progress, threads)


def design_map(
    design: Design | None,
    x: str,
    x_values: Sequence[float],
    y: str,
    y_values: Sequence[float],
    samples: int = 0,
    stat: str = "nominal",
    seed: int = 0,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """A design map over two parameters, as ``peri map`` computes it: as designed
    (``stat='nominal'``) or as built (``samples`` draws of each design's tolerances and a
    statistic: mean, p10, p50, p90, sd, mean-minus-sd, p-stall). Returns :func:`evaluate`'s (or
    :func:`evaluate_robust`'s) columns plus ``x``, ``y`` and ``pareto``, in the map's order (x
    fastest)."""
    gx, gy = grid(x_values, y_values)
    out = _batch({x: gx, y: gy}, design, samples, stat, seed, progress, threads)
    out["x"], out["y"] = gx, gy
    return out


def sweep(
    design: Design | None,
    key: str,
    values: Sequence[float],
    samples: int = 0,
    stat: str = "nominal",
    seed: int = 0,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """A sweep of one parameter, as ``peri sweep`` computes it (as designed, or as built with
    ``samples`` and ``stat``); the columns of :func:`design_map` with ``value`` for ``x``."""
    v = np.asarray(values, dtype=float)
    out = _batch({key: v}, design, samples, stat, seed, progress, threads)
    out["value"] = v
    return out
