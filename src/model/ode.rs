//! Dormand–Prince 5(4) with Hairer's 4th-order dense output (the method behind ODE45 and
//! SciPy's RK45).
//!
//! Written here rather than taken from a crate: the tower model needs, at once, a right-hand
//! side that carries history between accepted steps (the continued twist θ*), dense output to
//! locate events (ẏ = 0, stick → slip) by root finding, and segment ends at exactly known times
//! (cell hand-overs, servo stop). `ode_solvers` offers dense output but no event location and
//! owns the stepping loop; `diffsol` is built for large implicit systems. This stepper is small,
//! allocation-free and lets the caller own the loop.

/// Butcher tableau of DOPRI5.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order minus embedded 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights (Hairer, Nørsett & Wanner, contd5).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Tolerances and step limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: f64,
    /// Largest step, s.
    pub h_max: f64,
    /// How many leading components of the state are error-controlled; the rest are
    /// quadratures carried along (their accuracy follows from the controlled ones).
    pub controlled: usize,
}

/// One accepted step with its dense-output polynomial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    pub t0: f64,
    pub h: f64,
    /// End time; exactly the requested end when the step was cut short to reach it.
    pub t_end: f64,
    pub y0: [f64; N],
    pub y1: [f64; N],
    r: [[f64; N]; 4],
}

impl<const N: usize> DenseStep<N> {
    /// End time of the step.
    pub fn t1(&self) -> f64 {
        self.t_end
    }

    /// A straight-line "step" from (t0, y0) to (t1, y1), for phases with nothing to integrate.
    pub fn linear(t0: f64, t1: f64, y0: [f64; N], y1: [f64; N]) -> Self {
        let mut r = [[0.0; N]; 4];
        for i in 0..N {
            r[0][i] = y1[i] - y0[i];
        }
        DenseStep {
            t0,
            h: t1 - t0,
            t_end: t1,
            y0,
            y1,
            r,
        }
    }

    /// Shortens the step to end at `t` with state `y` (an event inside it).
    pub fn truncate(&mut self, t: f64, y: [f64; N]) {
        self.t_end = t;
        self.y1 = y;
    }

    /// The interpolated state at `t` in [t0, t0 + h].
    pub fn at(&self, t: f64) -> [f64; N] {
        if self.h == 0.0 {
            return self.y0;
        }
        let s = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let s1 = 1.0 - s;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            let [r2, r3, r4, r5] = [self.r[0][i], self.r[1][i], self.r[2][i], self.r[3][i]];
            *o = self.y0[i] + s * (r2 + s1 * (r3 + s * (r4 + s1 * r5)));
        }
        out
    }
}

/// Adaptive DOPRI5 stepper. The caller owns the loop: `step` returns one accepted step.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    pub tol: Tolerances,
    h_next: Option<f64>,
    /// First-same-as-last: f(t, y) at the end of the last accepted step.
    fsal: Option<(f64, [f64; N], [f64; N])>,
    /// Right-hand-side evaluations so far.
    pub evaluations: usize,
}

/// The stepper gave up: the step size fell below what floating point resolves.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("integration step size underflow at t = {t} s")]
pub struct StepUnderflow {
    pub t: f64,
}

impl<const N: usize> Dopri5<N> {
    pub fn new(tol: Tolerances) -> Self {
        Dopri5 {
            tol,
            h_next: None,
            fsal: None,
            evaluations: 0,
        }
    }

    /// Forgets the step-size history and cached derivative (after a discontinuity or a change
    /// of the right-hand side).
    pub fn reset(&mut self) {
        self.h_next = None;
        self.fsal = None;
    }

    /// Forgets the derivative cached from the last step (first same as last) but keeps the
    /// step size: where the right-hand side changes at a step's end without a discontinuity
    /// of the state (the servo stopping).
    pub fn forget_derivative(&mut self) {
        self.fsal = None;
    }

    fn norm(&self, err: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        let m = self.tol.controlled.min(N);
        let mut sum = 0.0;
        for i in 0..m {
            let sc = self.tol.atol + self.tol.rtol * y0[i].abs().max(y1[i].abs());
            sum += (err[i] / sc).powi(2);
        }
        (sum / m as f64).sqrt()
    }

