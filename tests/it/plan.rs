//! Driving Peri: primitives against the Table-1 gaits, the inverse query, plans that reach
//! their goals without touching an obstacle (checked on the dynamic model's own motion, not
//! the planner's sweep), a plan's schedule crawling to the plan's poses, and the messages of
//! goals that cannot be reached and of bad files.

use crate::common::{peri, peri_json};
use peri::model::params::Params;
use peri::model::plan::{
    Footprint, Goal, Limits, Obstacle, PlanError, Schedule, actions, inverse, plan,
    schedule_targets, servo_schedule,
};
use peri::model::robot::{FloorPose, Gait, Robot};
use predicates::prelude::*;
use std::fs;

fn robot() -> Robot {
    Robot::new(&Params::defaults())
}

/// A plan from the origin with the default bounds, never cancelled.
fn plan_from_origin(
    r: &Robot,
    goal: &Goal,
    obstacles: &[Obstacle],
    prims: &[peri::model::plan::Primitive],
) -> Result<peri::model::plan::Plan, PlanError> {
    plan(
        FloorPose::IDENTITY,
        goal,
        obstacles,
        prims,
        &Footprint::of(r),
        &Limits::default(),
        &|| false,
    )
}

#[test]
fn staged_primitives_are_the_table_1_gaits() {
    let r = robot();
    for (gait, phi) in [
        (Gait::Forward, [200.0, 200.0]),
        (Gait::Left, [100.0, 200.0]),
    ] {
        let crawl = r.crawl(gait, 1).unwrap()[0];
        let prim = r.primitive(phi, Schedule::Staged).unwrap();
        assert_eq!(prim.motion, crawl, "{gait:?}");
        assert_eq!(prim.targets_deg.len(), 4);
    }
}

#[test]
fn mirrored_angles_mirror_the_cycle() {
    let r = robot();
    for schedule in [Schedule::Staged, Schedule::Direct] {
        let a = r.primitive([80.0, 190.0], schedule).unwrap();
        let b = r.primitive([190.0, 80.0], schedule).unwrap();
        assert!(a.heading_rad() > 0.0, "φR > φL turns left");
        assert_eq!(a.motion.heading_rad, -b.motion.heading_rad);
        assert_eq!(a.motion.x_mm, -b.motion.x_mm);
        assert_eq!(a.motion.y_mm, b.motion.y_mm);
        assert!(a.expansion_s() > 0.0);
    }
}

#[test]
fn inverse_finds_the_heading_asked_with_the_most_travel() {
    let r = robot();
    let n = 6;
    let table = r
        .primitive_table(n, Schedule::Staged, &|| false)
        .unwrap()
        .unwrap();
    for deg in [-12.0, 4.0, 10.0] {
        let want = deg_to_rad(deg);
        let best = inverse(
            &r,
            &table,
            n,
            peri::model::plan::Want::Heading { rad: want },
        )
        .unwrap()
        .unwrap();
        assert!(
            (best.heading_rad() - want).abs() < 1e-7,
            "{deg}: {}",
            best.heading_rad()
        );
        // Brute force along every grid edge (32 points each): no point turning within 0.05°
        // of it travels further by more than 1 %.
        let mut rival: f64 = 0.0;
        for row in 0..n {
            for col in 0..n {
                let a = &table[row * n + col];
                for b in [
                    (col + 1 < n).then(|| &table[row * n + col + 1]),
                    (row + 1 < n).then(|| &table[(row + 1) * n + col]),
                ]
                .into_iter()
                .flatten()
                {
                    for i in 1..32 {
                        let t = i as f64 / 32.0;
                        let phi = [
                            a.phi_deg[0] + (b.phi_deg[0] - a.phi_deg[0]) * t,
                            a.phi_deg[1] + (b.phi_deg[1] - a.phi_deg[1]) * t,
                        ];
                        let Ok(p) = r.primitive(phi, Schedule::Staged) else {
                            continue;
                        };
                        if (p.heading_rad() - want).abs() < deg_to_rad(0.05) {
                            rival = rival.max(p.travel_mm());
                        }
                    }
                }
            }
        }
        assert!(
            best.travel_mm() >= 0.99 * rival,
            "{deg}: {} < {rival}",
            best.travel_mm()
        );
    }
}

