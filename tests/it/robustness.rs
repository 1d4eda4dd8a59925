//! Random valid designs never make the model panic or return non-finite numbers.

use crate::common;

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use proptest::prelude::*;

proptest! {
    #![proptest_config(common::fixed(48))]
    #[test]
    fn random_designs_give_finite_gaits(
        kt in 2.0f64..200.0,
        k in 0.5f64..10.0,
        mass in 0.01f64..0.5,
        mu in 0.0f64..1.5,
        kb in 0.0f64..60.0,
        preload in 0.0f64..100.0,
        twist in 70.0f64..110.0,
        radius in 6.0f64..20.0,
    ) {
        let mut p = Params::defaults();
        p.drive.stiffness_nmm_per_rad = kt;
        p.cell.bar_stiffness_n_per_mm = k;
        p.plate.mass_kg = mass;
        p.feet.mu = mu;
        p.bellows.stiffness_n_per_m = kb;
        p.bellows.preload_mm = preload;
        p.cell.folded_twist_deg = twist;
        p.cell.radius_mm = radius;
        prop_assume!(p.validate().is_ok());
        let r = Robot::new(&p);
        for gait in Gait::ALL {
            match r.gait(gait) {
                Ok(rows) => {
                    for pp in rows {
                        for pose in [pp.dynamic, pp.kinematic] {
                            prop_assert!(pose.x_mm.is_finite() && pose.y_mm.is_finite() && pose.heading_rad.is_finite());
                            prop_assert!(pose.residual_mm.is_finite() && pose.residual_mm >= 0.0);
                            prop_assert!(pose.left.cells_mm.iter().chain(&pose.right.cells_mm).all(|c| c.is_finite() && *c >= -1e-6));
                        }
                    }
                }
                // Table 1 needs 200° of servo: a cell twist below 50° cannot run it.
                Err(e) => prop_assert!(e.to_string().contains("outside"), "{e}"),
            }
        }
    }
}

#[test]
fn running_out_of_work_budget_is_an_error_naming_the_parameters() {
    let mut robot = Robot::new(&Params::defaults());
    robot.tower.budget.max_steps = 10;
    let e = robot
        .gait(Gait::Left)
        .expect_err("10 steps cannot run a gait");
    let text = e.to_string();
    assert!(
        text.contains("gave up after") && text.contains("plate.mass_kg"),
        "{text}"
    );
    let mut robot = Robot::new(&Params::defaults());
    robot.tower.budget.settle_s = 0.0;
    // A plate still sliding when the servo stops (step 1 of the forward gait overshoots).
    let e = robot.gait(Gait::Forward).expect_err("no time to settle");
    assert!(e.to_string().contains("still moving"), "{e}");
}
