#!/usr/bin/env python3
# requirements: numpy scipy  (pip install -r benches/requirements.txt)
"""SciPy baseline for the Peri half-plate model.

Integrates the same model as `src/model/tower.rs` (docs/model.md §3 and §5) with SciPy's
`solve_ivp` (RK45 = Dormand-Prince 5(4), the method of MATLAB's ode45) at the same tolerances,
with event location at v = 0 and segment ends at the cell hand-overs and at the servo stop,
then runs `peri` on the same gait and prints both times, their ratio and the largest difference
between the two trajectories (front-plate position of each tower, mm).

Usage: python3 benches/scipy_baseline.py [--peri target/release/peri] [--preset left] [--runs 3]
"""

import argparse
import csv
import io
import json
import math
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

RTOL, ATOL, MAX_STEP = 1e-6, 1e-6, 1e-2  # as TOLERANCES in src/model/tower.rs
G = 9.81
CELLS = 6


class Cell:
    def __init__(self, c):
        self.n = c["sides"]
        self.r = c["radius_mm"]
        self.h1 = c["folded_height_mm"]
        self.th1 = math.radians(c["folded_twist_deg"])
        self.k = c["bar_stiffness_n_per_mm"]
        self.off = 2 * math.pi / self.n
        self.th2 = math.pi - self.off - self.th1
        self.h2 = math.sqrt(self.h1**2 + 4 * self.r**2 * math.cos(math.pi / self.n) * math.sin((self.th1 - self.th2) / 2))
        self.a0 = self.bar(self.h1, self.th1)
        self.b0 = self.bar(self.h1, self.th1 + self.off)
        self.dth = self.th1 - self.th2

    def bar(self, h, phi):
        return math.sqrt(h * h + 2 * self.r**2 * (1 - math.cos(phi)))

    def derivs(self, h, th):
        """E, dE/dH, dE/dθ, d²E/dθ²."""
        r2 = self.r**2
        e = e_h = e_t = e_tt = 0.0
        for l0, phi in ((self.a0, th), (self.b0, th + self.off)):
            s, c = math.sin(phi), math.cos(phi)
            ln = math.sqrt(h * h + 2 * r2 * (1 - c))
            d_t = r2 * s / ln
            d_tt = (r2 * c - d_t * d_t) / ln
            x = ln - l0
            e += 0.5 * self.n * self.k * x * x
            e_h += self.n * self.k * x * h / ln
            e_t += self.n * self.k * x * d_t
            e_tt += self.n * self.k * (d_t * d_t + x * d_tt)
        return e, e_h, e_t, e_tt


def descend(x0, d):
    """Local minimum reached by descending from x0 (same safeguarded Newton as the Rust code)."""
    g, h = d(x0)
    if g == 0.0 or (h > 0 and abs(g / h) < 1e-12):
        return x0
    direction = 1.0 if g < 0 else -1.0
    x, lo, hi = x0, x0, None
    for _ in range(400):
        newton = x - g / h
        if hi is not None:
            xn = newton if (h > 0 and (newton - lo) * (newton - hi) < 0) else 0.5 * (lo + hi)
        else:
            step = newton - x
            xn = x + max(-0.05, min(0.05, step)) if (h > 0 and step * direction > 0) else x + direction * 0.05
        if abs(xn - x) < 1e-12:
            return xn
        g, h = d(xn)
        x = xn
        if g == 0.0 or (h > 0 and abs(g / h) < 1e-12):
            return x
        if g * direction < 0:
            lo = x
        else:
            hi = x
        if hi is not None and abs(hi - lo) < 1e-12:
            return x
    return x