    /// Initial step as in Hairer's and SciPy's `select_initial_step`.
    fn initial_step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        y: &[f64; N],
        f0: &[f64; N],
    ) -> f64 {
        let zero = [0.0; N];
        let d0 = self.norm(y, &zero, y);
        let d1 = self.norm(f0, &zero, y);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let mut y1 = *y;
        for i in 0..N {
            y1[i] += h0 * f0[i];
        }
        let f1 = f(t + h0, &y1);
        self.evaluations += 1;
        let mut df = [0.0; N];
        for i in 0..N {
            df[i] = f1[i] - f0[i];
        }
        let d2 = self.norm(&df, &zero, y) / h0;
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 5.0)
        };
        (100.0 * h0).min(h1).min(self.tol.h_max)
    }

    /// Takes one accepted step from (t, y) towards `t_end` (never past it).
    pub fn step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        y: &[f64; N],
        t_end: f64,
    ) -> Result<DenseStep<N>, StepUnderflow> {
        let k1 = match self.fsal {
            Some((tf, yf, kf)) if tf == t && yf == *y => kf,
            _ => {
                self.evaluations += 1;
                f(t, y)
            }
        };
        let mut h = match self.h_next {
            Some(h) => h,
            None => self.initial_step(f, t, y, &k1),
        }
        .min(self.tol.h_max);
        loop {
            let mut last = false;
            let proposed = h;
            if t + h >= t_end || t_end - (t + h) < 1e-12 * t_end.abs().max(1.0) {
                h = t_end - t;
                last = true;
            }
            if h <= 1e-14 * t.abs().max(1.0) && !last {
                return Err(StepUnderflow { t });
            }
            let mut k = [[0.0; N]; 7];
            k[0] = k1;
            for s in 1..7 {
                let mut ys = *y;
                for (j, kj) in k.iter().enumerate().take(s) {
                    let a = A[s][j];
                    if a != 0.0 {
                        for i in 0..N {
                            ys[i] += h * a * kj[i];
                        }
                    }
                }
                if s == 6 {
                    // Stage 7 is evaluated at the 5th-order solution itself (FSAL).
                    k[6] = f(t + h, &ys);
                    self.evaluations += 1;
                    let y1 = ys;
                    let mut err = [0.0; N];
                    for i in 0..N {
                        err[i] = h * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>();
                    }
                    let en = self.norm(&err, y, &y1);
                    if en <= 1.0 || h <= 1e-14 * t.abs().max(1.0) {
                        let fac = if en == 0.0 {
                            10.0
                        } else {
                            (0.9 * en.powf(-0.2)).clamp(0.2, 10.0)
                        };
                        // A step cut short to land on `t_end` says nothing about the next one.
                        let next = if last {
                            (h * fac).max(proposed)
                        } else {
                            h * fac
                        };
                        self.h_next = Some(next.min(self.tol.h_max));
                        let t1 = if last { t_end } else { t + h };
                        self.fsal = Some((t1, y1, k[6]));
                        return Ok(dense(t, h, t1, y, &y1, &k));
                    }
                    h *= (0.9 * en.powf(-0.2)).clamp(0.2, 1.0);
                } else {
                    k[s] = f(t + C[s] * h, &ys);
                    self.evaluations += 1;
                }
            }
        }
    }
}

