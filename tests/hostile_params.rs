//! Random parameter tables, inside and outside every range: the gate refuses what is outside,
//! and everything it accepts runs every gait to a finite result within the work budget.

mod common;

use peri::model::params::{Field, PARAMS, Params};
use peri::model::robot::{GAIT_STEPS, Gait, Robot};
use proptest::prelude::*;
use std::time::Instant;

/// A value for every numeric parameter: a fraction along its range (log-spaced where the range
/// spans decades), or, with `outside`, a value beyond one of its ends.
fn design(fractions: &[f64], outside: Option<(usize, bool)>) -> Params {
    let mut p = Params::defaults();
    // Dependent bounds (twist on sides, height and spacing on radius, preload on free length)
    // are drawn against the first pass's values.
    for (i, spec) in PARAMS.iter().enumerate().chain(PARAMS.iter().enumerate()) {
        let f = fractions[i % fractions.len()];
        match spec.field {
            Field::Order { set, .. } => {
                // A permutation drawn from the fraction.
                let mut cells = vec![1u32, 2, 3, 4, 5, 6];
                let mut order = [0u32; 6];
                let mut k = (f * 720.0) as usize;
                for (slot, left) in order.iter_mut().zip((1..=6).rev()) {
                    *slot = cells.remove(k % left);
                    k /= left;
                }
                set(&mut p, order);
            }
            Field::Integer { set, .. } => {
                let (lo, hi) = spec.bounds(&p).unwrap();
                set(
                    &mut p,
                    (lo + (f * (hi - lo + 1.0)).floor().min(hi - lo)) as u32,
                );
            }
            Field::Real { set, .. } => {
                let (lo, hi) = spec.bounds(&p).unwrap();
                let v = if lo > 0.0 && hi / lo > 100.0 {
                    (lo.ln() + f * (hi / lo).ln()).exp()
                } else {
                    lo + f * (hi - lo)
                };
                set(&mut p, v.clamp(lo, hi));
            }
        }
    }
    if let Some((j, above)) = outside
        && let Some((lo, hi)) = PARAMS[j].bounds(&p)
    {
        let (spec, f) = (&PARAMS[j], fractions[j % fractions.len()]);
        let v = if above {
            hi + (hi - lo).max(1.0) * f + 1e-6
        } else {
            lo - (hi - lo).max(1.0) * f - 1e-6
        };
        if let Field::Real { set, .. } = spec.field {
            set(&mut p, v);
        } else if let Field::Integer { set, .. } = spec.field {
            let step = 1 + (f * 4.0) as u32;
            set(
                &mut p,
                if above {
                    hi as u32 + step
                } else {
                    (lo as u32).saturating_sub(step)
                },
            );
        }
    }
    p
}

/// Runs everything the CLI and the window compute from a design; panics on any error or
/// non-finite number. Returns the slowest gait's wall time, s.
fn run_all(p: &Params) -> f64 {
    let robot = Robot::new(p);
    let mut slowest: f64 = 0.0;
    for gait in Gait::ALL {
        let t0 = Instant::now();
        let steps = robot
            .gait(gait)
            .unwrap_or_else(|e| panic!("{gait:?}: {e}\n{p:?}"));
        slowest = slowest.max(t0.elapsed().as_secs_f64());
        assert_eq!(steps.len(), GAIT_STEPS + 1);
        for pair in &steps {
            for pose in [pair.dynamic, pair.kinematic] {
                assert!(
                    [pose.x_mm, pose.y_mm, pose.heading_rad, pose.residual_mm]
                        .iter()
                        .all(|v| v.is_finite()),
                    "{pose:?}\n{p:?}"
                );
            }
        }
    }
    let m = robot
        .metrics()
        .unwrap_or_else(|e| panic!("metrics: {e}\n{p:?}"));
    assert!(m.forward_mm.is_finite() && m.curvature_per_m.is_finite() && m.heading_rad.is_finite());
    let max = robot.tower.max_phi();
    let pair = robot
        .pose_pair(max, max / 3.0)
        .unwrap_or_else(|e| panic!("pose: {e}\n{p:?}"));
    assert!(pair.dynamic.y_mm.is_finite());
    let trace = robot
        .trace(&Gait::Left.schedule_rad(), 5e-3)
        .unwrap_or_else(|e| panic!("trace: {e}\n{p:?}"));
    assert!(trace.iter().all(|s| s.pose.y_mm.is_finite()));
    slowest
}

#[test]
fn corners_of_the_ranges_finish() {
    // All at the low end, all at the high end, and every pair of parameters at their ends.
    let n = PARAMS.len();
    let mut worst = (0.0, String::new());
    let mut cases = vec![vec![0.0; n], vec![1.0; n]];
    for i in 0..n {
        for j in i..n {
            for (a, b) in [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)] {
                let mut f = vec![0.5; n];
                f[i] = a;
                f[j] = b;
                cases.push(f);
            }
        }
    }
    for f in cases {
        let p = design(&f, None);
        if p.validate().is_err() {
            continue;
        }
        let t = run_all(&p);
        if t > worst.0 {
            worst = (t, format!("{p:?}"));
        }
    }
    eprintln!("slowest gait at a corner: {:.3} s for {}", worst.0, worst.1);
}

proptest! {
    #![proptest_config(common::fixed(48))]

    #[test]
    fn every_accepted_design_runs_every_gait(f in proptest::collection::vec(0.0f64..=1.0, 14)) {
        let p = design(&f, None);
        if p.validate().is_ok() {
            let t = run_all(&p);
            if t > 0.25 {
                eprintln!("slow gait: {t:.3} s for {p:?}");
            }
        }
    }

    #[test]
    fn a_value_outside_its_range_is_refused_naming_it(
        f in proptest::collection::vec(0.0f64..=1.0, 14),
        which in 0usize..14,
        above: bool,
    ) {
        let spec = &PARAMS[which % PARAMS.len()];
        prop_assume!(spec.is_numeric());
        prop_assume!(design(&f, None).validate().is_ok());
        let p = design(&f, Some((which % PARAMS.len(), above)));
        let e = p.validate().expect_err("outside its range");
        prop_assert!(
            e.fields().contains(&spec.name()) || e.to_string().contains(&spec.name()),
            "{}: {e}", spec.name()
        );
    }
}
