//! The calibration targets of docs/model.md §5 hold for the shipped defaults.

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::model::tower::TowerModel;

#[test]
fn forward_expansion_is_60_to_90_percent_of_kinematic_with_growing_shortfall() {
    let r = Robot::new(&Params::defaults());
    let g = r.gait(Gait::Forward).unwrap();
    let ratio = g[4].dynamic.y_mm / g[4].kinematic.y_mm;
    assert!(
        (0.6..=0.9).contains(&ratio),
        "dynamic / kinematic at 200° = {ratio}"
    );
    let shortfall: Vec<f64> = g
        .iter()
        .map(|p| p.kinematic.y_mm - p.dynamic.y_mm)
        .collect();
    for k in 1..4 {
        assert!(
            shortfall[k + 1] > shortfall[k],
            "shortfall grows: {shortfall:?}"
        );
    }
}

#[test]
fn every_forward_cell_snaps() {
    // "Snaps": most (> 50 %) of a step's extension happens within 5° of servo rotation.
    let m = TowerModel::new(&Params::defaults());
    let mut s = m.rest_state().unwrap();
    for k in 1..=4 {
        let mut steps = Vec::new();
        let y_start = s.x[0];
        m.advance(&mut s, (50.0 * k as f64).to_radians(), Some(&mut steps))
            .unwrap();
        let total = s.x[0] - y_start;
        // Dense output, 20 points per integration step.
        let pts: Vec<(f64, f64)> = steps
            .iter()
            .flat_map(|st| {
                (0..=20).map(move |i| {
                    let t = st.step.t0 + (st.step.t1() - st.step.t0) * i as f64 / 20.0;
                    (st.servo.phi(t).to_degrees(), st.step.at(t)[0])
                })
            })
            .collect();
        let mut best: f64 = 0.0;
        for (i, a) in pts.iter().enumerate() {
            for b in &pts[i..] {
                if b.0 - a.0 <= 5.0 {
                    best = best.max(b.1 - a.1);
                }
            }
        }
        assert!(
            total > 1.0 && best > 0.5 * total,
            "step {k}: {best} of {total} mm within 5°"
        );
    }
}

#[test]
fn bellows_preload_balances_friction() {
    // K y0 ≈ μN (docs/model.md §5): the default preload is the balance point to 1 %.
    let p = Params::defaults();
    let balance_mm = p.feet.mu * p.plate.mass_kg * 9.81 / p.bellows.stiffness_n_per_m * 1000.0;
    assert!(
        (p.bellows.preload_mm - balance_mm).abs() / balance_mm < 0.01,
        "{balance_mm}"
    );
}
