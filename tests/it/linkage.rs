//! The vector loop (docs/model.md §6): closure, symmetry and the degenerate tie-break.

use crate::common;

use peri::model::linkage::{pose_from_angles, residual, solve_loop};
use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use proptest::prelude::*;

const L: f64 = 44.0;

#[test]
fn equal_links_go_straight() {
    let s = solve_loop(L, [26.0, 30.0, 28.0], [26.0, 30.0, 28.0], None);
    assert_eq!((s.psi_rad, s.beta_rad), (0.0, 0.0));
    assert!(s.centroid_mm[0].abs() < 1e-12);
    assert!((s.centroid_mm[1] - 84.0).abs() < 1e-12);
}

#[test]
fn only_middle_links_differing_gives_the_closed_form() {
    for d2 in [0.5, 3.0, 8.0, -4.0] {
        let s = solve_loop(L, [24.0; 3], [24.0, 24.0 + d2, 24.0], None);
        let psi = 2.0 * (d2 / (2.0 * L)).asin();
        assert!(
            (s.psi_rad - psi).abs() < 1e-12,
            "ψ for Δ2 = {d2}: {} vs {psi}",
            s.psi_rad
        );
        assert!((s.beta_rad - psi / 2.0).abs() < 1e-12, "β = ψ/2");
        assert!(s.residual_mm < 1e-9);
    }
}

#[test]
fn parallelogram_uses_the_tie_break() {
    // Δ2 = 0 with Δ1 = Δ3: β is free; the tie-break gives β = ψ/2 and closure holds.
    let s = solve_loop(L, [24.0, 26.0, 24.0], [29.0, 26.0, 29.0], None);
    assert!((s.beta_rad - s.psi_rad / 2.0).abs() < 1e-12);
    assert!((s.psi_rad - 2.0 * (5.0f64 / L).atan()).abs() < 1e-9);
    assert!(s.residual_mm < 1e-9, "residual {}", s.residual_mm);
}

#[test]
fn longer_right_tower_turns_left() {
    let p = Params::defaults();
    let r = Robot::new(&p);
    for (pl, pr) in [(25.0, 50.0), (50.0, 100.0), (100.0, 200.0), (0.0, 120.0)] {
        let k = r.kinematic_pose(f64::to_radians(pl), f64::to_radians(pr), None);
        assert!(
            k.heading_rad > 0.0 && k.x_mm < 0.0,
            "φL={pl}, φR={pr}: ψ={}, X={}",
            k.heading_rad,
            k.x_mm
        );
    }
}

#[test]
fn equal_servo_angles_give_no_heading() {
    let r = Robot::new(&Params::defaults());
    for phi in [0.0, 30.0, 50.0, 137.0, 300.0] {
        let k = r.kinematic_pose(f64::to_radians(phi), f64::to_radians(phi), None);
        assert_eq!((k.heading_rad, k.beta_rad, k.x_mm), (0.0, 0.0, 0.0));
    }
}

#[test]
fn mirrored_gaits_give_mirrored_poses() {
    let r = Robot::new(&Params::defaults());
    let (left, right) = (r.gait(Gait::Left).unwrap(), r.gait(Gait::Right).unwrap());
    for (a, b) in left.iter().zip(&right) {
        for (p, q) in [(a.dynamic, b.dynamic), (a.kinematic, b.kinematic)] {
            assert_eq!((p.x_mm, p.y_mm), (-q.x_mm, q.y_mm));
            assert_eq!((p.heading_rad, p.beta_rad), (-q.heading_rad, -q.beta_rad));
        }
    }
}

#[test]
fn continuation_follows_the_previous_pose() {
    let left = [24.0, 24.0, 24.0];
    let mut prev = None;
    for i in 0..=40 {
        let right = [24.0 + 0.1 * i as f64, 24.0 + 0.2 * i as f64, 24.0];
        let s = solve_loop(L, left, right, prev);
        let fresh = solve_loop(L, left, right, None);
        assert!((s.psi_rad - fresh.psi_rad).abs() < 1e-9, "step {i}");
        // Closure is exact once the middle links differ by more than the near-mechanism band
        // (Δ2 = 0.2 i mm); within it the joints share in the pose and the error is of order
        // their weight.
        let exact = if i >= 2 { 1e-9 } else { 1e-3 };
        assert!(s.residual_mm < exact, "step {i}: {}", s.residual_mm);
        prev = Some((s.beta_rad, s.psi_rad));
    }
}