class Tower:
    def __init__(self, p):
        self.cell = Cell(p["cell"])
        self.kt = p["drive"]["stiffness_nmm_per_rad"]
        self.order = [c - 1 for c in p["drive"]["snap_order"]]
        m = p["plate"]["mass_kg"]
        self.mass = m / 2
        self.fric = p["feet"]["mu"] * m * G / 2
        self.kb = p["bellows"]["stiffness_n_per_m"] / 2 / 1000
        self.y0 = p["bellows"]["preload_mm"]
        self.omega = p["drive"]["speed_rpm"] * 2 * math.pi / 60

    def theta_force(self, h, phic, theta_ref):
        c, kt = self.cell, self.kt

        def d(th):
            _, _, e_t, e_tt = c.derivs(h, th)
            return e_t + kt * (phic - (c.th1 - th)), e_tt + kt

        th = descend(theta_ref, d)
        return th, -c.derivs(h, th)[1]

    def rest(self):
        return dict(t=0.0, phi=0.0, y=0.0, v=0.0, w=0.0, wf=0.0, pos=0, frozen=0.0, ext=[0.0] * CELLS,
                    theta=self.cell.th1, stuck=True)

    def advance(self, s, target, segments):
        """Servo to `target` (rad) at ω, then hold until the plate rests; appends samplers."""
        c = self.cell
        t0, phi0, om = s["t"], s["phi"], self.omega
        t_stop = t0 + (target - phi0) / om

        def phi(t):
            return target if t >= t_stop else phi0 + om * max(0.0, t - t0)

        def drive(t, y, theta_ref):
            th, f = self.theta_force(c.h1 + y - s["frozen"], phi(t) - s["pos"] * c.dth, theta_ref)
            return th, f + self.kb * (self.y0 - y)

        def power(t, th, turning):
            # Servo power τ φ̇ with τ = k_t (φc − (θ1 − θ*)); φ̇ = ω through a segment that
            # starts before the servo stops (segments end exactly at the stop).
            rate = om if turning else 0.0
            return self.kt * (phi(t) - s["pos"] * c.dth - (c.th1 - th)) * rate

        while True:
            moving = s["t"] < t_stop
            boundary = (s["pos"] + 1) * c.dth
            due = s["pos"] < CELLS and boundary <= target + 1e-9
            if not due:
                t_ho = math.inf
            elif abs(boundary - target) <= 1e-9:
                t_ho = t_stop
            else:
                t_ho = t0 + (boundary - phi0) / om
            if due and s["t"] >= min(t_ho, t_stop):
                s["phi"] = target if abs(boundary - target) <= 1e-9 else boundary
                s["ext"][self.order[s["pos"]]] = s["y"] - s["frozen"]
                s["frozen"] = s["y"]
                s["pos"] += 1
                s["theta"] = c.th1
                if s["pos"] >= CELLS:
                    s["v"], s["stuck"] = 0.0, True
                continue
            if not moving:
                s["phi"] = target
                if s["stuck"] or s["pos"] >= CELLS:
                    fd = drive(s["t"], s["y"], s["theta"])[1] if s["pos"] < CELLS else -math.inf
                    if fd <= self.fric:
                        return
                    s["stuck"] = False
            t_end = min(t_ho, t_stop) if moving else t_stop + 31.0
            if s["stuck"] and moving and s["pos"] < CELLS:
                if drive(s["t"], s["y"], s["theta"])[1] > self.fric:
                    s["stuck"] = False
                else:
                    # Held by the feet: step the servo by 1° until the drive exceeds μN.
                    ta = s["t"]
                    tb = min(ta + math.radians(1.0) / om, t_end)
                    th_b, fd_b = drive(tb, s["y"], s["theta"])
                    if fd_b > self.fric:
                        ref = s["theta"]
                        tb = brentq(lambda t: drive(t, s["y"], ref)[1] - self.fric, ta, tb, xtol=1e-13)
                        th_b, _ = drive(tb, s["y"], ref)
                        s["stuck"] = False
                    y_held = s["y"]
                    segments.append((ta, tb, lambda t, y=y_held: y))
                    s["t"], s["theta"], s["phi"] = tb, th_b, phi(tb)
                    continue
            # Sliding.
            warm = [s["theta"]]
            turning = s["t"] < t_stop

            # The same state as the Rust integrator: y, v and the servo and friction work.
            def rhs(t, x):
                th, fd = drive(t, x[0], warm[0])
                warm[0] = th
                return [x[1], (fd - self.fric) / self.mass * 1000.0, power(t, th, turning), self.fric * x[1]]

            def stop(t, x):
                return x[1]

            stop.terminal, stop.direction = True, -1
            sol = solve_ivp(rhs, (s["t"], t_end), [s["y"], s["v"], s["w"], s["wf"]], method="RK45", rtol=RTOL, atol=ATOL,
                            max_step=MAX_STEP, events=stop, dense_output=True)
            ta = s["t"]
            if sol.status == 1:
                tb = float(sol.t_events[0][0])
                yb = float(sol.y_events[0][0][0])
                s["v"], s["stuck"] = 0.0, True
            else:
                tb, yb = float(sol.t[-1]), float(sol.y[0][-1])
                s["v"] = float(sol.y[1][-1])
            s["w"], s["wf"] = float(sol.y[2][-1]), float(sol.y[3][-1])
            segments.append((ta, tb, lambda t, f=sol.sol: float(f(t)[0])))
            s["t"], s["y"], s["phi"] = tb, yb, phi(tb)
            s["theta"] = self.theta_force(c.h1 + yb - s["frozen"], s["phi"] - s["pos"] * c.dth, warm[0])[0] \
                if s["pos"] < CELLS else s["theta"]


