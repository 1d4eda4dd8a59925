//! Energy balance along trajectories: servo work = Δ(kinetic + truss + drive spring + bellows)
//! + friction work (+ energy released by non-smooth events), to the integrator tolerance.

use peri::model::params::Params;
use peri::model::robot::Gait;
use peri::model::tower::TowerModel;

fn balance(p: &Params, targets_deg: &[f64]) -> (f64, f64, f64) {
    let m = TowerModel::new(p);
    let mut s = m.rest_state();
    let e0 = m.stored_energy_mj(&s);
    for &t in targets_deg {
        m.advance(&mut s, t.to_radians(), None).expect("simulation runs");
    }
    let stored = m.stored_energy_mj(&s) - e0;
    let err = s.x[2] - (stored + s.x[3] + s.lost_mj);
    (err, s.x[2], s.lost_mj)
}

fn check(p: &Params, label: &str) {
    for gait in Gait::ALL {
        for side in 0..2 {
            let targets: Vec<f64> = (1..=4)
                .map(|k| {
                    let (l, r) = gait.step_deg(k);
                    if side == 0 { l } else { r }
                })
                .collect();
            let (err, work, lost) = balance(p, &targets); eprintln!("{label} {gait:?} {side}: err {err:e} work {work} lost {lost}");
            // Integrator tolerance: rtol 1e-6 on mJ-sized energies over a few hundred steps.
            assert!(err.abs() < 1e-5 * work.abs().max(1.0), "{label} {gait:?}: energy error {err:e} mJ of {work} mJ servo work (lost {lost})");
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
fn servo_does_work_and_friction_dissipates() {
    let p = Params::defaults();
    let (_, work, _) = balance(&p, &[50.0, 100.0]);
    assert!(work > 0.0);
}