/// A closable loop for (ψ, Δ1, Δ3): Δ2 = |V(ψ)| and β its heading.
fn closable(psi: f64, d1: f64, d3: f64) -> (f64, f64) {
    let v = [
        L * psi.cos() - L + d3 * psi.sin(),
        L * psi.sin() - d1 - d3 * psi.cos(),
    ];
    (v[0].hypot(v[1]), (-v[0]).atan2(v[1]))
}

#[test]
fn a_closing_root_leaving_the_admissible_set_turns_into_the_nearest_admissible_pose() {
    // Middle links 0.5 mm apart (outside the near-mechanism band), Δ3 = 0, and Δ1 swept so that
    // the closing root's β passes through 90° near Δ1 = 6.61 mm: the pose must not jump there.
    // Before the crossing the loop closes exactly; after it the closure error grows from zero
    // with β at first at the admissible limit, then turning back as the joints take over.
    let base = [24.0, 26.0, 24.0];
    let mut last: Option<(f64, f64, f64)> = None;
    let mut first_open = None;
    let n = 300;
    for i in 0..=n {
        let d1 = 6.55 + 0.15 * i as f64 / n as f64;
        let s = solve_loop(L, base, [base[0] + d1, base[1] + 0.5, base[2]], None);
        if s.residual_mm > 1e-9 {
            first_open.get_or_insert((s.residual_mm, s.beta_rad));
        } else {
            assert!(first_open.is_none(), "closes again at Δ1 = {d1}");
        }
        if let Some((b, p, x)) = last {
            assert!((s.beta_rad - b).abs() < 0.01, "β jumps at Δ1 = {d1}");
            assert!((s.psi_rad - p).abs() < 1e-3, "ψ jumps at Δ1 = {d1}");
            assert!((s.centroid_mm[0] - x).abs() < 0.01, "X jumps at Δ1 = {d1}");
        }
        last = Some((s.beta_rad, s.psi_rad, s.centroid_mm[0]));
    }
    let (res, beta) = first_open.expect("the sweep must cross β = 90°");
    assert!(res < 1e-3, "the closure error starts from zero: {res}");
    assert!(
        (beta - std::f64::consts::FRAC_PI_2).abs() < 0.01,
        "at the admissible limit: β = {}°",
        beta.to_degrees()
    );
}

#[test]
fn near_a_mechanism_the_joints_decide_the_middle_links_heading() {
    // Middle links micrometres apart: closure alone would fix β by the direction of that
    // mismatch; the joints keep it near ψ/2, and it turns continuously into the parallelogram's
    // tie-break (β = ψ/2 exactly, ψ least squares) as Δ2 → 0.
    let (left, right) = ([24.0, 26.0, 24.0], [29.0, 26.0, 28.99]);
    let exact = solve_loop(L, left, right, None);
    assert!((exact.beta_rad - exact.psi_rad / 2.0).abs() < 1e-12);
    let mut prev_gap = f64::INFINITY;
    for d2 in [3e-2, 1e-2, 1e-3, 1e-4, 1e-6] {
        let s = solve_loop(L, left, [right[0], right[1] + d2, right[2]], None);
        let gap = (s.beta_rad - s.psi_rad / 2.0).abs();
        assert!(gap < prev_gap, "Δ2 = {d2}: |β − ψ/2| = {gap}");
        let moved = (s.residual_mm - exact.residual_mm).abs();
        assert!(moved <= d2, "Δ2 = {d2}: residual {}", s.residual_mm);
        assert!(
            (s.psi_rad - exact.psi_rad).abs() < 50.0 * d2 / L,
            "Δ2 = {d2}"
        );
        assert!(
            (s.centroid_mm[0] - exact.centroid_mm[0]).abs() < 50.0 * d2,
            "Δ2 = {d2}"
        );
        prev_gap = gap;
    }
    assert!(prev_gap < 1e-6, "{prev_gap}");
}