fn dense<const N: usize>(
    t: f64,
    h: f64,
    t_end: f64,
    y0: &[f64; N],
    y1: &[f64; N],
    k: &[[f64; N]; 7],
) -> DenseStep<N> {
    let mut r = [[0.0; N]; 4];
    for i in 0..N {
        let ydiff = y1[i] - y0[i];
        let bspl = h * k[0][i] - ydiff;
        r[0][i] = ydiff;
        r[1][i] = bspl;
        r[2][i] = ydiff - h * k[6][i] - bspl;
        r[3][i] = h * (0..7).map(|j| D[j] * k[j][i]).sum::<f64>();
    }
    DenseStep {
        t0: t,
        h,
        t_end,
        y0: *y0,
        y1: *y1,
        r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::solve1d::find_root;

    const TOL: Tolerances = Tolerances {
        rtol: 1e-9,
        atol: 1e-12,
        h_max: 1.0,
        controlled: 2,
    };

    fn integrate(
        f: &mut impl FnMut(f64, &[f64; 2]) -> [f64; 2],
        y0: [f64; 2],
        t_end: f64,
    ) -> Vec<DenseStep<2>> {
        let mut st = Dopri5::new(TOL);
        let (mut t, mut y) = (0.0, y0);
        let mut steps = Vec::new();
        while t < t_end {
            let s = st.step(f, t, &y, t_end).unwrap();
            t = s.t1();
            y = s.y1;
            steps.push(s);
        }
        steps
    }

    #[test]
    fn a_right_hand_side_that_changes_at_a_step_end_starts_from_its_own_derivative() {
        // A servo turning at rate 1 up to t = 1, then held: y' = 1, then y' = 0. The segment
        // after the stop must not reuse the derivative carried over from the step that ended
        // there (the turning one's), or its first steps fail: with it forgotten, the first
        // step is taken at once (one fresh derivative and six stages) and y stays put.
        let mut turning = |_t: f64, _y: &[f64; 2]| [1.0, 0.0];
        let mut held = |_t: f64, _y: &[f64; 2]| [0.0, 0.0];
        for forget in [true, false] {
            let mut st = Dopri5::new(TOL);
            let (mut t, mut y) = (0.0, [0.0, 0.0]);
            while t < 1.0 {
                let s = st.step(&mut turning, t, &y, 1.0).unwrap();
                (t, y) = (s.t1(), s.y1);
            }
            if forget {
                st.forget_derivative();
            }
            let before = st.evaluations;
            let s = st.step(&mut held, t, &y, 2.0).unwrap();
            let evaluations = st.evaluations - before;
            if forget {
                assert_eq!(evaluations, 7);
                assert!((s.y1[0] - 1.0).abs() < 1e-12, "{:?}", s.y1);
            } else {
                assert!(
                    evaluations > 7,
                    "the carried-over derivative fails the step"
                );
            }
        }
    }

    #[test]
    fn harmonic_oscillator_matches_the_exact_solution_with_dense_output() {
        // y'' = −y, y(0) = 1, y'(0) = 0: y = cos t.
        let mut f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
        let steps = integrate(&mut f, [1.0, 0.0], 10.0);
        assert_eq!(
            steps.last().unwrap().t1(),
            10.0,
            "lands exactly on the end time"
        );
        for s in &steps {
            for i in 0..=8 {
                let t = s.t0 + (s.t1() - s.t0) * i as f64 / 8.0;
                let y = s.at(t);
                assert!(
                    (y[0] - t.cos()).abs() < 1e-7,
                    "y({t}) = {} vs {}",
                    y[0],
                    t.cos()
                );
                assert!((y[1] + t.sin()).abs() < 1e-7);
            }
        }
        assert!(steps.len() < 400, "adaptive steps: {}", steps.len());
    }

    #[test]
    fn step_size_adapts_to_the_solution() {
        // y' = −50 (y − cos t): a fast transient, then a slow solution.
        let mut f = |t: f64, y: &[f64; 2]| [-50.0 * (y[0] - t.cos()), 0.0];
        let steps = integrate(&mut f, [0.0, 0.0], 5.0);
        let first = steps[1].h;
        let late = steps[steps.len() - 2].h;
        assert!(
            late > 2.0 * first,
            "steps grow once the transient has died: {first} → {late}"
        );
    }

    #[test]
    fn root_finding_locates_crossings() {
        let r = find_root(f64::sin, 3.0, 3.5, 3f64.sin(), 3.5f64.sin(), 1e-14);
        assert!((r - std::f64::consts::PI).abs() < 1e-12);
        assert!(
            r >= std::f64::consts::PI - 1e-14,
            "the root is approached from the far side"
        );
    }

    #[test]
    fn linear_steps_interpolate_linearly() {
        let s = DenseStep::linear(1.0, 3.0, [0.0, 10.0], [4.0, 10.0]);
        assert_eq!(s.at(2.0), [2.0, 10.0]);
        assert_eq!(s.at(3.0), [4.0, 10.0]);
    }
}
