//! The compliant servo drive of the active cell (docs/model.md §3) and the free-twist force curve
//! a universal testing machine measures (docs/model.md §2).

use super::kresling::{EnergyDerivs, Kresling};
use super::solve1d::{bisect, descend_to_min, descend_to_min_last_step, find_root, golden};

/// A Newton step of the twist solve shorter than this is taken by extrapolating the state
/// evaluated before it rather than by evaluating the cell again (see [`Drive::state`]), rad.
const LAST_STEP_RAD: f64 = 1e-5;

/// The active cell driven through a torsional compliance k_t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub cell: Kresling,
    /// k_t, N·mm/rad.
    pub kt_nmm_per_rad: f64,
}

/// The quasi-static state of the active cell at one (H, φc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveState {
    /// Twist θ* minimising V, rad.
    pub theta: f64,
    /// Force on the plate F_c = −∂E/∂H at (H, θ*), N (positive pushes forward).
    pub force_n: f64,
    /// Servo torque demand k_t (φc − (θ1 − θ*)), N·mm.
    pub torque_nmm: f64,
    /// Truss energy E(H, θ*), mJ.
    pub truss_mj: f64,
    /// Drive-spring energy ½ k_t (φc − (θ1 − θ*))², mJ.
    pub spring_mj: f64,
    /// Where the state was evaluated: H (mm) and φc (rad).
    pub h_mm: f64,
    pub phic_rad: f64,
    /// Sensitivities of θ* (implicit function theorem on V_θ = 0): ∂θ*/∂H (rad/mm), ∂θ*/∂φc.
    pub dtheta_dh: f64,
    pub dtheta_dphic: f64,
}

impl Drive {
    /// Spring stretch φc − (θ1 − θ).
    fn stretch(&self, theta: f64, phic: f64) -> f64 {
        phic - (self.cell.theta1_rad - theta)
    }

    /// θ*(H, φc) followed continuously from `theta_ref` (the last θ*).
    pub fn theta_star(&self, h: f64, phic: f64, theta_ref: f64) -> f64 {
        let kt = self.kt_nmm_per_rad;
        descend_to_min(theta_ref, |th| {
            let (e_t, e_tt) = self.cell.theta_derivs(h, th);
            (e_t + kt * self.stretch(th, phic), e_tt + kt)
        })
    }

    /// Full quasi-static state of the cell at (H, φc), continuing from `theta_ref`.
    ///
    /// The state is evaluated at the last iterate of the twist solve, which is within its
    /// 1e-12 rad tolerance of θ*, so no extra evaluation is spent on it.
    pub fn state(&self, h: f64, phic: f64, theta_ref: f64) -> DriveState {
        let kt = self.kt_nmm_per_rad;
        let mut last = (theta_ref, None);
        let (_, untaken) = descend_to_min_last_step(
            theta_ref,
            |th| {
                let d = self.cell.derivs(h, th);
                last = (th, Some(d));
                (d.e_t + kt * self.stretch(th, phic), d.e_tt + kt)
            },
            LAST_STEP_RAD,
        );
        match (last, untaken) {
            // The last Newton step δ, taken by Taylor expansion of what was evaluated before it
            // (E to second order, its first derivatives to first): the neglected terms are of
            // order δ² ≤ 1e-10, as is Newton's own error after the step: four orders below
            // what the integrator resolves (rtol 1e-6).
            ((theta, Some(d)), Some(step)) => {
                let moved = EnergyDerivs {
                    e: d.e + step * (d.e_t + 0.5 * step * d.e_tt),
                    e_h: d.e_h + step * d.e_ht,
                    e_t: d.e_t + step * d.e_tt,
                    ..d
                };
                self.build_state(h, phic, theta + step, &moved)
            }
            ((theta, Some(d)), None) => self.build_state(h, phic, theta, &d),
            ((theta, None), _) => self.state_at(h, phic, theta),
        }
    }

    /// θ*(H, φc) continued from a nearby state `prev` of the same branch: the solve starts from
    /// the first-order prediction θ + ∂θ*/∂H ΔH + ∂θ*/∂φc Δφc (capped at 0.05 rad), which
    /// usually leaves one Newton step to take.
    pub fn follow(&self, h: f64, phic: f64, prev: &DriveState) -> DriveState {
        let predicted =
            prev.dtheta_dh * (h - prev.h_mm) + prev.dtheta_dphic * (phic - prev.phic_rad);
        let start = prev.theta
            + if predicted.is_finite() {
                predicted.clamp(-0.05, 0.05)
            } else {
                0.0
            };
        self.state(h, phic, start)
    }

    fn build_state(&self, h: f64, phic: f64, theta: f64, d: &EnergyDerivs) -> DriveState {
        let s = self.stretch(theta, phic);
        let kt = self.kt_nmm_per_rad;
        let v_tt = d.e_tt + kt;
        DriveState {
            theta,
            force_n: -d.e_h,
            torque_nmm: kt * s,
            truss_mj: d.e,
            spring_mj: 0.5 * kt * s * s,
            h_mm: h,
            phic_rad: phic,
            dtheta_dh: -d.e_ht / v_tt,
            dtheta_dphic: -kt / v_tt,
        }
    }

    /// The state at a given twist θ (no minimisation).
    pub fn state_at(&self, h: f64, phic: f64, theta: f64) -> DriveState {
        self.build_state(h, phic, theta, &self.cell.derivs(h, theta))
    }
}

