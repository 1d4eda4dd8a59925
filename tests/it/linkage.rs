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
        assert!((s.psi_rad - fresh.psi_rad).abs() < 1e-9 && s.residual_mm < 1e-9);
        prev = Some((s.beta_rad, s.psi_rad));
    }
}

proptest! {
    #![proptest_config(common::fixed(256))]
    /// Build a closable loop from chosen angles, then solve it back.
    #[test]
    fn closure_is_exact_for_closable_links(
        psi in -0.6f64..0.6, d1 in -8.0f64..8.0, d3 in -8.0f64..8.0, base in prop::array::uniform3(20.0f64..40.0)
    ) {
        // Δ2 u(β) must equal V(ψ): pick Δ2 = |V| and β its direction.
        let v = [L * psi.cos() - L + d3 * psi.sin(), L * psi.sin() - d1 - d3 * psi.cos()];
        let d2 = v[0].hypot(v[1]);
        let beta = (-v[0]).atan2(v[1]);
        prop_assume!(beta.cos() > 0.2 && d2 > 1e-3);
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
    // Δ2 = 0 with Δ1 ≠ Δ3 cannot close; a tiny Δ2 cannot either. Both keep β = ψ/2, and the
    // pose does not jump between them.
    let left = [24.0, 26.0, 24.0];
    let exact = solve_loop(L, left, [30.0, 26.0, 27.0], None);
    let near = solve_loop(L, left, [30.0, 26.0 + 1e-7, 27.0], None);
    assert!(exact.residual_mm > 1e-3, "{}", exact.residual_mm);
    assert!((near.psi_rad - exact.psi_rad).abs() < 1e-6);
    assert!((near.beta_rad - near.psi_rad / 2.0).abs() < 1e-12);
    assert!((near.centroid_mm[0] - exact.centroid_mm[0]).abs() < 1e-5);
}
