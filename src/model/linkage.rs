//! The two-tower vector loop (the paper's eqs. 6–10 as fixed in docs/model.md §6): link lengths
//! of both towers → middle-link heading β, front-plate heading ψ and the front-plate pose.

use super::solve1d::{bisect, golden};
use std::f64::consts::PI;

/// Solved pose of the front plate, in the back-plate frame (origin at its centre, +Y forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopPose {
    /// Heading of the middle links β, rad (counter-clockwise positive).
    pub beta_rad: f64,
    /// Heading of the front plate ψ, rad (counter-clockwise positive).
    pub psi_rad: f64,
    /// |closure error| of the loop, mm.
    pub residual_mm: f64,
    /// Front ends of the left and right towers, mm.
    pub left_mm: [f64; 2],
    pub right_mm: [f64; 2],
    /// Front-plate centroid (midpoint of the two ends), mm.
    pub centroid_mm: [f64; 2],
}

/// u(γ) = (−sin γ, cos γ): the unit vector at heading γ (docs/model.md §6), the one definition
/// the model and the scene use.
pub fn u(gamma: f64) -> [f64; 2] {
    let (s, c) = gamma.sin_cos();
    [-s, c]
}

/// V(ψ) = l(cos ψ, sin ψ) − (l, 0) − Δ1 u(0) − Δ3 u(ψ), which must equal Δ2 u(β).
fn v(l: f64, d1: f64, d3: f64, psi: f64) -> [f64; 2] {
    let (s, c) = psi.sin_cos();
    [l * c - l + d3 * s, l * s - d1 - d3 * c]
}

/// Closure residual |(l,0) + Δ1 u(0) + Δ2 u(β) + Δ3 u(ψ) − l(cos ψ, sin ψ)|.
pub fn residual(l: f64, d: [f64; 3], beta: f64, psi: f64) -> f64 {
    let vv = v(l, d[0], d[2], psi);
    let ub = u(beta);
    ((d[1] * ub[0] - vv[0]).powi(2) + (d[1] * ub[1] - vv[1]).powi(2)).sqrt()
}

/// Builds the pose for a given (β, ψ).
pub fn pose_from_angles(l: f64, left: [f64; 3], right: [f64; 3], beta: f64, psi: f64) -> LoopPose {
    let walk = |x0: f64, r: [f64; 3]| {
        let (a, b, c) = (u(0.0), u(beta), u(psi));
        [
            x0 + r[0] * a[0] + r[1] * b[0] + r[2] * c[0],
            r[0] * a[1] + r[1] * b[1] + r[2] * c[1],
        ]
    };
    let pl = walk(-l / 2.0, left);
    let pr = walk(l / 2.0, right);
    let d = [right[0] - left[0], right[1] - left[1], right[2] - left[2]];
    LoopPose {
        beta_rad: beta,
        psi_rad: psi,
        residual_mm: residual(l, d, beta, psi),
        left_mm: pl,
        right_mm: pr,
        centroid_mm: [(pl[0] + pr[0]) / 2.0, (pl[1] + pr[1]) / 2.0],
    }
}

const SAMPLES: usize = 720;

