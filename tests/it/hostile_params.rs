//! Random parameter tables, inside and outside every range: the gate refuses what is outside,
//! and everything it accepts runs every gait to a finite result within the work budget.

use crate::common;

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

/// The right gait is the mirror image of the left one (x and headings change sign, exactly), and the
/// pose `gait` gives after step k is where a trace of steps 1..=k ends. Both fail when the
/// vector loop's continuation lands next to its root instead of on it.
fn check_mirror_and_trace_ends(p: &Params) {
    let robot = Robot::new(p);
    let (left, right) = (
        robot.gait(Gait::Left).unwrap(),
        robot.gait(Gait::Right).unwrap(),
    );
    for (k, (a, b)) in left.iter().zip(&right).enumerate() {
        for (m, n) in [(a.dynamic, b.dynamic), (a.kinematic, b.kinematic)] {
            // Exactly: the towers' runs are the same computation, and the loop is solved in
            // one order for both gaits.
            assert!(
                m.x_mm == -n.x_mm && m.y_mm == n.y_mm && m.heading_rad == -n.heading_rad,
                "step {k}: left (x, y, ψ) = ({}, {}, {}), right ({}, {}, {})\n{p:?}",
                m.x_mm,
                m.y_mm,
                m.heading_rad,
                n.x_mm,
                n.y_mm,
                n.heading_rad
            );
        }
    }
    for gait in Gait::ALL {
        let steps = robot.gait(gait).unwrap();
        let schedule = gait.schedule_rad();
        for k in 1..=GAIT_STEPS {
            let end = robot
                .trace(&schedule[..k], 5e-3)
                .unwrap()
                .last()
                .unwrap()
                .pose;
            let g = steps[k].dynamic;
            // The trace reads the integrator's dense output at the final instant, the gait its
            // last state: they agree to the integration tolerance (~1e-9 mm), far below the
            // one continuation step (2.5e-3 rad) that a root finder landing off its root gives.
            assert!(
                (g.x_mm - end.x_mm).abs() < 1e-6
                    && (g.y_mm - end.y_mm).abs() < 1e-6
                    && (g.heading_rad - end.heading_rad).abs() < 1e-8,
                "{gait:?} step {k}: gait (x, y, ψ) = ({}, {}, {}), trace end ({}, {}, {})\n{p:?}",
                g.x_mm,
                g.y_mm,
                g.heading_rad,
                end.x_mm,
                end.y_mm,
                end.heading_rad
            );
        }
    }
}

#[test]
fn the_right_gait_mirrors_the_left_where_the_loop_starts_on_its_root() {
    // A design where the continuation starts exactly on a root of the loop equation (found by a
    // hostile pass: the right gait's step 4 was one continuation step off).
    let p = Params::load(
        None,
        &[
            "cell.sides=7",
            "cell.radius_mm=108",
            "cell.folded_height_mm=40",
            "cell.folded_twist_deg=120",
            "plate.spacing_mm=225",
            "bellows.preload_mm=181",
            "bellows.free_length_mm=1000",
        ]
        .map(String::from),
    )
    .unwrap();
    check_mirror_and_trace_ends(&p);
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
    fn every_gait_mirrors_and_ends_where_its_trace_ends(f in proptest::collection::vec(0.0f64..=1.0, 14)) {
        let p = design(&f, None);
        if p.validate().is_ok() {
            check_mirror_and_trace_ends(&p);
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