fn deg_to_rad(d: f64) -> f64 {
    d.to_radians()
}

#[test]
fn cli_inverse_and_its_limits() {
    let v = peri_json(&[
        "inverse",
        "--heading-deg",
        "8",
        "--grid",
        "8",
        "--format",
        "json",
    ]);
    let row = &v["rows"][0];
    assert!(
        (row["heading_deg"].as_f64().unwrap() - 8.0).abs() < 1e-5,
        "{row}"
    );
    assert!(row["travel_mm"].as_f64().unwrap() > 1.0);
    let v = peri_json(&[
        "inverse",
        "--radius-mm",
        "150",
        "--right",
        "--grid",
        "8",
        "--format",
        "json",
    ]);
    let row = &v["rows"][0];
    assert!(
        (row["radius_mm"].as_f64().unwrap() - 150.0).abs() < 1e-3,
        "{row}"
    );
    assert!(row["heading_deg"].as_f64().unwrap() < 0.0);
    peri()
        .args(["inverse", "--heading-deg", "170", "--grid", "8"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--heading-deg = 170: no cycle of this design turns that much",
        ));
    peri()
        .args(["inverse", "--radius-mm", "-5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--radius-mm = -5"));
    peri()
        .args(["inverse"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("give --radius-mm"));
}

/// A few obstacles between the start and a goal 1 m away.
fn course() -> Vec<Obstacle> {
    let mut v = vec![
        Obstacle::Rect {
            x_mm: -60.0,
            y_mm: 300.0,
            width_mm: 200.0,
            height_mm: 20.0,
            angle_deg: 0.0,
        },
        Obstacle::Circle {
            x_mm: 120.0,
            y_mm: 600.0,
            radius_mm: 50.0,
        },
    ];
    for k in 0..8 {
        v.push(Obstacle::Circle {
            x_mm: if k % 2 == 0 { -250.0 } else { 250.0 },
            y_mm: 100.0 + 110.0 * k as f64,
            radius_mm: 25.0,
        });
    }
    v
}

/// Whether the robot touches `o` anywhere along `cycles` run from the identity: every 2 ms of
/// each cycle's expansion under the dynamic model (its trace), then the contraction as its
/// reversal; the robot's outline sampled as points every millimetre along the boundary of the
/// hull of its two plates. Shares nothing with the planner's collision test but the outline's
/// size.
fn touches_on_the_way(
    r: &Robot,
    cycles: &[[f64; 2]],
    staged: bool,
    obstacles: &[Obstacle],
) -> bool {
    let foot = Footprint::of(r);
    let mut body = FloorPose::IDENTITY;
    for phi in cycles {
        let targets: Vec<(f64, f64)> = if staged {
            (1..=4)
                .map(|k| {
                    (
                        (phi[0] * k as f64 / 4.0).to_radians(),
                        (phi[1] * k as f64 / 4.0).to_radians(),
                    )
                })
                .collect()
        } else {
            vec![(phi[0].to_radians(), phi[1].to_radians())]
        };
        let tl = r.simulate(&targets).unwrap();
        let mut fronts = Vec::new();
        r.sample_timeline(&tl, tl.sample_times(2e-3), |s| {
            fronts.push(FloorPose {
                x_mm: s.pose.solved.centroid_mm[0],
                y_mm: s.pose.solved.centroid_mm[1],
                heading_rad: s.pose.heading_rad,
            })
        });
        let expanded = *fronts.last().unwrap();
        let frames: Vec<(FloorPose, FloorPose)> = fronts
            .iter()
            .map(|f| (body, body.compose(f)))
            .chain(fronts.iter().rev().map(|f| {
                let front = body.compose(&expanded);
                (front.compose(&f.inverse()), front)
            }))
            .collect();
        for (b, f) in &frames {
            if outline_points(&foot, b, f)
                .iter()
                .any(|p| obstacles.iter().any(|o| contains(o, *p)))
            {
                return true;
            }
        }
        let schedule = if staged {
            Schedule::Staged
        } else {
            Schedule::Direct
        };
        body = body.compose(&r.primitive(*phi, schedule).unwrap().motion);
    }
    false
}

fn outline_points(foot: &Footprint, back: &FloorPose, front: &FloorPose) -> Vec<[f64; 2]> {
    let (w, d) = (foot.half_width_mm, foot.half_depth_mm);
    let corner = |f: &FloorPose, u: f64, v: f64| {
        let p = f.compose(&FloorPose {
            x_mm: u,
            y_mm: v,
            heading_rad: 0.0,
        });
        [p.x_mm, p.y_mm]
    };
    // The outer outline: the back plate's rear edge, the sides from back to front, the front
    // plate's front edge (for a robot turned by less than 90° across one cycle, the hull).
    let loop_pts = [
        corner(back, -w, -d),
        corner(back, w, -d),
        corner(front, w, -d),
        corner(front, w, d),
        corner(front, -w, d),
        corner(front, -w, -d),
        corner(back, -w, d),
        corner(back, -w, -d),
    ];
    let mut out = Vec::new();
    for s in loop_pts.windows(2) {
        let n = ((s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]))
            .ceil()
            .max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            out.push([
                s[0][0] + (s[1][0] - s[0][0]) * t,
                s[0][1] + (s[1][1] - s[0][1]) * t,
            ]);
        }
    }
    out
}