def schedule(preset):
    k = range(1, 5)
    return {
        "forward": [(50.0 * i, 50.0 * i) for i in k],
        "left": [(25.0 * i, 50.0 * i) for i in k],
        "right": [(50.0 * i, 25.0 * i) for i in k],
    }[preset]


def run_gait(tower, steps):
    """Both towers, stop-and-stare, synchronised step starts (as `peri trace`)."""
    l, r = tower.rest(), tower.rest()
    segs_l, segs_r = [], []
    for pl, pr in steps:
        start = max(l["t"], r["t"])
        l["t"] = r["t"] = start
        tower.advance(l, math.radians(pl), segs_l)
        tower.advance(r, math.radians(pr), segs_r)
    return segs_l, segs_r, max(l["t"], r["t"])


def sample(segs, t):
    last = 0.0
    for ta, tb, f in segs:
        if ta <= t <= tb:
            return f(t)
        if tb < t:
            last = f(tb)
    return last


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = Path(__file__).resolve().parent.parent
    ap.add_argument("--peri", default=str(root / "target" / "release" / "peri"))
    ap.add_argument("--params", default=str(root / "assets" / "peri.toml"))
    ap.add_argument("--preset", default="left", choices=["forward", "left", "right"])
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()

    params = tomllib.loads(Path(a.params).read_text())
    tower = Tower(params)
    steps = schedule(a.preset)
    times = []
    for _ in range(max(1, a.runs)):
        t0 = time.perf_counter()
        segs_l, segs_r, t_end = run_gait(tower, steps)
        times.append(time.perf_counter() - t0)
    scipy_s = min(times)

    common = ["--params", a.params]
    trace = subprocess.run([a.peri, "trace", "--preset", a.preset, "--dt-ms", "1", "--format", "csv", *common],
                           check=True, capture_output=True, text=True).stdout
    timing = json.loads(subprocess.run([a.peri, "time-gait", "--preset", a.preset, "--runs", "500", *common],
                                       check=True, capture_output=True, text=True).stdout)
    rust_s = timing["median_us"] * 1e-6

    diff = 0.0
    rows = list(csv.DictReader(io.StringIO(trace)))
    for row in rows:
        t = float(row["t_s"])
        diff = max(diff, abs(sample(segs_l, t) - float(row["y_l_mm"])), abs(sample(segs_r, t) - float(row["y_r_mm"])))
    print(f"gait: {a.preset} (Table 1, steps 1-4, both towers), rtol = {RTOL:g}, atol = {ATOL:g}")
    print(f"scipy solve_ivp RK45: {scipy_s * 1e3:9.3f} ms (best of {len(times)})")
    print(f"peri (Rust):          {rust_s * 1e3:9.3f} ms (median of {timing['runs']}, incl. kinematic model)")
    print(f"ratio:                {scipy_s / rust_s:9.1f} x")
    print(f"max |y_scipy - y_peri| over {len(rows)} samples: {diff:.2e} mm")
    print(f"end of gait: scipy {t_end:.6f} s, peri {float(rows[-1]['t_s']):.6f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
