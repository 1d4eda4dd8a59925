//! Energy balance along trajectories: servo work = Δ(kinetic + truss + drive spring + bellows)
//! + friction work (+ energy released by non-smooth events), to the integrator tolerance.

use peri::model::params::Params;
use peri::model::robot::Gait;
use peri::model::tower::{TOLERANCES, TowerModel};

/// (balance error, servo work, friction work, lost) of one tower driven through `targets_deg`.
fn balance(p: &Params, rtol: f64, targets_deg: &[f64]) -> (f64, f64, f64, f64) {
    let mut m = TowerModel::new(p);
    m.tol.rtol = rtol;
    m.tol.atol = rtol;
    let mut s = m.rest_state().unwrap();
    let e0 = m.stored_energy_mj(&s);
    for &t in targets_deg {
        m.advance(&mut s, t.to_radians(), None)
            .expect("simulation runs");
    }
    let stored = m.stored_energy_mj(&s) - e0;
    let err = s.x[2] - (stored + s.x[3] + s.lost_mj);
    (err, s.x[2], s.x[3], s.lost_mj)
}

fn check(p: &Params, label: &str) {
    for rtol in [TOLERANCES.rtol, 1e-9] {
        for gait in Gait::ALL {
            for left in [true, false] {
                let targets: Vec<f64> = (1..=4)
                    .map(|k| {
                        let (l, r) = gait.step_deg(k);
                        if left { l } else { r }
                    })
                    .collect();
                let (err, work, friction, _) = balance(p, rtol, &targets);
                // The error is a sum of local errors of a few hundred steps, each ≲ rtol of the
                // mJ-sized energies: allow 500·rtol of the energy turned over. (It is a truncation
                // error: it falls in proportion to rtol, see `balance_error_falls_with_rtol`.)
                let scale = work.abs() + friction.abs() + 1.0;
                assert!(
                    err.abs() < 500.0 * rtol * scale,
                    "{label}, rtol {rtol:e}, {gait:?} left={left}: balance error {err:e} mJ (servo work {work} mJ)"
                );
            }
        }
    }
}

#[test]
fn energy_balance_with_friction() {
    check(&Params::defaults(), "mu = 0.51");
}

#[test]
fn energy_balance_without_friction() {
    let mut p = Params::defaults();
    p.feet.mu = 0.0;
    check(&p, "mu = 0");
}

#[test]
fn energy_balance_stiff_drive_no_bellows() {
    let mut p = Params::defaults();
    p.drive.stiffness_nmm_per_rad = 200.0;
    p.bellows.stiffness_n_per_m = 0.0;
    check(&p, "k_t = 200, k_bellows = 0");
}

#[test]
fn friction_work_is_positive_and_zero_without_friction() {
    let p = Params::defaults();
    let (_, _, friction, _) = balance(&p, 1e-6, &[50.0, 100.0]);
    assert!(friction > 0.0);
    let mut p0 = p.clone();
    p0.feet.mu = 0.0;
    let (_, _, friction0, _) = balance(&p0, 1e-6, &[50.0, 100.0]);
    assert_eq!(friction0, 0.0);
}

#[test]
fn energy_balance_closes_through_twist_folds() {
    // Deploying all six cells at the defaults takes the twist θ* through folds (its followed
    // minimum vanishes and it jumps): the energy the jump releases is booked, and the balance
    // still closes to the integrator tolerance.
    let targets: Vec<f64> = (1..=6).map(|k| 50.0 * k as f64).collect();
    for rtol in [1e-6, 1e-10] {
        let (err, work, friction, lost) = balance(&Params::defaults(), rtol, &targets);
        assert!(lost > 0.01, "folds release energy: {lost} mJ");
        let scale = work.abs() + friction.abs() + 1.0;
        assert!(
            err.abs() < 100.0 * rtol * scale,
            "rtol {rtol:e}: balance error {err:e} mJ"
        );
    }
}

#[test]
fn balance_error_falls_with_rtol() {
    // What is left of the balance is the integrator's truncation error, not a missing term:
    // a thousand times tighter tolerances leave at least a hundred times less.
    let mut p = Params::defaults();
    p.feet.mu = 0.0;
    let targets: Vec<f64> = (1..=4).map(|k| Gait::Left.step_deg(k).0).collect();
    let loose = balance(&p, 1e-6, &targets).0.abs();
    let tight = balance(&p, 1e-9, &targets).0.abs();
    assert!(
        loose > 0.0 && tight < loose / 100.0,
        "{loose:e} → {tight:e} mJ"
    );
}
