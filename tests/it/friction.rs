//! Coulomb friction of the feet: stick/slip, never backwards (docs/model.md §5).

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::model::tower::TowerModel;

#[test]
fn a_drive_below_mu_n_never_moves_the_plate() {
    // μN = 10 · 0.0662 · 9.81 / 2 = 3.25 N, above anything the drive and bellows can push.
    let mut p = Params::defaults();
    p.feet.mu = 10.0;
    let m = TowerModel::new(&p);
    let mut s = m.rest_state().unwrap();
    for k in 1..=6 {
        m.advance(&mut s, (50.0 * k as f64).to_radians(), None)
            .unwrap();
        assert_eq!(s.x[0], 0.0, "plate moved at step {k}");
        assert!(s.stuck);
    }
}

#[test]
fn the_plate_never_moves_backwards() {
    for mu in [0.0, 0.2, 0.51, 0.9] {
        let mut p = Params::defaults();
        p.feet.mu = mu;
        let r = Robot::new(&p);
        for gait in Gait::ALL {
            let rows = r.trace(&gait.schedule_rad(), 2e-4).unwrap();
            for w in rows.windows(2) {
                for (a, b) in [(w[0].left, w[1].left), (w[0].right, w[1].right)] {
                    // Within the integrator's absolute tolerance (1e-6 in mm and mm/s).
                    assert!(
                        b.y_mm >= a.y_mm - 1e-6,
                        "μ={mu} {gait:?}: y fell from {} to {} at t={}",
                        a.y_mm,
                        b.y_mm,
                        b.t_s
                    );
                    assert!(
                        b.v_mm_s >= -1e-6,
                        "μ={mu}: negative velocity {} at t={}",
                        b.v_mm_s,
                        b.t_s
                    );
                }
            }
        }
    }
}

#[test]
fn stuck_means_at_rest_and_sliding_means_moving_forward() {
    let r = Robot::new(&Params::defaults());
    let rows = r.trace(&Gait::Forward.schedule_rad(), 1e-4).unwrap();
    let mut slid = false;
    for row in &rows {
        if row.left.stuck {
            assert_eq!(row.left.v_mm_s, 0.0);
        } else {
            slid = true;
        }
    }
    assert!(slid, "the forward gait slides at some point");
    let last = rows.last().unwrap();
    assert!(
        last.left.stuck && last.right.stuck,
        "stop-and-stare ends at rest"
    );
}

#[test]
fn more_friction_means_less_forward_expansion_without_bellows() {
    let mut last = f64::INFINITY;
    for mu in [0.0, 0.3, 0.6, 1.0] {
        let mut p = Params::defaults();
        p.feet.mu = mu;
        p.bellows.stiffness_n_per_m = 0.0;
        let y = Robot::new(&p).gait(Gait::Forward).unwrap()[1].dynamic.y_mm;
        assert!(y <= last + 1e-9, "μ = {mu}: {y} > {last}");
        last = y;
    }
}
