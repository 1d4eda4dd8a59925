//! Kresling cell geometry, stable states and truss (bar) energy with closed-form derivatives.

use std::f64::consts::PI;

/// One Kresling cell: an n-gon of circumradius R whose top face is twisted by θ at height H.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kresling {
    /// Number of polygon sides n.
    pub sides: usize,
    /// Circumradius R, mm.
    pub radius_mm: f64,
    /// Folded stable state (H1, θ1), mm and rad.
    pub h1_mm: f64,
    pub theta1_rad: f64,
    /// Deployed stable state (H2, θ2), mm and rad.
    pub h2_mm: f64,
    pub theta2_rad: f64,
    /// Stress-free lengths of the short (a) and long (b) diagonals, mm.
    pub a0_mm: f64,
    pub b0_mm: f64,
    /// Bar stiffness of the short and long diagonals, N/mm.
    pub ka_n_per_mm: f64,
    pub kb_n_per_mm: f64,
    /// sin and cos of the vertex offset 2π/n between the two diagonals.
    offset_sin_cos: (f64, f64),
}

/// Energy and its first and second partial derivatives at one (H, θ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyDerivs {
    /// E, N·mm (= mJ).
    pub e: f64,
    /// ∂E/∂H, N.
    pub e_h: f64,
    /// ∂E/∂θ, N·mm/rad.
    pub e_t: f64,
    pub e_hh: f64,
    pub e_ht: f64,
    pub e_tt: f64,
}

/// One diagonal's length and derivatives for the offset angle of its far vertex.
struct Bar {
    len: f64,
    d_h: f64,
    d_t: f64,
    d_hh: f64,
    d_ht: f64,
    d_tt: f64,
}

impl Kresling {
    /// Builds a cell from its folded state; the deployed state follows from docs/model.md §2.
    /// The caller guarantees a valid geometry (`Params::validate`).
    pub fn new(sides: usize, radius_mm: f64, h1_mm: f64, theta1_rad: f64, k_n_per_mm: f64) -> Self {
        let n = sides as f64;
        let theta2 = PI - 2.0 * PI / n - theta1_rad;
        let r = radius_mm;
        let h2 = (h1_mm * h1_mm
            + 4.0 * r * r * (PI / n).cos() * ((theta1_rad - theta2) / 2.0).sin())
        .sqrt();
        let mut cell = Kresling {
            sides,
            radius_mm,
            h1_mm,
            theta1_rad,
            h2_mm: h2,
            theta2_rad: theta2,
            a0_mm: 0.0,
            b0_mm: 0.0,
            ka_n_per_mm: k_n_per_mm,
            kb_n_per_mm: k_n_per_mm,
            offset_sin_cos: (2.0 * PI / n).sin_cos(),
        };
        cell.a0_mm = cell.a(h1_mm, theta1_rad);
        cell.b0_mm = cell.b(h1_mm, theta1_rad);
        cell
    }

    /// Polygon edge c = 2R sin(π/n), mm.
    pub fn edge_mm(&self) -> f64 {
        2.0 * self.radius_mm * (PI / self.sides as f64).sin()
    }

    /// Stroke S = H2 − H1, mm.
    pub fn stroke_mm(&self) -> f64 {
        self.h2_mm - self.h1_mm
    }

    /// Twist per cell Δθ = θ1 − θ2, rad.
    pub fn twist_rad(&self) -> f64 {
        self.theta1_rad - self.theta2_rad
    }

    /// Short diagonal a(H, θ), mm.
    pub fn a(&self, h: f64, theta: f64) -> f64 {
        let s = (theta / 2.0).sin();
        (h * h + 4.0 * self.radius_mm * self.radius_mm * s * s).sqrt()
    }

    /// Long diagonal b(H, θ), mm.
    pub fn b(&self, h: f64, theta: f64) -> f64 {
        self.a(h, theta + 2.0 * PI / self.sides as f64)
    }

    /// A diagonal whose far vertex sits at angle φ from its near one, given sin φ and cos φ:
    /// len² = H² + 2R²(1 − cos φ).
    fn bar(&self, h: f64, (s, c): (f64, f64)) -> Bar {
        let r2 = self.radius_mm * self.radius_mm;
        let len = (h * h + 2.0 * r2 * (1.0 - c)).sqrt();
        // One division: every derivative carries a factor 1/len.
        let inv = 1.0 / len;
        let d_h = h * inv;
        let d_t = r2 * s * inv;
        Bar {
            len,
            d_h,
            d_t,
            d_hh: (1.0 - d_h * d_h) * inv,
            d_ht: -d_h * d_t * inv,
            d_tt: (r2 * c - d_t * d_t) * inv,
        }
    }