fn contains(o: &Obstacle, p: [f64; 2]) -> bool {
    match *o {
        Obstacle::Circle {
            x_mm,
            y_mm,
            radius_mm,
        } => (p[0] - x_mm).hypot(p[1] - y_mm) <= radius_mm,
        Obstacle::Rect {
            x_mm,
            y_mm,
            width_mm,
            height_mm,
            angle_deg,
        } => {
            let (s, c) = angle_deg.to_radians().sin_cos();
            let (dx, dy) = (p[0] - x_mm, p[1] - y_mm);
            let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
            u.abs() <= width_mm / 2.0 && v.abs() <= height_mm / 2.0
        }
    }
}

#[test]
fn a_plan_reaches_its_goal_and_keeps_clear() {
    let r = robot();
    let table = r
        .primitive_table(12, Schedule::Staged, &|| false)
        .unwrap()
        .unwrap();
    let prims = actions(&table, 4);
    assert!(prims.len() >= 5, "a straight cycle and turns either way");
    let obstacles = course();
    let goal = Goal {
        x_mm: 0.0,
        y_mm: 1000.0,
        heading_rad: 0.0,
        tol_mm: 15.0,
        tol_rad: 10f64.to_radians(),
    };
    let p = plan_from_origin(&r, &goal, &obstacles, &prims).unwrap();
    let end = p.poses.last().unwrap();
    assert!((end.x_mm - goal.x_mm).hypot(end.y_mm - goal.y_mm) <= goal.tol_mm);
    assert!(end.heading_rad.abs() <= goal.tol_rad);
    // Each pose is the exact composition of its cycles.
    let mut pose = FloorPose::IDENTITY;
    for (k, &c) in p.cycles.iter().enumerate() {
        pose = pose.compose(&prims[c].motion);
        assert_eq!(pose, p.poses[k]);
    }
    let angles: Vec<[f64; 2]> = p.cycles.iter().map(|&c| prims[c].phi_deg).collect();
    assert!(!touches_on_the_way(&r, &angles, true, &obstacles));
    // The course is in the way: without the obstacles a shorter plan exists.
    let free = plan_from_origin(&r, &goal, &[], &prims).unwrap();
    assert!(free.cycles.len() <= p.cycles.len());
    assert!(
        touches_on_the_way(
            &r,
            &free
                .cycles
                .iter()
                .map(|&c| prims[c].phi_deg)
                .collect::<Vec<_>>(),
            true,
            &obstacles
        ),
        "the straight plan would hit the course (else the test shows nothing)"
    );
}