proptest! {
    #![proptest_config(common::fixed(256))]
    /// Build a closable loop from chosen angles, then solve it back.
    #[test]
    fn closure_is_exact_for_closable_links(
        psi in -0.6f64..0.6, d1 in -8.0f64..8.0, d3 in -8.0f64..8.0, base in prop::array::uniform3(20.0f64..40.0)
    ) {
        // Δ2 u(β) must equal V(ψ): pick Δ2 = |V| and β its direction. Closure is exact outside
        // the near-mechanism band (|Δ2| > 0.37 mm).
        let (d2, beta) = closable(psi, d1, d3);
        prop_assume!(beta.cos() > 0.2 && d2 > 0.4);
        let right = [base[0] + d1, base[1] + d2, base[2] + d3];
        prop_assert!(residual(L, [d1, d2, d3], beta, psi) < 1e-9);
        let s = solve_loop(L, base, right, None);
        prop_assert!(s.residual_mm < 1e-9, "residual {}", s.residual_mm);
        let again = pose_from_angles(L, base, right, s.beta_rad, s.psi_rad);
        prop_assert!((again.centroid_mm[0] - s.centroid_mm[0]).abs() < 1e-12);
    }

    /// Swapping the towers mirrors the pose exactly, bit for bit, also far outside Peri's range
    /// where ψ comes near ±180° (where solving the two orders separately differed by rounding).
    #[test]
    fn swapping_towers_mirrors(l in prop::array::uniform3(5.0f64..90.0), r in prop::array::uniform3(5.0f64..90.0)) {
        let a = solve_loop(L, l, r, None);
        let b = solve_loop(L, r, l, None);
        prop_assert_eq!(a.psi_rad, -b.psi_rad);
        prop_assert_eq!(a.beta_rad, -b.beta_rad);
        prop_assert_eq!(a.centroid_mm, [-b.centroid_mm[0], b.centroid_mm[1]]);
        prop_assert_eq!(a.residual_mm, b.residual_mm);
        // And continuing from mirrored previous poses.
        let p = Some((0.3, 2.9));
        let (a, b) = (solve_loop(L, l, r, p), solve_loop(L, r, l, Some((-0.3, -2.9))));
        prop_assert_eq!(a.psi_rad, -b.psi_rad);
        prop_assert_eq!(a.centroid_mm, [-b.centroid_mm[0], b.centroid_mm[1]]);
    }

    /// Links of Peri's range always give a finite pose; when a closing pose exists it is found.
    #[test]
    fn solutions_are_finite(l in prop::array::uniform3(24.0f64..35.9), r in prop::array::uniform3(24.0f64..35.9)) {
        let s = solve_loop(L, l, r, None);
        prop_assert!(s.psi_rad.is_finite() && s.beta_rad.is_finite() && s.residual_mm.is_finite());
        prop_assert!(s.beta_rad.cos() > 0.0);
    }
}

#[test]
fn unclosable_loops_keep_the_tie_break_and_join_the_degenerate_case() {
    // Δ2 = 0 with Δ1 ≠ Δ3 cannot close; a tiny Δ2 cannot either. Both share the turn equally
    // between the joints (β = ψ/2 up to the mismatch's pull, of order |Δ2| |V| / λ²), and the
    // pose does not jump between them.
    let left = [24.0, 26.0, 24.0];
    let exact = solve_loop(L, left, [30.0, 26.0, 27.0], None);
    let near = solve_loop(L, left, [30.0, 26.0 + 1e-7, 27.0], None);
    assert!(exact.residual_mm > 1e-3, "{}", exact.residual_mm);
    assert!((exact.beta_rad - exact.psi_rad / 2.0).abs() < 1e-12);
    assert!((near.psi_rad - exact.psi_rad).abs() < 1e-6);
    assert!((near.beta_rad - near.psi_rad / 2.0).abs() < 1e-6);
    assert!((near.centroid_mm[0] - exact.centroid_mm[0]).abs() < 1e-4);
}