    /// sin and cos of θ and of θ + 2π/n, from one sin/cos evaluation.
    fn angles(&self, theta: f64) -> ((f64, f64), (f64, f64)) {
        let (s, c) = theta.sin_cos();
        let (so, co) = self.offset_sin_cos;
        ((s, c), (s * co + c * so, c * co - s * so))
    }

    /// Truss energy E(H, θ) = (n/2)[k_a (a − a0)² + k_b (b − b0)²], N·mm.
    pub fn energy(&self, h: f64, theta: f64) -> f64 {
        let da = self.a(h, theta) - self.a0_mm;
        let db = self.b(h, theta) - self.b0_mm;
        0.5 * self.sides as f64 * (self.ka_n_per_mm * da * da + self.kb_n_per_mm * db * db)
    }

    /// E and its closed-form first and second derivatives.
    pub fn derivs(&self, h: f64, theta: f64) -> EnergyDerivs {
        let n = self.sides as f64;
        let (ta, tb) = self.angles(theta);
        let (a, b) = (self.bar(h, ta), self.bar(h, tb));
        let (ka, kb) = (self.ka_n_per_mm, self.kb_n_per_mm);
        let (ea, eb) = (a.len - self.a0_mm, b.len - self.b0_mm);
        EnergyDerivs {
            e: 0.5 * n * (ka * ea * ea + kb * eb * eb),
            e_h: n * (ka * ea * a.d_h + kb * eb * b.d_h),
            e_t: n * (ka * ea * a.d_t + kb * eb * b.d_t),
            e_hh: n * (ka * (a.d_h * a.d_h + ea * a.d_hh) + kb * (b.d_h * b.d_h + eb * b.d_hh)),
            e_ht: n * (ka * (a.d_h * a.d_t + ea * a.d_ht) + kb * (b.d_h * b.d_t + eb * b.d_ht)),
            e_tt: n * (ka * (a.d_t * a.d_t + ea * a.d_tt) + kb * (b.d_t * b.d_t + eb * b.d_tt)),
        }
    }

    /// ∂E/∂θ and ∂²E/∂θ² only (the inner loop of the drive), with one sin/cos pair.
    pub fn theta_derivs(&self, h: f64, theta: f64) -> (f64, f64) {
        let n = self.sides as f64;
        let r2 = self.radius_mm * self.radius_mm;
        let (s, c) = theta.sin_cos();
        let (sa, ca) = self.offset_sin_cos;
        let (sb, cb) = (s * ca + c * sa, c * ca - s * sa);
        let mut out = (0.0, 0.0);
        for (k, l0, sn, cs) in [
            (self.ka_n_per_mm, self.a0_mm, s, c),
            (self.kb_n_per_mm, self.b0_mm, sb, cb),
        ] {
            let len = (h * h + 2.0 * r2 * (1.0 - cs)).sqrt();
            let inv = 1.0 / len;
            let d_t = r2 * sn * inv;
            let d_tt = (r2 * cs - d_t * d_t) * inv;
            let e = len - l0;
            out.0 += n * k * e * d_t;
            out.1 += n * k * (d_t * d_t + e * d_tt);
        }
        out
    }

    /// Kinematic height H_kin at twist θ: argmin_H (a − a0)² + (b − b0)² (docs/model.md §4).
    ///
    /// With u = H², the stationarity condition a0/a + b0/b = 2 is strictly decreasing and convex
    /// in u, so the minimiser is unique and Newton from u = 0 converges monotonically.
    pub fn kinematic_height(&self, theta: f64) -> f64 {
        let r2 = self.radius_mm * self.radius_mm;
        let big_a = 2.0 * r2 * (1.0 - theta.cos());
        let big_b = 2.0 * r2 * (1.0 - (theta + 2.0 * PI / self.sides as f64).cos());
        let g = |u: f64| {
            let (sa, sb) = ((u + big_a).sqrt(), (u + big_b).sqrt());
            let val = self.a0_mm / sa + self.b0_mm / sb - 2.0;
            let der = -0.5 * self.a0_mm / (sa * sa * sa) - 0.5 * self.b0_mm / (sb * sb * sb);
            (val, der)
        };
        let mut u = 0.0;
        if g(u).0 <= 0.0 {
            return 0.0;
        }
        for _ in 0..100 {
            let (val, der) = g(u);
            let step = -val / der;
            u += step;
            if step.abs() <= 1e-15 * u.max(1.0) {
                break;
            }
        }
        u.sqrt()
    }
}
