//! Kresling geometry and free-twist curve against the numbers of docs/model.md §2, and the
//! closed-form derivatives against finite differences.

use peri::model::drive::{free_twist_curve, free_twist_summary};
use peri::model::kresling::Kresling;

fn cell(k: f64) -> Kresling {
    Kresling::new(6, 11.0, 12.0, 85f64.to_radians(), k)
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

#[test]
fn derived_numbers_match_the_spec() {
    let c = cell(2.71);
    close(c.theta2_rad.to_degrees(), 35.0, 1e-9, "theta2");
    close(c.twist_rad().to_degrees(), 50.0, 1e-9, "twist per cell");
    close(c.h2_mm, 17.920, 5e-4, "H2");
    close(c.stroke_mm(), 5.920, 5e-4, "stroke");
    close(c.a0_mm, 19.103, 5e-4, "a0");
    close(c.b0_mm, 24.171, 5e-4, "b0");
    close(c.edge_mm(), 11.0, 1e-12, "edge (2R sin 30°)");
}

#[test]
fn both_stable_states_are_stress_free() {
    let c = cell(2.71);
    close(c.a(c.h2_mm, c.theta2_rad), c.a0_mm, 1e-12, "a at state 2");
    close(c.b(c.h2_mm, c.theta2_rad), c.b0_mm, 1e-12, "b at state 2");
    assert!(c.energy(c.h1_mm, c.theta1_rad).abs() < 1e-20);
    assert!(c.energy(c.h2_mm, c.theta2_rad).abs() < 1e-20);
}

#[test]
fn free_twist_curve_with_unit_stiffness_matches_the_spec() {
    let c = cell(1.0);
    let s = free_twist_summary(&c);
    close(s.peak_force_n, 0.184, 5e-4, "peak force");
    close(s.peak_h_mm - c.h1_mm, 1.63, 5e-3, "peak position");
    close(s.snap_height_mm - c.h1_mm, 3.342, 5e-4, "zero crossing");
    close(s.min_force_n, -0.248, 5e-4, "minimum force");
    close(s.min_h_mm - c.h1_mm, 4.97, 5e-3, "minimum position");
    assert!(s.barrier_mj > 0.0);
}

#[test]
fn forces_scale_with_bar_stiffness() {
    let (a, b) = (
        free_twist_summary(&cell(1.0)),
        free_twist_summary(&cell(2.71)),
    );
    close(b.peak_force_n, 2.71 * a.peak_force_n, 1e-9, "peak");
    close(b.min_force_n, 2.71 * a.min_force_n, 1e-9, "min");
    close(b.barrier_mj, 2.71 * a.barrier_mj, 1e-9, "barrier");
    close(
        b.snap_height_mm,
        a.snap_height_mm,
        1e-9,
        "snap height is geometric",
    );
}

#[test]
fn free_twist_curve_is_bistable_with_three_zeros() {
    let c = cell(2.71);
    let curve = free_twist_curve(&c, 400);
    let s = free_twist_summary(&c);
    assert!(curve[0].force_n.abs() < 1e-9, "zero at s = 0");
    assert!(curve[400].force_n.abs() < 1e-9, "zero at the stroke");
    close(
        curve[400].theta_rad,
        c.theta2_rad,
        1e-6,
        "twist reaches theta2",
    );
    for p in &curve[1..400] {
        let expected_sign = if p.h_mm < s.snap_height_mm { 1.0 } else { -1.0 };
        assert!(
            p.force_n * expected_sign > 0.0,
            "force sign at H = {}: {}",
            p.h_mm,
            p.force_n
        );
    }
    // Energy is the integral of force: compare with the trapezoid rule.
    let mut e = 0.0;
    for w in curve.windows(2) {
        e += 0.5 * (w[0].force_n + w[1].force_n) * (w[1].h_mm - w[0].h_mm);
        close(e, w[1].energy_mj, 1e-4, "energy = ∫F dH");
    }
}

#[test]
fn closed_form_derivatives_match_finite_differences() {
    let c = Kresling::new(5, 9.0, 10.0, 70f64.to_radians(), 1.7);
    let eps = 1e-5;
    for &(h, t) in &[(10.0, 1.2), (12.5, 0.9), (14.0, 0.5), (11.0, 1.4)] {
        let d = c.derivs(h, t);
        close(d.e, c.energy(h, t), 1e-12, "E");
        let fd = |f: &dyn Fn(f64, f64) -> f64, dh: f64, dt: f64| {
            (f(h + dh, t + dt) - f(h - dh, t - dt)) / (2.0 * eps)
        };
        let e = |h: f64, t: f64| c.energy(h, t);
        close(d.e_h, fd(&e, eps, 0.0), 1e-6, "dE/dH");
        close(d.e_t, fd(&e, 0.0, eps), 1e-6, "dE/dθ");
        let eh = |h: f64, t: f64| c.derivs(h, t).e_h;
        let et = |h: f64, t: f64| c.derivs(h, t).e_t;
        close(d.e_hh, fd(&eh, eps, 0.0), 1e-5, "d²E/dH²");
        close(d.e_ht, fd(&eh, 0.0, eps), 1e-5, "d²E/dHdθ");
        close(d.e_ht, fd(&et, eps, 0.0), 1e-5, "d²E/dθdH");
        close(d.e_tt, fd(&et, 0.0, eps), 1e-5, "d²E/dθ²");
        let (t1, t2) = c.theta_derivs(h, t);
        close(t1, d.e_t, 1e-12, "theta_derivs first");
        close(t2, d.e_tt, 1e-12, "theta_derivs second");
    }
}

#[test]
fn kinematic_height_runs_from_h1_to_h2_monotonically() {
    let c = cell(2.71);
    close(c.kinematic_height(c.theta1_rad), c.h1_mm, 1e-9, "H_kin(0)");
    close(c.kinematic_height(c.theta2_rad), c.h2_mm, 1e-9, "H_kin(Δθ)");
    let mut last = c.h1_mm;
    for i in 1..=100 {
        let phic = c.twist_rad() * i as f64 / 100.0;
        let h = c.kinematic_height(c.theta1_rad - phic);
        assert!(h > last, "H_kin increases with the drive angle");
        last = h;
        // It is the least-squares height: the derivative of the residual vanishes.
        let f = |h: f64| {
            let t = c.theta1_rad - phic;
            (c.a(h, t) - c.a0_mm).powi(2) + (c.b(h, t) - c.b0_mm).powi(2)
        };
        assert!(f(h) <= f(h + 1e-4) && f(h) <= f(h - 1e-4));
    }
}
