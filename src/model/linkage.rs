//! The two-tower vector loop (the paper's eqs. 6–10 as fixed in docs/model.md §6): link lengths
//! of both towers → middle-link heading β, front-plate heading ψ and the front-plate pose.

use super::solve1d::{bisect, brent, golden};
use std::f64::consts::{FRAC_PI_2, PI};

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
    v_sin_cos(l, d1, d3, psi.sin_cos())
}

/// V at the ψ whose sine and cosine are given.
fn v_sin_cos(l: f64, d1: f64, d3: f64, (s, c): (f64, f64)) -> [f64; 2] {
    [l * c - l + d3 * s, l * s - d1 - d3 * c]
}

/// ψ at point i of the loop's scan of (−π, π].
fn grid(i: usize) -> f64 {
    -PI + 2.0 * PI * i as f64 / SAMPLES as f64
}

/// sin and cos of each scan point ψ_i and of ψ_i/2, evaluated once for every loop solve (the
/// scans are most of a solve's cost otherwise): the same values as evaluating them in place.
static GRID_SIN_COS: std::sync::LazyLock<[[(f64, f64); 2]; SAMPLES + 1]> =
    std::sync::LazyLock::new(|| {
        std::array::from_fn(|i| [grid(i).sin_cos(), (grid(i) / 2.0).sin_cos()])
    });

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
/// joints). When no admissible root closes the loop, the pose is the admissible one nearest to
/// closing it, with the joint angles as a tie-break of small weight (`nearest_admissible`); its
/// residual is returned with the pose.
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
    // Near a mechanism the joints share in deciding the middle links' heading (see
    // `nearest_admissible`); elsewhere the closure is exact.
    let w_mechanism = mechanism_weight(d2);
    if w_mechanism > NEGLIGIBLE_WEIGHT {
        let (beta, psi) = nearest_admissible(l, d1, d2, d3, w_mechanism);
        return pose_from_angles(l, left, right, beta, psi);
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
    for (i, h) in hv.iter_mut().enumerate() {
        let vv = v_sin_cos(l, d1, d3, GRID_SIN_COS[i][0]);
        *h = vv[0] * vv[0] + vv[1] * vv[1] - d2 * d2;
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
    // No admissible closure: no ψ closes the loop (the middle links are too close in length for
    // the end links to be bridged), or every closing root has the middle links pointing
    // sideways or back (cos β ≤ 0). Take the nearest admissible pose (see `nearest_admissible`):
    // the limit of the closing branch where it leaves the admissible set or two of its roots
    // merge, and of the parallelogram's tie-break as Δ2 → 0.
    let (beta, psi) = nearest_admissible(l, d1, d2, d3, w_mechanism);
    pose_from_angles(l, left, right, beta, psi)
}

/// Weight λ of the joints in [`nearest_admissible`], mm/rad: where they decide, sharing a turn
/// unequally by 1 rad between the two joints weighs as much as a closure error of 1 mm.
const JOINT_WEIGHT_MM: f64 = 1.0;

/// How closely J's minimum over ψ is located, rad.
const PSI_TOL_RAD: f64 = 1e-12;

/// Mismatch δ of the middle links below which the loop counts as near a mechanism, mm.
const MECHANISM_MM: f64 = 0.05;

/// A joint weight below this (mm²) changes no pose by more than rounding: the closure is exact.
const NEGLIGIBLE_WEIGHT: f64 = 1e-24;

/// The joints' weight from the middle links' mismatch alone: λ² exp(−(Δ2/δ)²), the full λ² at
/// the parallelogram (Δ2 = 0) and below [`NEGLIGIBLE_WEIGHT`] once |Δ2| > 0.37 mm.
fn mechanism_weight(d2: f64) -> f64 {
    JOINT_WEIGHT_MM.powi(2) * (-(d2 / MECHANISM_MM).powi(2)).exp()
}

/// The admissible pose that comes nearest to closing the loop, with the relief joints deciding
/// what closure leaves (nearly) free: (β, ψ) minimising
/// J = |Δ2 u(β) − V(ψ)|² + 2w (β − ψ/2)² over ψ and |β| ≤ π/2.
///
/// The first term is the squared closure error. The second is how unequally the two relief
/// joints, of equal stiffness, share the turn ψ (their angles β and ψ − β): the parallelogram's
/// tie-break, β = ψ/2 when Δ2 = 0. Its weight is the larger of two:
/// - `w_mechanism`, λ² exp(−(Δ2/δ)²): where the middle links differ by less than about δ,
///   closure pins their heading only through a mismatch of micrometres, and it would swing
///   through 180° for a change in the links of that size;
/// - λ² min(1, (r0/Δ2)²), with r0 the least closure error any admissible heading reaches: where
///   the loop cannot close, and the error left is of the size of the mismatch, the heading hardly
///   changes it. Where the loop is about to close (r0 → 0) this weight vanishes, and the pose is
///   the limit of the closing branch, whether the branch leaves the admissible set (β → ±90°) or
///   two of its roots merge.
fn nearest_admissible(l: f64, d1: f64, d2: f64, d3: f64, w_mechanism: f64) -> (f64, f64) {
    let step = 2.0 * PI / SAMPLES as f64;
    // Without the joints, the best β at ψ is V's own heading where admissible (closure error
    // ||V| − |Δ2||), else the nearer end ±π/2.
    // (u(β_V) is V/Δ2 made a unit vector, so cos β_V ≥ 0 where V_y Δ2 ≥ 0; the nearer end
    // leaves (|V_x| − |Δ2|)² + V_y².)
    let closure_at = |vv: [f64; 2]| {
        if vv[1] * d2 >= 0.0 {
            (vv[0].hypot(vv[1]) - d2.abs()).powi(2)
        } else {
            (vv[0].abs() - d2.abs()).powi(2) + vv[1] * vv[1]
        }
    };
    let closure = |psi: f64| closure_at(v(l, d1, d3, psi));
    let mut vs = [[0.0; 2]; SAMPLES + 1];
    let mut cv = [0.0; SAMPLES + 1];
    for i in 0..=SAMPLES {
        vs[i] = v_sin_cos(l, d1, d3, GRID_SIN_COS[i][0]);
        cv[i] = closure_at(vs[i]);
    }
    let r0_sq = (1..SAMPLES)
        .filter(|&i| cv[i] <= cv[i - 1] && cv[i] <= cv[i + 1])
        .map(|i| closure(golden(grid(i - 1), grid(i + 1), closure)))
        .fold(f64::INFINITY, f64::min);
    let w = w_mechanism.max(JOINT_WEIGHT_MM.powi(2) * (r0_sq / (d2 * d2)).min(1.0));
    // J at ψ is at most its value at either of those headings or at the joints' own choice
    // β = ψ/2: the local minima of that bound bracket J's.
    let mut bound = [0.0; SAMPLES + 1];
    for (i, b) in bound.iter_mut().enumerate() {
        let psi = grid(i);
        let (sh, ch) = GRID_SIN_COS[i][1];
        let ub = [-sh, ch];
        let shared = (d2 * ub[0] - vs[i][0]).powi(2) + (d2 * ub[1] - vs[i][1]).powi(2);
        let beta_v = (-vs[i][0] / d2)
            .atan2(vs[i][1] / d2)
            .clamp(-FRAC_PI_2, FRAC_PI_2);
        *b = shared.min(cv[i] + 0.5 * w * (2.0 * beta_v - psi).powi(2));
    }
    // The local minima of the closure error and of that bound bracket the candidates. A
    // bracket that holds two closing roots (|V| dips below |Δ2| between samples) is split at
    // the dip, so that each part holds one minimum of J.
    let minimum = |c: &[f64; SAMPLES + 1], i: usize| c[i] <= c[i - 1] && c[i] <= c[i + 1];
    let mut brackets: Vec<(f64, f64)> = Vec::new();
    for i in (1..SAMPLES).filter(|&i| minimum(&cv, i) || minimum(&bound, i)) {
        let (a, b) = (grid(i - 1), grid(i + 1));
        let m = min_norm(l, d1, d3, a, b);
        let vm = v(l, d1, d3, m);
        if a < m && m < b && vm[0].hypot(vm[1]) < d2.abs() {
            brackets.extend([(a, m), (m, b)]);
        } else {
            brackets.push((a, b));
        }
    }
    let (mut beta, mut psi, mut best) = (0.0, 0.0, f64::INFINITY);
    for (mut a, mut b) in brackets {
        // J's minimum may lie a little outside the bound's bracket: follow it, a sample at a
        // time, while golden section ends at an edge.
        let f = |psi: f64| best_beta(l, d1, d2, d3, w, psi).1;
        let mut p = brent(a, b, f, PSI_TOL_RAD);
        for _ in 0..8 {
            let shift = if p - a < 1e-9 * step {
                -step
            } else if b - p < 1e-9 * step {
                step
            } else {
                break;
            };
            (a, b) = (a + shift, b + shift);
            p = brent(a, b, f, PSI_TOL_RAD);
        }
        let (bb, j) = best_beta(l, d1, d2, d3, w, p);
        if j < best {
            (beta, psi, best) = (bb, p, j);
        }
    }
    (beta, psi)
}

/// The β ∈ [−π/2, π/2] minimising [`nearest_admissible`]'s J at ψ with joint weight `w`, and
/// that J.
///
/// J(β) = |Δ2 u(β) − V|² + ½w (2β − ψ)². Its minima are the ends and the zeros of
/// ½ J' = Δ2 (V_x cos β + V_y sin β) + w (2β − ψ) where J' turns from − to +: found on 16
/// pieces of [−π/2, π/2] and refined by Newton's method kept inside the piece (bisection where
/// a step would leave it).
fn best_beta(l: f64, d1: f64, d2: f64, d3: f64, w: f64, psi: f64) -> (f64, f64) {
    const PIECES: usize = 16;
    let vv = v(l, d1, d3, psi);
    // J, ½ J' and ½ J'' at β (J from the closure error itself, free of cancellation where
    // it is small).
    let at = |beta: f64| {
        let (sb, cb) = beta.sin_cos();
        let dot = -sb * vv[0] + cb * vv[1];
        let joint = 2.0 * beta - psi;
        (
            (-d2 * sb - vv[0]).powi(2) + (d2 * cb - vv[1]).powi(2) + 0.5 * w * joint * joint,
            d2 * (cb * vv[0] + sb * vv[1]) + w * joint,
            d2 * dot + 2.0 * w,
        )
    };
    let piece = |i: usize| -FRAC_PI_2 + PI * i as f64 / PIECES as f64;
    let mut values = [(0.0, 0.0, 0.0); PIECES + 1];
    for (i, v) in values.iter_mut().enumerate() {
        *v = at(piece(i));
    }
    let mut best = (-FRAC_PI_2, values[0].0);
    if values[PIECES].0 < best.1 {
        best = (FRAC_PI_2, values[PIECES].0);
    }
    for i in 0..PIECES {
        if !(values[i].1 < 0.0 && values[i + 1].1 >= 0.0) {
            continue;
        }
        let (mut lo, mut hi) = (piece(i), piece(i + 1));
        let (mut x, (mut j, mut g, mut h)) = (0.5 * (lo + hi), at(0.5 * (lo + hi)));
        for _ in 0..60 {
            if g < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let newton = x - g / h;
            let next = if h > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - x).abs() < 1e-14 || hi - lo < 1e-14 {
                break;
            }
            x = next;
            (j, g, h) = at(x);
        }
        if j < best.1 {
            best = (x, j);
        }
    }
    best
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