/// Solves the vector loop for link lengths `left`, `right` (mm, back to front) and plate
/// spacing `l` (mm). `prev` = the previous (β, ψ) to continue from, if any.
///
/// Squaring out β leaves one equation in ψ, |V(ψ)|² = Δ2², solved by bracketing and bisection
/// over ψ ∈ (−π, π); β then follows from the direction of V/Δ2. Of the roots, only those with
/// the middle links pointing forward (cos β > 0) are physical; the one nearest `prev` (else the
/// one with the smallest joint angles) is taken. When Δ2 = 0 the middle links form a
/// parallelogram and β is free: ψ minimises |V|, and β = ψ/2 (equal stiffness at the relief
/// joints). When no ψ closes the loop, β = ψ/2 is kept and ψ minimises the residual, which is
/// returned with the pose.
///
/// Mirror symmetry is exact: swapping the towers gives the mirrored pose bit for bit, because
/// the pair is always solved in one order (the tower with the lexicographically smaller links
/// on the left) and mirrored back when it came the other way round. Solving both orders
/// separately differs by rounding, and near |ψ| = 180° (where ±π meet) by up to 1e-5 mm.
pub fn solve_loop(l: f64, left: [f64; 3], right: [f64; 3], prev: Option<(f64, f64)>) -> LoopPose {
    let swapped = left
        .iter()
        .zip(&right)
        .map(|(a, b)| a.total_cmp(b))
        .find(|o| o.is_ne())
        .is_some_and(|o| o.is_gt());
    if !swapped {
        return solve_in_order(l, left, right, prev);
    }
    let m = solve_in_order(l, right, left, prev.map(|(b, p)| (-b, -p)));
    LoopPose {
        beta_rad: -m.beta_rad,
        psi_rad: -m.psi_rad,
        residual_mm: m.residual_mm,
        left_mm: [-m.right_mm[0], m.right_mm[1]],
        right_mm: [-m.left_mm[0], m.left_mm[1]],
        centroid_mm: [-m.centroid_mm[0], m.centroid_mm[1]],
    }
}

/// [`solve_loop`] for the pair in the order given.
fn solve_in_order(l: f64, left: [f64; 3], right: [f64; 3], prev: Option<(f64, f64)>) -> LoopPose {
    let d = [right[0] - left[0], right[1] - left[1], right[2] - left[2]];
    let (d1, d2, d3) = (d[0], d[1], d[2]);
    let scale = l.abs().max(1.0);
    let norm2 = |psi: f64| {
        let vv = v(l, d1, d3, psi);
        vv[0] * vv[0] + vv[1] * vv[1]
    };
    let grid = |i: usize| -PI + 2.0 * PI * i as f64 / SAMPLES as f64;
    if d2.abs() <= 1e-12 * scale {
        // Parallelogram: with Δ1 = Δ3 = D the loop closes at tan(ψ/2) = D/l; otherwise take the
        // least-squares ψ. β = ψ/2 either way.
        let psi = if d1 == d3 {
            2.0 * (d1 / l).atan()
        } else {
            let guess = 2.0 * ((d1 + d3) / (2.0 * l)).atan();
            min_norm_near(l, d1, d3, guess)
        };
        return pose_from_angles(l, left, right, psi / 2.0, psi);
    }
    let h = |psi: f64| norm2(psi) - d2 * d2;
    let beta_of = |psi: f64| {
        let vv = v(l, d1, d3, psi);
        // Δ2 u(β) = V  ⇒  (−sin β, cos β) = V / Δ2.
        (-vv[0] / d2).atan2(vv[1] / d2)
    };
    // Continuation: walk out from the previous ψ to the nearest sign change of h.
    if let Some((_, psi_prev)) = prev {
        let step = 2.5e-3;
        let h0 = h(psi_prev);
        let found = (1..=20).find_map(|i| {
            [1.0, -1.0].into_iter().find_map(|sgn| {
                let (a, b) = (
                    psi_prev + sgn * step * (i - 1) as f64,
                    psi_prev + sgn * step * i as f64,
                );
                (h(b) * h0 <= 0.0).then(|| bisect(a, b, h))
            })
        });
        if let Some(root) = found {
            let beta = beta_of(root);
            if beta.cos() > 0.0 {
                return pose_from_angles(l, left, right, beta, root);
            }
        }
    }
    let mut hv = [0.0; SAMPLES + 1];
    for (i, v) in hv.iter_mut().enumerate() {
        *v = h(grid(i));
    }
    let mut roots = Vec::new();
    for i in 0..SAMPLES {
        if hv[i] == 0.0 {
            roots.push(grid(i));
        } else if hv[i] * hv[i + 1] < 0.0 {
            roots.push(bisect(grid(i), grid(i + 1), h));
        }
        // A pair of close roots between samples hides in a local minimum of h.
        if i > 0 && hv[i] > 0.0 && hv[i] <= hv[i - 1] && hv[i] <= hv[i + 1] {
            let m = min_norm(l, d1, d3, grid(i - 1), grid(i + 1));
            if h(m) < 0.0 {
                roots.push(bisect(grid(i - 1).max(m - 2.0 * PI / SAMPLES as f64), m, h));
                roots.push(bisect(m, grid(i + 1).min(m + 2.0 * PI / SAMPLES as f64), h));
            }
        }
    }
    let physical = roots
        .into_iter()
        .map(|p| (beta_of(p), p))
        .filter(|(b, _)| b.cos() > 0.0);
    let cost = |(b, p): (f64, f64)| match prev {
        Some((_, pp)) => (p - pp).abs(),
        None => b.abs() + (p - b).abs(),
    };
    if let Some((beta, psi)) = physical.min_by(|a, b| cost(*a).total_cmp(&cost(*b))) {
        return pose_from_angles(l, left, right, beta, psi);
    }
    // No closure (the middle links are too close in length for the end links to be bridged):
    // keep the tie-break of the parallelogram, β = ψ/2, and take the ψ that minimises the
    // residual there. This joins the Δ2 = 0 case continuously; the residual is reported.
    let res = |psi: f64| residual(l, d, psi / 2.0, psi);
    // d/dψ of the squared residual |Δ2 u(ψ/2) − V(ψ)|², for a bisection to full precision.
    let slope = |psi: f64| {
        let (vv, ub) = (v(l, d1, d3, psi), u(psi / 2.0));
        let (s, c) = psi.sin_cos();
        let (sh, ch) = (psi / 2.0).sin_cos();
        let r = [d2 * ub[0] - vv[0], d2 * ub[1] - vv[1]];
        let dr = [
            -d2 * ch / 2.0 - (-l * s + d3 * c),
            -d2 * sh / 2.0 - (l * c + d3 * s),
        ];
        2.0 * (r[0] * dr[0] + r[1] * dr[1])
    };
    let best = (1..SAMPLES)
        .min_by(|&a, &b| res(grid(a)).total_cmp(&res(grid(b))))
        .unwrap_or(SAMPLES / 2);
    let (a, b) = (grid(best - 1), grid(best + 1));
    let psi = if slope(a) < 0.0 && slope(b) > 0.0 {
        bisect(a, b, slope)
    } else {
        golden(a, b, res)
    };
    pose_from_angles(l, left, right, psi / 2.0, psi)
}

