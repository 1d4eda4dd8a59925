"""Design studies on a Dask cluster (``distributed``): the batches of :mod:`peri` sharded into
tasks, run on the cluster's workers, gathered in order.

The result equals a local run bit for bit: a design's tolerance samples depend only on the seed
and the sample's index (the same offsets for every design), never on the worker or the shard.
Each task evaluates one shard on one thread; the cluster runs as many tasks at once as its
workers have threads. Tasks are sized to take about ``task_seconds`` each, from the time the
first (small) task took on the cluster. A task whose worker dies is run again elsewhere; a
task that keeps failing raises :class:`peri.PeriError` naming its designs.

Given a ``client`` (a ``distributed.Client``) or a scheduler ``address``::

    from distributed import Client
    import peri, peri.distributed as pd
    with Client("tcp://127.0.0.1:8786") as client:
        m = pd.design_map(peri.Design(), "bellows.stiffness_n_per_m", range(0, 51, 5),
                          "feet.mu", [0.2, 0.4, 0.6], samples=64, stat="mean", client=client)

From a shell: ``python -m peri.distributed map --address tcp://HOST:8786 --out map.csv``
(``--help`` lists the rest: the axes, samples, statistic, seed and the design).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from . import Design, ParameterError, PeriError, _columns, _peri, grid, pareto

Progress = Callable[[int, int], Any]

#: Columns that hold one entry per design (everything else a task returns is per design too).
_LISTS = ("error",)


def _run_shard(
    designs: Any,
    base_toml: str,
    samples: int,
    seed: int,
    stat: str,
) -> tuple[dict[str, Any], float]:
    """One task: a shard of a batch on one thread, and the seconds it took (on the worker)."""
    start = time.perf_counter()
    base = Design.from_toml(base_toml)
    if stat == "nominal":
        out = _peri.evaluate(designs, base, None, 1)
    else:
        out = _peri.evaluate_robust(designs, samples, seed, stat, base, None, 1)
    # The front is a property of the whole batch: it is marked once everything is gathered.
    out.pop("pareto", None)
    return out, time.perf_counter() - start


@contextmanager
def _client(client: Any, address: str | None):
    if client is not None:
        yield client
        return
    if address is None:
        raise ParameterError("give a Dask client (client=...) or a scheduler address (address=...)")
    from distributed import Client

    with Client(address) as c:
        yield c


def _merge(parts: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in parts[0]:
        if key in _LISTS:
            out[key] = [e for p in parts for e in p[key]]
        else:
            out[key] = np.concatenate([p[key] for p in parts])
    return out


def _mark_front(out: dict[str, Any]) -> None:
    ok = np.asarray(out["ok"], dtype=bool)
    front = np.zeros(len(ok), dtype=bool)
    if ok.any():
        front[ok] = pareto(out["front_forward_mm"][ok], out["front_curvature_per_m"][ok])
    out["pareto"] = front


def evaluate(
    designs: Sequence[Design] | Mapping[str, Any] | Any,
    *,
    client: Any = None,
    address: str | None = None,
    base: Design | None = None,
    samples: int = 0,
    stat: str = "nominal",
    seed: int = 0,
    task_seconds: float = 1.0,
    retries: int = 2,
    progress: Progress | None = None,
    timings: list[tuple[int, int, float]] | None = None,
) -> dict[str, Any]:
    """:func:`peri.evaluate` (``stat='nominal'``) or :func:`peri.evaluate_robust` (a statistic
    and ``samples``) on a Dask cluster; the same columns, in the same order, bit for bit.

    ``designs`` as for :func:`peri.evaluate`: a list of Design or a mapping key → array over
    ``base``. ``progress(done, total)`` is called as tasks finish (designs done, designs in
    all). A task is retried ``retries`` times (as when its worker dies). ``timings``, a list,
    receives (first row, end row, seconds on its worker) of every task."""
    if not (isinstance(task_seconds, (int, float)) and math.isfinite(task_seconds) and task_seconds > 0):
        raise ParameterError(f"task_seconds = {task_seconds!r}: allowed a positive number of seconds")
    if not (isinstance(retries, int) and retries >= 0):
        raise ParameterError(f"retries = {retries!r}: allowed a whole number, 0 or more")
    if stat not in _peri.stats():
        raise ParameterError(f"stat = {stat!r}: allowed {', '.join(_peri.stats())}")
    if stat != "nominal" and samples < 2:
        raise ParameterError(f"samples = {samples}: stat = {stat!r} needs 2 or more samples")
    base = base if base is not None else Design()
    n, take = _shards(designs)
    if n == 0:
        # Nothing to shard: the local call gives the (empty) columns.
        out = _run_shard(take(0, 0), base.to_toml(), samples, seed, stat)[0]
        _mark_front(out)
        return out
    base_toml = base.to_toml()
    done = 0
    with _client(client, address) as c:
        def submit(lo: int, hi: int):
            return c.submit(
                _run_shard, take(lo, hi), base_toml, samples, seed, stat,
                key=f"peri-shard-{lo}-{hi}-{time.monotonic_ns()}", retries=retries, pure=False,
            )

        def result(fut, lo: int, hi: int):
            try:
                return fut.result()
            except Exception as e:  # the task's own exception, after its retries
                raise PeriError(
                    f"designs {lo}..{hi - 1} (rows of the batch) failed after {retries} "
                    f"retries: {type(e).__name__}: {e}"
                ) from e

        # A first small task measures what one design costs on this cluster.
        first = min(n, 4 if stat == "nominal" else 1)
        part, seconds = result(submit(0, first), 0, first)
        parts: dict[int, dict[str, Any]] = {0: part}
        if timings is not None:
            timings.append((0, first, seconds))
        done = first
        if progress is not None:
            progress(done, n)
        per_design = max(seconds / first, 1e-6)
        size = max(1, min(n, int(round(task_seconds / per_design))))
        bounds = [(lo, min(n, lo + size)) for lo in range(first, n, size)]
        futures = {submit(lo, hi): (lo, hi) for lo, hi in bounds}
        from distributed import as_completed

        for fut in as_completed(list(futures)):
            lo, hi = futures[fut]
            parts[lo], seconds = result(fut, lo, hi)
            if timings is not None:
                timings.append((lo, hi, seconds))
            done += hi - lo
            if progress is not None:
                progress(done, n)
    out = _merge([parts[k] for k in sorted(parts)])
    _mark_front(out)
    return out


def _shards(designs: Any) -> tuple[int, Callable[[int, int], Any]]:
    """How many designs a batch has, and how to take rows lo..hi of it."""
    designs = _columns(designs)
    if isinstance(designs, Mapping):
        lengths = {k: len(v) for k, v in designs.items()}
        n = next(iter(lengths.values()), 0)
        for k, m in lengths.items():
            if m != n:
                first = next(iter(lengths))
                raise ParameterError(
                    f"designs[{k!r}]: {m} values where {first!r} has {n}; every column must "
                    "have as many"
                )
        return n, lambda lo, hi: {k: v[lo:hi] for k, v in designs.items()}
    designs = list(designs)
    if not all(isinstance(d, Design) for d in designs):
        raise ParameterError(
            "designs: expected a list of peri.Design or a dict of parameter key → 1-D array"
        )
    return len(designs), lambda lo, hi: designs[lo:hi]


def design_map(
    design: Design | None,
    x: str,
    x_values: Sequence[float],
    y: str,
    y_values: Sequence[float],
    **kwargs: Any,
) -> dict[str, Any]:
    """:func:`peri.design_map` on a Dask cluster (the keyword arguments of :func:`evaluate`)."""
    gx, gy = grid(x_values, y_values)
    out = evaluate({x: gx, y: gy}, base=design, **kwargs)
    out["x"], out["y"] = gx, gy
    return out


def sweep(design: Design | None, key: str, values: Sequence[float], **kwargs: Any) -> dict[str, Any]:
    """:func:`peri.sweep` on a Dask cluster (the keyword arguments of :func:`evaluate`)."""
    v = np.asarray(values, dtype=float)
    out = evaluate({key: v}, base=design, **kwargs)
    out["value"] = v
    return out


# --- The command line: python -m peri.distributed map ...


def _range(flag: str, text: str) -> tuple[float, float]:
    a, sep, b = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(a), float(b)
    except ValueError:
        raise ParameterError(f"{flag} = {text!r}: expected A:B, e.g. 0:50") from None


def _steps(text: str) -> tuple[int, int]:
    try:
        parts = [int(t) for t in text.split(",")]
    except ValueError:
        raise ParameterError(f"--steps = {text!r}: expected NX,NY (or N), e.g. 64,64") from None
    if len(parts) == 1:
        parts *= 2
    if len(parts) != 2 or min(parts) < 2:
        raise ParameterError(f"--steps = {text!r}: expected NX,NY (or N), each 2 or more")
    return parts[0], parts[1]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m peri.distributed",
        description="Design studies of Peri on a Dask cluster. `map` computes a design map "
        "(as designed, or as built with --samples and --stat) as `peri map` does, with the "
        "designs spread over the cluster's workers, and writes it as CSV.",
    )
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("map", help="a design map over two parameters")
    m.add_argument("--address", required=True, help="the Dask scheduler, e.g. tcp://127.0.0.1:8786")
    m.add_argument("--out", required=True, help="the CSV file to write (written whole or not at all)")
    m.add_argument("--x", default="bellows.stiffness_n_per_m", metavar="SECTION.KEY")
    m.add_argument("--x-range", metavar="A:B", help="default: the parameter's exploration range")
    m.add_argument("--y", default="feet.mu", metavar="SECTION.KEY")
    m.add_argument("--y-range", metavar="A:B", help="default: the parameter's exploration range")
    m.add_argument("--steps", default="32,32", metavar="NX,NY")
    m.add_argument("--samples", type=int, default=0, help="tolerance samples per design (0: as designed)")
    m.add_argument("--stat", default=None, help=f"one of {', '.join(_peri.stats())} (default: mean with --samples)")
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--params", metavar="FILE.toml", help="the design's parameter file (default: the defaults)")
    m.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    m.add_argument("--task-seconds", type=float, default=1.0)
    args = ap.parse_args(argv)
    try:
        return _map_command(args)
    except PeriError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


def _map_command(args: argparse.Namespace) -> int:
    import os
    import tempfile

    design = Design()
    if args.params:
        try:
            with open(args.params, encoding="utf-8") as f:
                design = Design.from_toml(f.read())
        except OSError as e:
            raise ParameterError(f"--params = {args.params!r}: cannot read it: {e.strerror}") from None
    sets = {}
    for kv in args.set:
        k, sep, v = kv.partition("=")
        if not sep:
            raise ParameterError(f"--set {kv!r}: expected SECTION.KEY=VALUE")
        sets[k.strip()] = v.strip()
    if sets:
        design = design.replace(sets)
    stat = args.stat or ("mean" if args.samples > 0 else "nominal")
    nx, ny = _steps(args.steps)
    xr = _range("--x-range", args.x_range) if args.x_range else None
    yr = _range("--y-range", args.y_range) if args.y_range else None
    xs = _peri.axis_values(args.x, nx, xr, design)
    ys = _peri.axis_values(args.y, ny, yr, design)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        raise ParameterError(f"--out = {args.out!r}: the folder {out_dir!r} does not exist")
    total = len(xs) * len(ys)
    last = [0.0]

    def progress(done: int, n: int) -> None:
        now = time.monotonic()
        if now - last[0] > 0.5 or done == n:
            last[0] = now
            print(f"\rmap {args.x} × {args.y}: {done}/{n} designs", end="", file=sys.stderr, flush=True)

    m = design_map(
        design, args.x, xs, args.y, ys, address=args.address, samples=args.samples,
        stat=stat, seed=args.seed, task_seconds=args.task_seconds, progress=progress,
    )
    print(file=sys.stderr)
    failed = [(i, e) for i, e in enumerate(m["error"]) if e is not None]
    if failed:
        i, e = failed[0]
        raise PeriError(f"{len(failed)} of {total} designs could not be evaluated; the first, "
                        f"{args.x} = {m['x'][i]}, {args.y} = {m['y'][i]}: {e}")
    text = _peri.map_csv(m, stat != "nominal")
    fd, tmp = tempfile.mkstemp(prefix=".map-", suffix=".csv", dir=out_dir)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.replace(tmp, args.out)
    except BaseException:
        os.unlink(tmp)
        raise
    print(f"wrote {args.out} ({total} designs, {stat})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
