//! The compliant drive's limits (docs/model.md §3).

use peri::model::drive::{Drive, free_twist_theta};
use peri::model::kresling::Kresling;

fn cell() -> Kresling {
    Kresling::new(6, 11.0, 12.0, 85f64.to_radians(), 2.71)
}

#[test]
fn infinitely_stiff_drive_imposes_the_servo_twist() {
    let c = cell();
    let d = Drive {
        cell: c,
        kt_nmm_per_rad: 1e9,
    };
    for i in 0..=10 {
        let phic = c.twist_rad() * i as f64 / 10.0;
        for h in [12.0, 14.0, 16.5] {
            let theta = d.theta_star(h, phic, c.theta1_rad - phic);
            assert!(
                (theta - (c.theta1_rad - phic)).abs() < 1e-6,
                "θ* = θ1 − φc at φc = {phic}, H = {h}: {theta}"
            );
        }
    }
}

#[test]
fn free_drive_gives_minus_the_free_twist_force() {
    let c = cell();
    let d = Drive {
        cell: c,
        kt_nmm_per_rad: 1e-9,
    };
    let mut theta = c.theta1_rad;
    let mut th_free = c.theta1_rad;
    for i in 0..=50 {
        let h = c.h1_mm + c.stroke_mm() * i as f64 / 50.0;
        let s = d.state(h, 0.3, theta);
        theta = s.theta;
        th_free = free_twist_theta(&c, h, th_free);
        let f_zt = c.derivs(h, th_free).e_h;
        assert!(
            (s.force_n + f_zt).abs() < 1e-6,
            "F_c = −F_zt at H = {h}: {} vs {}",
            s.force_n,
            -f_zt
        );
    }
}

#[test]
fn stress_free_states_give_no_force_or_torque() {
    let c = cell();
    let d = Drive {
        cell: c,
        kt_nmm_per_rad: 11.5,
    };
    let s0 = d.state(c.h1_mm, 0.0, c.theta1_rad);
    assert!(s0.force_n.abs() < 1e-12 && s0.torque_nmm.abs() < 1e-12);
    let s1 = d.state(c.h2_mm, c.twist_rad(), c.theta2_rad);
    assert!(s1.force_n.abs() < 1e-9 && s1.torque_nmm.abs() < 1e-9);
}

#[test]
fn turning_the_servo_pushes_the_plate_forward() {
    let c = cell();
    let d = Drive {
        cell: c,
        kt_nmm_per_rad: 11.5,
    };
    let s = d.state(c.h1_mm, 5f64.to_radians(), c.theta1_rad);
    assert!(s.force_n > 0.0 && s.torque_nmm > 0.0, "{s:?}");
}

#[test]
fn theta_star_is_a_local_minimum_and_continues_smoothly() {
    let c = cell();
    let kt = 11.5;
    let d = Drive {
        cell: c,
        kt_nmm_per_rad: kt,
    };
    let mut theta = c.theta1_rad;
    for i in 0..=200 {
        let phic = c.twist_rad() * i as f64 / 200.0;
        let next = d.theta_star(13.0, phic, theta);
        let dd = c.derivs(13.0, next);
        let g = dd.e_t + kt * (phic - (c.theta1_rad - next));
        assert!(
            g.abs() < 1e-9 && dd.e_tt + kt > 0.0,
            "stationary and convex at φc = {phic}"
        );
        if i > 0 {
            assert!((next - theta).abs() < 0.05, "no jump at φc = {phic}");
        }
        theta = next;
    }
}