/// d/dψ |V(ψ)|².
fn norm2_slope(l: f64, d1: f64, d3: f64, psi: f64) -> f64 {
    let (s, c) = psi.sin_cos();
    let vv = v(l, d1, d3, psi);
    2.0 * vv[0] * (-l * s + d3 * c) + 2.0 * vv[1] * (l * c + d3 * s)
}

/// Minimiser of |V|² on [a, b] (a bracket around a sampled local minimum), by bisection on the
/// slope: precise to rounding, so mirrored inputs give mirrored answers.
fn min_norm(l: f64, d1: f64, d3: f64, a: f64, b: f64) -> f64 {
    let (sa, sb) = (norm2_slope(l, d1, d3, a), norm2_slope(l, d1, d3, b));
    if sa >= 0.0 {
        return a;
    }
    if sb <= 0.0 {
        return b;
    }
    bisect(a, b, |p| norm2_slope(l, d1, d3, p))
}

/// Local minimiser of |V|² nearest `guess`.
fn min_norm_near(l: f64, d1: f64, d3: f64, guess: f64) -> f64 {
    let dir = if norm2_slope(l, d1, d3, guess) > 0.0 {
        -1.0
    } else {
        1.0
    };
    let step = 2.0 * PI / SAMPLES as f64;
    let mut a = guess;
    for _ in 0..SAMPLES {
        let b = a + dir * step;
        if norm2_slope(l, d1, d3, b) * dir >= 0.0 {
            return if dir > 0.0 {
                min_norm(l, d1, d3, a, b)
            } else {
                min_norm(l, d1, d3, b, a)
            };
        }
        a = b;
    }
    guess
}
