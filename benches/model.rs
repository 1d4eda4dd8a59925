//! Model benchmarks: one cell expansion, a full Table-1 gait, one design evaluation (a design
//! map's cell), one design as built (32 and 256 samples), design maps as built (16³, 64³), a
//! 256-point design sweep, a fit of k_t and y0 to twelve measured positions. Run
//! with `cargo bench --bench model`. Targets: a gait ≤ 1 ms on one core, the 256-point sweep
//! ≤ 100 ms on 2 cores, the fit ≤ 10 s on 2 cores (its budget: at most 12 697 model
//! evaluations, `peri::model::fit::max_evaluations(2)`). Where a
//! design evaluation's time goes: docs/model.md §7, "Cost of a design evaluation".

use peri::model::design::{sweep, sweep_values};
use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::model::tower::TowerModel;

fn main() {
    divan::main();
}

/// One tower, one cell: servo 0 → 50° and hold until the plate rests.
#[divan::bench]
fn single_cell_expansion(b: divan::Bencher) {
    let m = TowerModel::new(&Params::defaults());
    b.bench(|| {
        let mut s = m.rest_state().unwrap();
        m.advance(&mut s, divan::black_box(50f64.to_radians()), None)
            .unwrap();
        s.x[0]
    });
}

/// A Table-1 gait, steps 0–4, both towers, dynamic and kinematic models.
#[divan::bench(args = ["forward", "left"])]
fn table1_gait(b: divan::Bencher, gait: &str) {
    let r = Robot::new(&Params::defaults());
    let g = Gait::from_name(gait).unwrap();
    b.bench(|| r.gait(divan::black_box(g)).unwrap());
}

/// One design evaluation, what a design-map cell computes: the model built from the
/// parameters (including its settled rest) and the metrics D, ψ, κ.
#[divan::bench]
fn design_metrics(b: divan::Bencher) {
    let p = Params::defaults();
    b.bench(|| Robot::new(divan::black_box(&p)).metrics().unwrap());
}

/// One design as built, what the window shows while a slider is dragged: its distributions
/// over the default tolerances from 32 samples (the coarse pass) and from 256, across all
/// cores. Target: 256 samples ≤ 100 ms on 2 cores.
#[divan::bench(args = [32, 256], sample_count = 20)]
fn design_as_built(b: divan::Bencher, samples: usize) {
    use peri::model::robust::robust;
    let p = Params::defaults();
    b.bench(|| robust(divan::black_box(&p), samples, 0, false, &|| {}, &|| false).unwrap());
}

/// A design map as built: NX × NY designs (k_b × μ over their map ranges), each from the
/// same N samples of its tolerances. Targets on 2 cores: the coarse 16 × 16 × 16 pass ≤ 300 ms,
/// 64 × 64 × 64 ≤ 20 s.
#[divan::bench(args = [16, 64], sample_count = 1, sample_size = 1)]
fn map_as_built(b: divan::Bencher, n: usize) {
    use peri::model::robust::robust_batch;
    let p = Params::defaults();
    let designs: Vec<Params> = sweep_values(0.0, 50.0, n)
        .into_iter()
        .flat_map(|kb| {
            sweep_values(0.1, 1.0, n)
                .into_iter()
                .map(move |mu| (kb, mu))
        })
        .map(|(kb, mu)| {
            p.with_value("bellows.stiffness_n_per_m", kb)
                .and_then(|q| q.with_value("feet.mu", mu))
                .unwrap()
        })
        .collect();
    b.bench(|| robust_batch(divan::black_box(&designs), n, 0, &|| {}, &|| false).unwrap());
}

/// 256 values of the bellows stiffness, 0–50 N/m, across all cores (rayon).
#[divan::bench(sample_count = 20)]
fn sweep_256_bellows(b: divan::Bencher) {
    let p = Params::defaults();
    let values = sweep_values(0.0, 50.0, 256);
    b.bench(|| sweep(&p, "bellows.stiffness_n_per_m", divan::black_box(&values)).unwrap());
}

/// `peri fit`'s default: k_t and y0 fitted to steps 1–4 of the three gaits of a design with
/// other values of both (from the defaults).
#[divan::bench(sample_count = 3)]
fn fit_kt_and_y0(b: divan::Bencher) {
    use peri::model::fit::{DEFAULT_FREE, fit, free_parameters};
    use peri::model::validate::Measurement;
    let truth = Params::defaults()
        .with_value("drive.stiffness_nmm_per_rad", 11.2)
        .and_then(|p| p.with_value("bellows.preload_mm", 33.0))
        .unwrap();
    let robot = Robot::new(&truth);
    let mut measured = Vec::new();
    for g in Gait::ALL {
        for (step, pose) in robot.gait(g).unwrap().iter().enumerate().skip(1) {
            measured.push(Measurement {
                gait: g,
                step,
                x_mm: pose.dynamic.x_mm,
                y_mm: pose.dynamic.y_mm,
            });
        }
    }
    let free = free_parameters(&DEFAULT_FREE).unwrap();
    let start = Params::defaults();
    b.bench(|| fit(&start, &free, divan::black_box(&measured), &mut |_, _| true).unwrap());
}

