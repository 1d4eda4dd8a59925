//! The one-dimensional solvers the model is built on: a safeguarded Newton descent that follows
//! a minimum continuously (the twist θ*, docs/model.md §3), bisection, golden-section search and
//! Illinois regula falsi for event location (docs/model.md §5). Each runs a bounded number of
//! iterations whatever its input.

/// Finds the local minimum of a 1D function reached by descending from `x0`, given a closure
/// returning (f′, f″). Safeguarded Newton: Newton steps where the function is convex, capped
/// steps downhill where it is not, and Newton–bisection once a sign change of f′ brackets the
/// minimum. Because it only ever walks downhill from `x0`, it follows a minimum continuously
/// and, when that minimum has vanished (a fold), lands on the next one in the direction of
/// descent — the continuation rule of docs/model.md §3.
pub fn descend_to_min(x0: f64, d: impl FnMut(f64) -> (f64, f64)) -> f64 {
    descend(x0, d, 0.0).0
}

/// As [`descend_to_min`], but once the Newton step from an evaluated point is shorter than
/// `last_step` (where f is convex and the step stays in the bracket), the point is returned
/// with that step untaken: Newton's error after it is of the order of the step squared, so the
/// caller can extrapolate what it evaluated there by one step instead of evaluating again.
/// Returns the minimum and, when the step was left to the caller, the step (from the last point
/// `d` was called at).
pub fn descend_to_min_last_step(
    x0: f64,
    d: impl FnMut(f64) -> (f64, f64),
    last_step: f64,
) -> (f64, Option<f64>) {
    descend(x0, d, last_step)
}

fn descend(x0: f64, mut d: impl FnMut(f64) -> (f64, f64), last_step: f64) -> (f64, Option<f64>) {
    const MAX_STEP: f64 = 0.05;
    const TOL: f64 = 1e-12;
    // The last Newton step, left to the caller, if it is short enough and lands in [lo, hi].
    let untaken = |x: f64, g: f64, h: f64, lo: f64, hi: Option<f64>| {
        let step = -g / h;
        (h > 0.0
            && step.abs() < last_step
            && hi.is_none_or(|hi| (x + step - lo) * (x + step - hi) <= 0.0))
        .then_some(step)
    };
    let (mut g, mut h) = d(x0);
    // Already at the minimum (to the tolerance): a rounding-level slope must not start a walk.
    if g == 0.0 || (h > 0.0 && (g / h).abs() < TOL) {
        return (x0, None);
    }
    if let Some(step) = untaken(x0, g, h, x0, None) {
        return (x0 + step, Some(step));
    }
    let dir = if g < 0.0 { 1.0 } else { -1.0 };
    // f′·dir < 0 at `lo`; f′·dir ≥ 0 at `hi` once a sign change has been seen.
    let (mut x, mut lo, mut hi) = (x0, x0, None::<f64>);
    for _ in 0..400 {
        let newton = x - g / h;
        let xn = match hi {
            Some(hi) => {
                if h > 0.0 && (newton - lo) * (newton - hi) < 0.0 {
                    newton
                } else {
                    0.5 * (lo + hi)
                }
            }
            None => {
                let step = newton - x;
                if h > 0.0 && step * dir > 0.0 {
                    x + step.clamp(-MAX_STEP, MAX_STEP)
                } else {
                    x + dir * MAX_STEP
                }
            }
        };
        if (xn - x).abs() < TOL {
            return (xn, None);
        }
        (g, h) = d(xn);
        x = xn;
        if g == 0.0 || (h > 0.0 && (g / h).abs() < TOL) {
            return (x, None);
        }
        if g * dir < 0.0 {
            lo = x;
        } else {
            hi = Some(x);
        }
        if hi.is_some_and(|hi| (hi - lo).abs() < TOL) {
            return (x, None);
        }
        if let Some(step) = untaken(x, g, h, lo, hi) {
            return (x + step, Some(step));
        }
    }
    (x, None)
}

/// Golden-section minimum of `f` on [a, b].
pub fn golden(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    golden_steps(a, b, f, 100)
}

/// Minimum of `f` on [a, b] by Brent's method (golden section with parabolic steps, as in
/// Brent 1973, "Algorithms for Minimization without Derivatives", ch. 5): for a smooth minimum
/// a few evaluations per digit rather than golden section's fixed count. Written here: the
/// crates that offer it (argmin) bring a framework for one 40-line routine. Stops when the
/// bracket is within `tol` (absolute) of the estimate, or after 100 evaluations.
pub fn brent(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64, tol: f64) -> f64 {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let mut x = a + CGOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let xm = 0.5 * (a + b);
        let tol1 = tol + 1e-15 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden_step = true;
        if e.abs() > tol1 {
            // A parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_old = e;
            if p.abs() < (0.5 * q * e_old).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden_step = false;
            }
        }
        if golden_step {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    x
}

/// [`golden`] in `steps` steps: the bracket shrinks to 0.618^steps of its width.
pub fn golden_steps(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64, steps: usize) -> f64 {
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..steps {
        let (x1, x2) = (b - gr * (b - a), a + gr * (b - a));
        if f(x1) < f(x2) { b = x2 } else { a = x1 }
    }
    0.5 * (a + b)
}

/// A root of `f` in [a, b] (f(a) and f(b) of opposite sign, or one of them zero) by bisection
/// to full precision. An end where f is exactly zero is the root: without that check, f(a) = 0
/// counts as "not positive" and the bracket walks to the far end, which is no root at all.
pub fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa = f(a);
    if fa == 0.0 {
        return a;
    }
    if f(b) == 0.0 {
        return b;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a.min(b) || m >= a.max(b) {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m
        } else {
            b = m
        }
    }
    0.5 * (a + b)
}

/// First root of `g` on [a, b] given g(a) and g(b) of opposite sign (or g(b) = 0): Illinois
/// regula falsi to `tol` in t.
pub fn find_root(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
    tol: f64,
) -> f64 {
    let mut side = 0;
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !c.is_finite() || c <= a.min(b) || c >= a.max(b) {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc == 0.0 {
            return c;
        }
        if (gc > 0.0) == (gb > 0.0) {
            b = c;
            gb = gc;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_smooth_and_edge_minima_to_its_tolerance() {
        // A smooth interior minimum, found in far fewer evaluations than golden section's 100.
        let calls = std::cell::Cell::new(0);
        let x = brent(
            0.0,
            2.0,
            |x| {
                calls.set(calls.get() + 1);
                (x - 0.7f64).powi(2) * (1.0 + x) + 3.0
            },
            1e-12,
        );
        assert!((x - 0.7).abs() < 1e-7, "{x}");
        assert!(calls.get() < 40, "{} evaluations", calls.get());
        // A minimum of cos on [2, 4] is π.
        assert!((brent(2.0, 4.0, f64::cos, 1e-12) - std::f64::consts::PI).abs() < 1e-7);
        // A function falling towards the right end: the result comes within tolerance of it.
        let edge = brent(0.0, 1.0, |x| -x, 1e-12);
        assert!(edge > 1.0 - 1e-9 && edge <= 1.0, "{edge}");
    }
}