/// One point of the free-twist curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeTwistPoint {
    /// H, mm.
    pub h_mm: f64,
    /// θ_zt(H), rad.
    pub theta_rad: f64,
    /// F_zt(H) = dE/dH along the curve, N (positive resists extension).
    pub force_n: f64,
    /// E(H, θ_zt(H)), mJ.
    pub energy_mj: f64,
}

/// θ_zt(H): the twist minimising E at height H, followed continuously from `theta_ref`.
pub fn free_twist_theta(cell: &Kresling, h: f64, theta_ref: f64) -> f64 {
    descend_to_min(theta_ref, |th| cell.theta_derivs(h, th))
}

fn free_point(cell: &Kresling, h: f64, theta_ref: f64) -> FreeTwistPoint {
    let theta = free_twist_theta(cell, h, theta_ref);
    let d = cell.derivs(h, theta);
    FreeTwistPoint {
        h_mm: h,
        theta_rad: theta,
        force_n: d.e_h,
        energy_mj: d.e,
    }
}

/// The free-twist curve from H1 to H2 at `samples` + 1 evenly spaced heights, continued from
/// the folded state.
pub fn free_twist_curve(cell: &Kresling, samples: usize) -> Vec<FreeTwistPoint> {
    let mut theta = cell.theta1_rad;
    (0..=samples)
        .map(|i| {
            let h = cell.h1_mm + cell.stroke_mm() * i as f64 / samples as f64;
            let p = free_point(cell, h, theta);
            theta = p.theta_rad;
            p
        })
        .collect()
}

/// The snap height of [`free_twist_summary`] (where the free-twist force first turns from
/// resisting to pushing: the energy maximum between the stable states), found with a coarse
/// walk along the curve and regula falsi instead of the summary's 2000 samples: cheap enough
/// for every design of a tolerance study. The stroke is walked in 64 steps, continued from the
/// folded state as the curve is; the first sign change from + to − is refined to 1e-11 mm
/// (Illinois). Where the force never turns, H2.
pub fn snap_height_mm(cell: &Kresling) -> f64 {
    const WALK: usize = 64;
    let mut theta = cell.theta1_rad;
    let mut prev: Option<FreeTwistPoint> = None;
    for i in 1..=WALK {
        let h = cell.h1_mm + cell.stroke_mm() * i as f64 / WALK as f64;
        let p = free_point(cell, h, theta);
        theta = p.theta_rad;
        if let Some(a) = prev
            && a.force_n > 0.0
            && p.force_n <= 0.0
        {
            return find_root(
                |h| free_point(cell, h, a.theta_rad).force_n,
                a.h_mm,
                p.h_mm,
                a.force_n,
                p.force_n,
                1e-11,
            );
        }
        prev = Some(p);
    }
    cell.h2_mm
}

/// Derived numbers of the free-twist curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeTwistSummary {
    /// Height where F_zt crosses zero between the stable states (the energy maximum), mm.
    pub snap_height_mm: f64,
    /// Largest resisting force and where it occurs.
    pub peak_force_n: f64,
    pub peak_h_mm: f64,
    /// Most negative force and where it occurs.
    pub min_force_n: f64,
    pub min_h_mm: f64,
    /// Energy barrier E(snap height) − E(H1), mJ.
    pub barrier_mj: f64,
}

/// Locates the snap height, force extrema and barrier of the free-twist curve.
pub fn free_twist_summary(cell: &Kresling) -> FreeTwistSummary {
    const SAMPLES: usize = 2000;
    let curve = free_twist_curve(cell, SAMPLES);
    // Refines an extremum of F between samples i−1 and i+1 by golden-section search.
    let refine = |i: usize, sign: f64| -> FreeTwistPoint {
        let i = i.clamp(1, SAMPLES - 1);
        let theta_ref = curve[i].theta_rad;
        let h = golden(curve[i - 1].h_mm, curve[i + 1].h_mm, |h| {
            -sign * free_point(cell, h, theta_ref).force_n
        });
        free_point(cell, h, theta_ref)
    };
    let imax = (0..=SAMPLES)
        .max_by(|&a, &b| curve[a].force_n.total_cmp(&curve[b].force_n))
        .unwrap_or(0);
    let imin = (0..=SAMPLES)
        .min_by(|&a, &b| curve[a].force_n.total_cmp(&curve[b].force_n))
        .unwrap_or(0);
    let peak = refine(imax, 1.0);
    let min = refine(imin, -1.0);
    // First + → − sign change after the peak, refined by bisection.
    let iz = (imax..SAMPLES)
        .find(|&i| curve[i].force_n > 0.0 && curve[i + 1].force_n <= 0.0)
        .unwrap_or(SAMPLES - 1);
    let theta_ref = curve[iz].theta_rad;
    let h_snap = bisect(curve[iz].h_mm, curve[iz + 1].h_mm, |h| {
        free_point(cell, h, theta_ref).force_n
    });
    let snap = free_point(cell, h_snap, theta_ref);
    FreeTwistSummary {
        snap_height_mm: snap.h_mm,
        peak_force_n: peak.force_n,
        peak_h_mm: peak.h_mm,
        min_force_n: min.force_n,
        min_h_mm: min.h_mm,
        barrier_mj: snap.energy_mj,
    }
}