#[test]
fn a_schedule_crawls_to_the_poses_of_its_plan() {
    for schedule in [Schedule::Direct, Schedule::Staged] {
        schedule_crawls(schedule);
    }
}

fn schedule_crawls(schedule: Schedule) {
    let r = robot();
    let table = r.primitive_table(8, schedule, &|| false).unwrap().unwrap();
    let prims = actions(&table, 3);
    let used: Vec<_> = [0usize, 1, 2, 0]
        .iter()
        .map(|&k| &prims[k.min(prims.len() - 1)])
        .collect();
    let omega = r.tower.omega_rad_s.to_degrees();
    let rows = servo_schedule(&used, omega, 0.01);
    let targets = schedule_targets(&rows, r.tower.max_phi().to_degrees(), omega).unwrap();
    assert_eq!(targets.len(), used.len());
    let crawled = r.crawl_targets(&targets).unwrap();
    let mut pose = FloorPose::IDENTITY;
    for (k, prim) in used.iter().enumerate() {
        pose = pose.compose(&prim.motion);
        assert_eq!(crawled[k], pose, "cycle {}", k + 1);
    }
}

#[test]
fn cli_plan_schedule_and_crawl_agree() {
    let dir = tempfile::tempdir().unwrap();
    let obstacles = dir.path().join("obstacles.toml");
    fs::write(
        &obstacles,
        "[[obstacles]]\nshape = \"circle\"\nx_mm = 0\ny_mm = 150\nradius_mm = 30\n",
    )
    .unwrap();
    let (plan_json, sched) = (
        dir.path().join("plan.json"),
        dir.path().join("schedule.csv"),
    );
    let planned = peri_json(&[
        "plan",
        "--goal",
        "0,300,0",
        "--obstacles",
        obstacles.to_str().unwrap(),
        "--grid",
        "8",
        "--out",
        plan_json.to_str().unwrap(),
        "--schedule-out",
        sched.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let crawled = peri_json(&[
        "crawl",
        "--schedule",
        sched.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let (p, c) = (
        planned["rows"].as_array().unwrap(),
        crawled["rows"].as_array().unwrap(),
    );
    assert!(!p.is_empty() && p.len() == c.len());
    for (a, b) in p.iter().zip(c) {
        for k in ["cycle", "x_mm", "y_mm", "heading_deg"] {
            assert_eq!(a[k], b[k], "{k}: {a} vs {b}");
        }
    }
    // The plan round-trips through its file: run again from it, its cycles reach its poses.
    let again = peri_json(&[
        "crawl",
        "--plan",
        plan_json.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(again["rows"], crawled["rows"]);
    // With another design the same plan goes elsewhere, and says so.
    peri()
        .args([
            "--set",
            "feet.mu=0.3",
            "crawl",
            "--plan",
            plan_json.to_str().unwrap(),
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("a plan made for another design?"));
    let file: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&plan_json).unwrap()).unwrap();
    assert_eq!(file["cycles"].as_array().unwrap().len(), p.len());
    assert!(file["duration_s"].as_f64().unwrap() > 0.0);
    // A goal where the robot already is: no cycles, and a schedule that crawls nowhere.
    let here = dir.path().join("here.csv");
    let none = peri_json(&[
        "plan",
        "--goal",
        "0,5,0",
        "--schedule-out",
        here.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(none["rows"].as_array().unwrap().len(), 0);
    let stay = peri_json(&[
        "crawl",
        "--schedule",
        here.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(stay["rows"].as_array().unwrap().len(), 0);
    // A schedule too long for `peri crawl` to read back is refused before it is written.
    let long = dir.path().join("long.csv");
    peri()
        .args([
            "plan",
            "--goal",
            "0,8000,0",
            "--rate-hz",
            "10000",
            "--schedule-out",
            long.to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("--rate-hz = 10000")
                .and(predicate::str::contains("lower --rate-hz")),
        );
    assert!(!long.exists());
    let text = fs::read_to_string(&sched).unwrap();
    assert!(
        text.starts_with("t_s,cycle,phase,phi_l_deg,phi_r_deg\n"),
        "{}",
        &text[..80]
    );
}

#[test]
fn goals_that_cannot_be_reached_say_why() {
    let r = robot();
    let table = r
        .primitive_table(8, Schedule::Staged, &|| false)
        .unwrap()
        .unwrap();
    let prims = actions(&table, 2);
    let foot = Footprint::of(&r);
    let limits = Limits::default();
    let at = |x, y, deg: f64, tol_deg: f64| Goal {
        x_mm: x,
        y_mm: y,
        heading_rad: deg.to_radians(),
        tol_mm: 10.0,
        tol_rad: tol_deg.to_radians(),
    };
    // The goal inside an obstacle.
    let rock = [Obstacle::Circle {
        x_mm: 0.0,
        y_mm: 400.0,
        radius_mm: 80.0,
    }];
    let e = plan(
        FloorPose::IDENTITY,
        &at(0.0, 400.0, 0.0, 10.0),
        &rock,
        &prims,
        &foot,
        &limits,
        &|| false,
    )
    .unwrap_err();
    assert_eq!(e, PlanError::GoalBlocked);
    // The robot boxed in: every pose it can reach is searched, in bounded time.
    let walls = [
        Obstacle::Rect {
            x_mm: 0.0,
            y_mm: -60.0,
            width_mm: 400.0,
            height_mm: 10.0,
            angle_deg: 0.0,
        },
        Obstacle::Rect {
            x_mm: 0.0,
            y_mm: 260.0,
            width_mm: 400.0,
            height_mm: 10.0,
            angle_deg: 0.0,
        },
        Obstacle::Rect {
            x_mm: -200.0,
            y_mm: 100.0,
            width_mm: 10.0,
            height_mm: 330.0,
            angle_deg: 0.0,
        },
        Obstacle::Rect {
            x_mm: 200.0,
            y_mm: 100.0,
            width_mm: 10.0,
            height_mm: 330.0,
            angle_deg: 0.0,
        },
    ];
    let small = Limits {
        max_cycles: 60,
        ..Limits::default()
    };
    let e = plan(
        FloorPose::IDENTITY,
        &at(0.0, 600.0, 0.0, 10.0),
        &walls,
        &prims,
        &foot,
        &small,
        &|| false,
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::Blocked { .. }), "{e}");
    // Too far for the cycles allowed.
    let e = plan(
        FloorPose::IDENTITY,
        &at(0.0, 5000.0, 0.0, 10.0),
        &[],
        &prims,
        &foot,
        &small,
        &|| false,
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::OutOfReach { .. }), "{e}");
    // A heading the lattice cannot hit that closely.
    let few = Limits {
        max_cycles: 8,
        ..Limits::default()
    };
    let e = plan(
        FloorPose::IDENTITY,
        &at(0.0, 60.0, 7.0, 0.001),
        &[],
        &prims,
        &foot,
        &few,
        &|| false,
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::HeadingTooTight { .. }), "{e}");
    // Cancelled.
    let e = plan(
        FloorPose::IDENTITY,
        &at(0.0, 900.0, 0.0, 10.0),
        &walls,
        &prims,
        &foot,
        &limits,
        &|| true,
    );
    assert!(
        matches!(
            e,
            Err(PlanError::Cancelled) | Err(PlanError::Blocked { .. })
        ),
        "{e:?}"
    );
}

#[test]
fn bad_goals_files_and_schedules_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "obstacles = [{ shape = \"circle\", x_mm = 0, y_mm = 1, radius_mm = -3 }]\n",
            "radius_mm = -3",
        ),
        ("obstacles = [{ shape = \"blob\" }]\n", "blob"),
        (
            "obstacles = [{ shape = \"circle\", x_mm = 0, y_mm = 1, radius_mm = 3, colour = 1 }]\n",
            "colour",
        ),
        (
            "obstacles = [{ shape = \"rect\", x_mm = nan, y_mm = 1, width_mm = 3, height_mm = 2 }]\n",
            "x_mm = NaN",
        ),
    ];
    for (i, (text, says)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("o{i}.toml"));
        fs::write(&f, text).unwrap();
        peri()
            .args([
                "plan",
                "--goal",
                "0,100,0",
                "--obstacles",
                f.to_str().unwrap(),
            ])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--obstacles").and(predicate::str::contains(*says)));
    }
    for goal in ["1,2", "a,b,c", "0,inf,0", "0,1e9,0"] {
        peri()
            .args(["plan", "--goal", goal])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--goal"));
    }
    let out = dir.path().join("plan.txt");
    peri()
        .args(["plan", "--goal", "0,100,0", "--out", out.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--out").and(predicate::str::contains(".json")));
    assert!(!out.exists());
    let schedules = [
        (
            "t_s,cycle,phase,phi_l_deg,phi_r_deg\n0,1,expand,0,0\n0.001,1,expand,90,0\n",
            "faster than",
        ),
        (
            "t_s,cycle,phase,phi_l_deg,phi_r_deg\n0,1,expand,0,0\n1,1,expand,500,0\n",
            "phi_l_deg = 500",
        ),
        (
            "t_s,cycle,phase,phi_l_deg,phi_r_deg\n0,1,sideways,0,0\n",
            "row 1",
        ),
        (
            "t_s,cycle,phase,phi_l_deg,phi_r_deg\n0,1,expand,0,0\n1,1,expand,50,50\n",
            "contracted",
        ),
        (
            "t_s,cycle,phase,phi_l_deg,phi_r_deg\n1,1,expand,0,0\n0,1,expand,0,0\n",
            "before the row above",
        ),
    ];
    for (i, (text, says)) in schedules.iter().enumerate() {
        let f = dir.path().join(format!("s{i}.csv"));
        fs::write(&f, text).unwrap();
        peri()
            .args(["crawl", "--schedule", f.to_str().unwrap()])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--schedule").and(predicate::str::contains(*says)));
    }
}

#[test]
fn a_schedule_holds_its_targets_exactly() {
    use peri::model::plan::Primitive;
    // Angles whose travel time Δ/ω does not multiply back to Δ exactly, among many others.
    let omega = 720.0;
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 300.0
    };
    let prims: Vec<Primitive> = (0..400)
        .map(|_| {
            let targets_deg = vec![[next(), next()], [next() + 300.0, next() + 300.0]];
            Primitive {
                phi_deg: targets_deg[1],
                schedule: Schedule::Staged,
                targets_deg,
                // Each step ends the moment its slower servo arrives: no row in between.
                step_s: vec![0.0, 0.0],
                front: Vec::new(),
                motion: FloorPose::IDENTITY,
            }
        })
        .map(|mut p| {
            let d0 = p.targets_deg[0][0].max(p.targets_deg[0][1]) / omega;
            let d1 = (p.targets_deg[1][0] - p.targets_deg[0][0])
                .abs()
                .max((p.targets_deg[1][1] - p.targets_deg[0][1]).abs())
                / omega;
            p.step_s = vec![d0, d1];
            p
        })
        .collect();
    let used: Vec<&Primitive> = prims.iter().collect();
    let rows = servo_schedule(&used, omega, 1.0);
    let targets = schedule_targets(&rows, 601.0, omega).unwrap();
    for (p, t) in prims.iter().zip(&targets) {
        assert_eq!(&p.targets_deg, t);
    }
}

#[test]
fn a_routes_crawl_ends_each_cycle_at_the_plans_pose_and_names_its_primitive() {
    use peri::scene::anim::{Crawl, primitive_legs};
    let r = robot();
    let table = r
        .primitive_table(8, Schedule::Staged, &|| false)
        .unwrap()
        .unwrap();
    let prims = actions(&table, 4);
    let goal = Goal {
        x_mm: 60.0,
        y_mm: 200.0,
        heading_rad: 30f64.to_radians(),
        tol_mm: 10.0,
        tol_rad: 10f64.to_radians(),
    };
    let found = plan_from_origin(&r, &goal, &[], &prims).unwrap();
    assert!(found.cycles.len() >= 3, "{:?}", found.cycles);
    let kinds: std::collections::BTreeSet<usize> = found.cycles.iter().copied().collect();
    assert!(
        kinds.len() >= 2,
        "a route of one kind of cycle shows nothing"
    );
    let legs = primitive_legs(&r, &prims, 0.01).unwrap();
    let crawl = Crawl::route(&r, legs, &found.cycles);
    assert_eq!(crawl.cycles(), found.cycles.len());
    let poses = crawl.poses();
    for (k, (got, want)) in poses[1..].iter().zip(&found.poses).enumerate() {
        let off = (got.x_mm - want.x_mm)
            .hypot(got.y_mm - want.y_mm)
            .max((got.heading_rad - want.heading_rad).abs());
        assert!(off < 1e-9, "cycle {}: {got:?} vs {want:?}", k + 1);
    }
    // Frames run through every cycle in order, time increasing; each caption names its cycle
    // of the route and its primitive.
    let mut last_t = -1.0;
    for k in 0..crawl.cycles() {
        let f = crawl.frame(crawl.cycle_start(k)).unwrap();
        assert_eq!(f.cycle, k + 1);
        assert!(f.t_s > last_t);
        last_t = f.t_s;
        assert_eq!(crawl.cycle_start_s(k), f.t_s);
        let label = prims[found.cycles[k]].label();
        let caption = f.caption();
        assert!(
            caption.contains(&format!(
                "cycle {} of {}: {label}",
                k + 1,
                found.cycles.len()
            )),
            "{caption}"
        );
    }
    // The last frame: the body at rest at the end pose, its front plate where the front plate
    // is then.
    let end = crawl.frame(crawl.len() - 1).unwrap();
    let fin = *found.poses.last().unwrap();
    let b = end.robot.back;
    assert!((b.x_mm - fin.x_mm).abs() < 1e-9 && (b.y_mm - fin.y_mm).abs() < 1e-9);
    assert_eq!(crawl.front_mm(crawl.len() - 1), Some(end.front_mm));
    assert_eq!(crawl.frame_at(crawl.duration_s()), crawl.len() - 1);
    assert_eq!(crawl.frame_at(0.0), 0);
}

#[test]
fn a_plan_records_as_a_gif_and_as_frames_with_its_cycles() {
    let dir = tempfile::tempdir().unwrap();
    let plan_json = dir.path().join("plan.json");
    let planned = peri_json(&[
        "plan",
        "--goal",
        "30,90,20",
        "--grid",
        "8",
        "--out",
        plan_json.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let cycles = planned["rows"].as_array().unwrap().len();
    assert!(cycles >= 2, "{planned}");
    let gif = dir.path().join("plan.gif");
    let a = peri()
        .args(["record", "--plan", plan_json.to_str().unwrap()])
        .args(["--fps", "5", "--size", "80x50", "--overlay", "--out"])
        .arg(&gif)
        .assert()
        .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("wrote"), "{err}");
    assert_eq!(&fs::read(&gif).unwrap()[..6], b"GIF89a");
    // A route plays in real time: one frame every 0.2 s of the whole route's crawl (each
    // cycle's expansion and its reversal), whatever its cycles' durations.
    let r = robot();
    let file: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&plan_json).unwrap()).unwrap();
    let total: f64 = file["cycles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let phi = [
                c["phi_deg"][0].as_f64().unwrap(),
                c["phi_deg"][1].as_f64().unwrap(),
            ];
            2.0 * r.primitive(phi, Schedule::Staged).unwrap().expansion_s()
        })
        .sum();
    assert!((total - file["duration_s"].as_f64().unwrap()).abs() < 1e-9);
    let expected = peri::model::robot::sample_count(total, 0.2);
    assert!(
        ((expected - 1) as f64 * 0.2 - total).abs() <= 0.2,
        "{expected} frames for {total} s"
    );
    let frames = dir.path().join("frames/");
    peri()
        .args(["record", "--plan", plan_json.to_str().unwrap()])
        .args(["--fps", "5", "--size", "80x50", "--out"])
        .arg(&frames)
        .assert()
        .success();
    assert_eq!(fs::read_dir(&frames).unwrap().count(), expected);
    // A plan and a gait at once, or a plan of another design's angles, are refused.
    crate::common::rejects(
        &[
            "record",
            "--plan",
            plan_json.to_str().unwrap(),
            "--preset",
            "left",
            "--out",
            "x.gif",
        ],
        &["--preset"],
    );
    let mut bad = file.clone();
    bad["cycles"][0]["phi_deg"][0] = serde_json::json!(999.0);
    let bad_json = dir.path().join("bad.json");
    fs::write(&bad_json, bad.to_string()).unwrap();
    crate::common::rejects(
        &[
            "record",
            "--plan",
            bad_json.to_str().unwrap(),
            "--out",
            "x.gif",
        ],
        &["--plan", "cycle 1: phi_deg[0] = 999: allowed 0..="],
    );
    assert!(!std::path::Path::new("x.gif").exists());
    let mut bad = file.clone();
    bad["goal"]["tol_mm"] = serde_json::json!(1e300);
    fs::write(&bad_json, bad.to_string()).unwrap();
    crate::common::rejects(
        &[
            "record",
            "--plan",
            bad_json.to_str().unwrap(),
            "--out",
            "x.gif",
        ],
        &["--plan", "goal.tol_mm = 1e300: allowed above 0 up to 1e6"],
    );
}

#[test]
fn a_primitive_as_built_scatters_over_the_designs_tolerances() {
    let p = Params::defaults();
    let phi = [150.0, 200.0];
    let built = peri::model::plan::primitive_as_built(&p, phi, Schedule::Staged, 8, 0).unwrap();
    // The same numbers as each sample's own primitive, gathered by hand.
    let designs = peri::model::tolerance::samples(&p, &p.tolerance, 8, 0).unwrap();
    let headings: Vec<f64> = designs
        .iter()
        .filter_map(|q| Robot::new(q).primitive(phi, Schedule::Staged).ok())
        .map(|q| q.heading_rad().to_degrees())
        .collect();
    assert_eq!(built.samples, 8);
    assert_eq!(built.failed, 8 - headings.len());
    assert_eq!(built.heading_deg, peri::model::robust::Stats::of(&headings));
    // Tolerances scatter the cycle, around what it does as designed.
    let nominal = robot().primitive(phi, Schedule::Staged).unwrap();
    let (h, t) = (&built.heading_deg, &built.travel_mm);
    assert!(h.sd > 0.0 && t.sd > 0.0, "{h:?} {t:?}");
    assert!(h.p10 <= h.mean && h.mean <= h.p90);
    assert!(
        (h.mean - nominal.heading_rad().to_degrees()).abs() < 3.0 * h.sd.max(0.5),
        "{h:?} vs {}",
        nominal.heading_rad().to_degrees()
    );
    // The command line gives the same, beside the cycle `peri inverse` finds.
    let v = peri_json(&[
        "inverse",
        "--radius-mm",
        "150",
        "--as-built",
        "8",
        "--format",
        "json",
    ]);
    let row = &v["rows"][0];
    let phi = [
        row["phi_l_deg"].as_f64().unwrap(),
        row["phi_r_deg"].as_f64().unwrap(),
    ];
    let built = peri::model::plan::primitive_as_built(&p, phi, Schedule::Staged, 8, 0).unwrap();
    let r6 = |x: f64| (x * 1e6).round() / 1e6;
    assert_eq!(row["samples"], 8);
    assert_eq!(
        row["heading_deg_p90"].as_f64().unwrap(),
        r6(built.heading_deg.p90)
    );
    assert_eq!(
        row["travel_mm_mean"].as_f64().unwrap(),
        r6(built.travel_mm.mean)
    );
    crate::common::rejects(
        &["inverse", "--radius-mm", "150", "--as-built", "1"],
        &["--as-built = 1: allowed 2..=65536 samples"],
    );
}