/// The primitive table a planner chooses from: 32 × 32 final angles, staged, on every core.
/// Target: ≤ 300 ms on 2 cores.
#[divan::bench(sample_count = 5)]
fn primitive_table_32(b: divan::Bencher) {
    use peri::model::plan::Schedule;
    let r = Robot::new(&Params::defaults());
    b.bench(|| r.primitive_table(32, Schedule::Staged, &|| false).unwrap());
}

/// A plan to a goal 1 m ahead around 10 obstacles (the primitives computed beforehand).
/// Target: ≤ 200 ms.
#[divan::bench(sample_count = 5)]
fn plan_1m_10_obstacles(b: divan::Bencher) {
    use peri::model::plan::{Footprint, Goal, Limits, Obstacle, Schedule, actions, plan};
    use peri::model::robot::FloorPose;
    let r = Robot::new(&Params::defaults());
    let table = r
        .primitive_table(16, Schedule::Staged, &|| false)
        .unwrap()
        .unwrap();
    let prims = actions(&table, 4);
    let mut obstacles = vec![Obstacle::Rect {
        x_mm: -60.0,
        y_mm: 300.0,
        width_mm: 200.0,
        height_mm: 20.0,
        angle_deg: 0.0,
    }];
    obstacles.push(Obstacle::Circle {
        x_mm: 120.0,
        y_mm: 600.0,
        radius_mm: 50.0,
    });
    for k in 0..8 {
        obstacles.push(Obstacle::Circle {
            x_mm: if k % 2 == 0 { -250.0 } else { 250.0 },
            y_mm: 100.0 + 110.0 * k as f64,
            radius_mm: 25.0,
        });
    }
    let goal = Goal {
        x_mm: 0.0,
        y_mm: 1000.0,
        heading_rad: 0.0,
        tol_mm: 15.0,
        tol_rad: 10f64.to_radians(),
    };
    let foot = Footprint::of(&r);
    b.bench(|| {
        plan(
            FloorPose::IDENTITY,
            &goal,
            &obstacles,
            &prims,
            &foot,
            &Limits::default(),
            &|| false,
        )
        .unwrap()
    });
}

/// What the window's drive tab computes when a design parameter changes: the 16 × 16 table,
/// its actions and each action's expansion traced every 2 ms for playback.
#[divan::bench(sample_count = 5)]
fn drive_actions_16(b: divan::Bencher) {
    b.bench(drive_actions);
}

/// The drive tab's actions of the default design.
fn drive_actions() -> peri::sim::drive::Actions {
    use peri::model::plan::Schedule;
    use peri::sim::drive::{DRIVE_GRID, DRIVE_TURNS, DriveRequest, compute_actions};
    let req = DriveRequest {
        schedule: Schedule::Staged,
        grid: DRIVE_GRID,
        turns: DRIVE_TURNS,
        plan: None,
    };
    compute_actions(&Params::defaults(), &req, &|| false)
        .unwrap()
        .unwrap()
}

/// One frame of a 40-cycle route in the window (what a drive key press costs before its
/// cycle is on screen): the route's crawl, the frame at the start of its last cycle, the
/// front plate's trail up to it, and the scene built. Target: well within one frame (16 ms).
#[divan::bench(sample_count = 20)]
fn drive_route_frame_40_cycles(b: divan::Bencher) {
    use peri::app::drive::route_crawl;
    use peri::scene::{SceneData, SceneState, build};
    let a = drive_actions();
    let order: Vec<usize> = (0..40).map(|k| [0, 1, 2][k % 3] % a.prims.len()).collect();
    let mut data = SceneData::default();
    b.bench_local(|| {
        let crawl = route_crawl(&a, &order);
        let i = crawl.frame_at(crawl.cycle_start_s(39));
        let trace: Vec<[f64; 2]> = (0..=i)
            .step_by(4)
            .chain([i])
            .filter_map(|j| crawl.front_mm(j))
            .collect();
        let f = crawl.frame(i).unwrap();
        let state = SceneState {
            robot: f.robot,
            ghost: None,
            trace_mm: trace,
        };
        build(&state, &mut data);
        data.opaque.len()
    });
}
