//! `peri inverse`, `peri plan` and `peri crawl --schedule`: driving Peri (docs/model.md §14).

use super::output::{r6, rows, shown};
use super::{CliError, CliResult, Format, finite};
use crate::io::atomic::Target;
use crate::model::params::Params;
use crate::model::plan::{
    Footprint, Goal, Limits, Obstacle, PlanError, Primitive, Schedule, ScheduleRow, Want, actions,
    inverse, plan, schedule_targets, servo_schedule,
};
use crate::model::robot::{FloorPose, Robot};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

pub use crate::io::plan::MAX_OBSTACLES;
use crate::io::plan::{GoalJson, PlanFile, PrimitiveRow};
pub use crate::io::plan::{MAX_SCHEDULE_ROWS, schedule_csv};

#[derive(Debug, clap::Args)]
pub struct InverseArgs {
    /// The turning radius wanted, mm (a left turn; --right for a right one).
    #[arg(
        long,
        value_name = "R",
        allow_hyphen_values = true,
        conflicts_with = "heading_deg"
    )]
    pub radius_mm: Option<f64>,
    /// The heading change per cycle wanted, degrees (positive turns left).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub heading_deg: Option<f64>,
    /// With --radius-mm: turn right.
    #[arg(long)]
    pub right: bool,
    /// How the servos reach their final angles.
    #[arg(long, value_enum, default_value = "staged")]
    pub schedule: Schedule,
    /// Final angles per servo in the table searched (its grid over the servo range).
    #[arg(long, value_name = "N", default_value_t = 16)]
    pub grid: usize,
    /// Also the cycle's scatter as built: its heading change and travel over N samples of the
    /// design's tolerances (mean, σ, P10, P90), and how many samples cannot make it.
    #[arg(long, value_name = "N")]
    pub as_built: Option<usize>,
    /// Seed of the samples as built.
    #[arg(long, value_name = "S", default_value_t = crate::model::robust::DEFAULT_SEED)]
    pub seed: u32,
}

/// A primitive and its scatter as built.
#[derive(Debug, Serialize)]
struct AsBuiltRow {
    phi_l_deg: f64,
    phi_r_deg: f64,
    schedule: Schedule,
    heading_deg: f64,
    radius_mm: Option<f64>,
    travel_mm: f64,
    samples: usize,
    failed: usize,
    heading_deg_mean: f64,
    heading_deg_sd: f64,
    heading_deg_p10: f64,
    heading_deg_p90: f64,
    travel_mm_mean: f64,
    travel_mm_sd: f64,
    travel_mm_p10: f64,
    travel_mm_p90: f64,
}

fn primitive_row(p: &Primitive) -> PrimitiveRow {
    PrimitiveRow::of(p)
}

fn check_grid(n: usize) -> Result<usize, CliError> {
    if (2..=64).contains(&n) {
        Ok(n)
    } else {
        Err(CliError::Input(format!(
            "--grid = {n}: allowed 2..=64 final angles per servo"
        )))
    }
}

fn table(robot: &Robot, n: usize, schedule: Schedule) -> Result<Vec<Primitive>, CliError> {
    Ok(robot
        .primitive_table(n, schedule, &|| false)?
        .expect("never cancelled"))
}

pub fn run_inverse(a: &InverseArgs, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let n = check_grid(a.grid)?;
    let want = match (a.radius_mm, a.heading_deg) {
        (Some(r), None) => {
            let r = finite("--radius-mm", r)?;
            if r <= 0.0 {
                return Err(CliError::Input(format!(
                    "--radius-mm = {r}: must be positive (use --right for a right turn)"
                )));
            }
            Want::Radius {
                mm: r,
                left: !a.right,
            }
        }
        (None, Some(h)) => {
            if a.right {
                return Err(CliError::Input(
                    "--right goes with --radius-mm; give --heading-deg a negative value for a right turn".into(),
                ));
            }
            let h = finite("--heading-deg", h)?;
            Want::Heading {
                rad: h.to_radians(),
            }
        }
        _ => {
            return Err(CliError::Input(
                "give --radius-mm R (with --right for a right turn) or --heading-deg H".into(),
            ));
        }
    };
    let robot = Robot::new(p);
    let t = table(&robot, n, a.schedule)?;
    let Some(best) = inverse(&robot, &t, n, want)? else {
        let (lo, hi) = t
            .iter()
            .map(|q| q.heading_rad().to_degrees())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
                (lo.min(h), hi.max(h))
            });
        let min_r = t
            .iter()
            .map(Primitive::radius_mm)
            .fold(f64::INFINITY, f64::min);
        return Err(CliError::Input(match want {
            Want::Heading { rad } => format!(
                "--heading-deg = {}: no cycle of this design turns that much; its cycles turn \
                 {lo:.2}° to {hi:.2}° ({} schedule)",
                rad.to_degrees(),
                a.schedule.name()
            ),
            Want::Radius { mm, .. } => format!(
                "--radius-mm = {mm}: no cycle of this design turns that tightly; its tightest \
                 turn has a radius of {min_r:.1} mm ({} schedule)",
                a.schedule.name()
            ),
        }));
    };
    let Some(n) = a.as_built else {
        return rows(format, &[primitive_row(&best)], Default::default(), out);
    };
    crate::model::robust::check_samples(n).map_err(|_| {
        CliError::Input(format!(
            "--as-built = {n}: allowed 2..={} samples",
            crate::model::tolerance::MAX_SAMPLES
        ))
    })?;
    let built = crate::model::plan::primitive_as_built(p, best.phi_deg, a.schedule, n, a.seed)
        .map_err(|e| CliError::Input(format!("--as-built: {e}")))?;
    let b = primitive_row(&best);
    let (h, t) = (&built.heading_deg, &built.travel_mm);
    let row = AsBuiltRow {
        phi_l_deg: b.phi_l_deg,
        phi_r_deg: b.phi_r_deg,
        schedule: b.schedule,
        heading_deg: b.heading_deg,
        radius_mm: b.radius_mm,
        travel_mm: b.travel_mm,
        samples: built.samples,
        failed: built.failed,
        heading_deg_mean: r6(h.mean),
        heading_deg_sd: r6(h.sd),
        heading_deg_p10: r6(h.p10),
        heading_deg_p90: r6(h.p90),
        travel_mm_mean: r6(t.mean),
        travel_mm_sd: r6(t.sd),
        travel_mm_p10: r6(t.p10),
        travel_mm_p90: r6(t.p90),
    };
    rows(format, &[row], Default::default(), out)
}

#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The goal: X,Y in mm (the robot starts at 0,0 facing +Y) and its heading in degrees
    /// (anticlockwise from +Y).
    #[arg(long, value_name = "X,Y,HEADING", allow_hyphen_values = true)]
    pub goal: String,
    /// How close to the goal position counts as there, mm.
    #[arg(long, value_name = "MM", default_value_t = 10.0)]
    pub tol_mm: f64,
    /// How close to the goal heading counts as there, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 10.0)]
    pub tol_deg: f64,
    /// Obstacles: a TOML or JSON file of [[obstacles]] (shape = "circle" with x_mm, y_mm,
    /// radius_mm; or "rect" with x_mm, y_mm, width_mm, height_mm, angle_deg).
    #[arg(long, value_name = "FILE")]
    pub obstacles: Option<PathBuf>,
    /// How each cycle's servos reach their final angles.
    #[arg(long, value_enum, default_value = "staged")]
    pub schedule: Schedule,
    /// Final angles per servo in the table the cycles are chosen from.
    #[arg(long, value_name = "N", default_value_t = 16)]
    pub grid: usize,
    /// Turning cycles each way the planner may use (besides the straightest one).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub turns: usize,
    /// Most cycles a plan may have.
    #[arg(long, value_name = "N", default_value_t = 400)]
    pub max_cycles: usize,
    /// Writes the plan (goal, obstacles, cycles with their primitives and expected poses).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// Writes the servo schedule a controller plays (CSV: t_s, cycle, phase, phi_l_deg,
    /// phi_r_deg).
    #[arg(long, value_name = "FILE.csv")]
    pub schedule_out: Option<PathBuf>,
    /// Rows per second of the schedule (besides every start and stop of the servos).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate_hz: f64,
}

#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    #[serde(default)]
    obstacles: Vec<Obstacle>,
}

/// Reads and checks an obstacle file (TOML, or JSON when it ends in .json).
pub fn read_obstacles(path: &Path) -> Result<Vec<Obstacle>, CliError> {
    let text = super::input::read_text("--obstacles", path)?;
    let name = crate::escape::path(path);
    let json = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let file: ObstacleFile = if json {
        serde_json::from_str(&text)
            .map_err(|e| CliError::Input(format!("--obstacles = {name}: {e}")))?
    } else {
        toml::from_str(&text).map_err(|e| CliError::Input(format!("--obstacles = {name}: {e}")))?
    };
    crate::io::plan::check_obstacles(&file.obstacles)
        .map_err(|why| CliError::Input(format!("--obstacles = {name}: {why}")))?;
    Ok(file.obstacles)
}

fn parse_goal(s: &str) -> Result<[f64; 3], CliError> {
    let bad = |why: &str| {
        CliError::Input(format!(
            "--goal = {}: {why}; expected X,Y,HEADING (mm, mm, degrees), e.g. 0,300,0",
            shown(s)
        ))
    };
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(bad("three numbers are needed"));
    }
    let mut v = [0.0; 3];
    for (x, t) in v.iter_mut().zip(&parts) {
        *x = t.trim().parse::<f64>().map_err(|_| bad("not a number"))?;
        if !x.is_finite() || x.abs() > 1e7 {
            return Err(bad("each number finite and within ±1e7"));
        }
    }
    Ok(v)
}

fn check_out(flag: &str, path: &Path, ext: &str) -> Result<(), CliError> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !ok {
        return Err(CliError::Input(format!(
            "{flag} = {}: expected a file ending in .{ext}",
            crate::escape::path(path)
        )));
    }
    crate::io::atomic::check_target(path, Target::File).map_err(|why| {
        CliError::Input(format!(
            "{flag} = {}: cannot write there: {why}",
            crate::escape::path(path)
        ))
    })
}

#[derive(Debug, Serialize)]
struct CycleRow {
    cycle: usize,
    phi_l_deg: f64,
    phi_r_deg: f64,
    x_mm: f64,
    y_mm: f64,
    heading_deg: f64,
}

pub fn run_plan(a: &PlanArgs, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let [gx, gy, gh] = parse_goal(&a.goal)?;
    let tol_mm = finite("--tol-mm", a.tol_mm)?;
    let tol_deg = finite("--tol-deg", a.tol_deg)?;
    if tol_mm <= 0.0 {
        return Err(CliError::Input(format!(
            "--tol-mm = {tol_mm}: must be positive"
        )));
    }
    if !(tol_deg > 0.0 && tol_deg <= 180.0) {
        return Err(CliError::Input(format!(
            "--tol-deg = {tol_deg}: allowed above 0 up to 180"
        )));
    }
    let n = check_grid(a.grid)?;
    if a.turns > 16 {
        return Err(CliError::Input(format!(
            "--turns = {}: allowed 0..=16",
            a.turns
        )));
    }
    if !(1..=10_000).contains(&a.max_cycles) {
        return Err(CliError::Input(format!(
            "--max-cycles = {}: allowed 1..=10000",
            a.max_cycles
        )));
    }
    let rate = finite("--rate-hz", a.rate_hz)?;
    if !(1.0..=10_000.0).contains(&rate) {
        return Err(CliError::Input(format!(
            "--rate-hz = {rate}: allowed 1..=10000"
        )));
    }
    if let Some(path) = &a.out {
        check_out("--out", path, "json")?;
    }
    if let Some(path) = &a.schedule_out {
        check_out("--schedule-out", path, "csv")?;
    }
    let obstacles = match &a.obstacles {
        Some(path) => read_obstacles(path)?,
        None => Vec::new(),
    };
    let robot = Robot::new(p);
    let t = table(&robot, n, a.schedule)?;
    let prims = actions(&t, a.turns);
    let goal = Goal {
        x_mm: gx,
        y_mm: gy,
        heading_rad: gh.to_radians(),
        tol_mm,
        tol_rad: tol_deg.to_radians(),
    };
    let limits = Limits {
        max_cycles: a.max_cycles,
        ..Limits::default()
    };
    let found = plan(
        FloorPose::IDENTITY,
        &goal,
        &obstacles,
        &prims,
        &Footprint::of(&robot),
        &limits,
        &|| false,
    )
    .map_err(|e| match e {
        PlanError::Cancelled => CliError::Failure(e.to_string()),
        other => CliError::Input(format!("--goal = {}: {other}", shown(&a.goal))),
    })?;
    let used: Vec<&Primitive> = found.cycles.iter().map(|&k| &prims[k]).collect();
    let omega = robot.tower.omega_rad_s.to_degrees();
    let duration_s: f64 = used.iter().map(|p| 2.0 * p.expansion_s()).sum();
    if let Some(path) = &a.schedule_out {
        let rows = crate::model::plan::schedule_rows(&used, 1.0 / rate);
        if rows > MAX_SCHEDULE_ROWS as f64 {
            return Err(CliError::Input(format!(
                "--rate-hz = {rate}: the schedule of {} cycles ({duration_s:.1} s) would have \
                 {rows:.0} rows, more than the {MAX_SCHEDULE_ROWS} `peri crawl --schedule` \
                 reads; lower --rate-hz",
                used.len()
            )));
        }
        let sched = servo_schedule(&used, omega, 1.0 / rate);
        let bytes = schedule_csv(&sched)
            .map_err(|e| CliError::Failure(format!("cannot write --schedule-out: {e}")))?;
        crate::io::write_atomic(path, &bytes)
            .map_err(|e| super::output::write_error("--schedule-out", path, e))?;
    }
    if let Some(path) = &a.out {
        let goal = GoalJson {
            x_mm: gx,
            y_mm: gy,
            heading_deg: gh,
            tol_mm,
            tol_deg,
        };
        let file = PlanFile::new(goal, &obstacles, a.schedule, omega, &used, &found.poses);
        crate::io::write_atomic(path, file.to_text().as_bytes())
            .map_err(|e| super::output::write_error("--out", path, e))?;
    }
    let table: Vec<CycleRow> = used
        .iter()
        .zip(&found.poses)
        .enumerate()
        .map(|(i, (prim, pose))| CycleRow {
            cycle: i + 1,
            phi_l_deg: r6(prim.phi_deg[0]),
            phi_r_deg: r6(prim.phi_deg[1]),
            x_mm: r6(pose.x_mm),
            y_mm: r6(pose.y_mm),
            heading_deg: r6(pose.heading_rad.to_degrees()),
        })
        .collect();
    rows(format, &table, Default::default(), out)
}

#[derive(Debug, clap::Args)]
#[group(required = true, multiple = false)]
pub struct CrawlArgs {
    /// A servo schedule (CSV: t_s, cycle, phase, phi_l_deg, phi_r_deg), as `peri plan
    /// --schedule-out` writes it.
    #[arg(long, value_name = "FILE.csv")]
    pub schedule: Option<PathBuf>,
    /// A plan, as `peri plan --out` writes it: its cycles are run again and checked against
    /// the poses it expects (exit 1 where they differ).
    #[arg(long, value_name = "FILE.json")]
    pub plan: Option<PathBuf>,
}

/// Reads a plan file for `flag` and checks it for `robot` (servo angles within its range).
pub fn read_plan(flag: &str, path: &Path, robot: &Robot) -> Result<PlanFile, CliError> {
    let name = crate::escape::path(path);
    let text = super::input::read_text(flag, path)?;
    PlanFile::parse(&text, robot.tower.max_phi().to_degrees())
        .map_err(|why| CliError::Input(format!("{flag} = {name}: {why}")))
}

fn crawl_plan(path: &Path, robot: &Robot) -> Result<Vec<FloorPose>, CliError> {
    let name = crate::escape::path(path);
    let plan = read_plan("--plan", path, robot)?;
    let poses = robot.crawl_targets(&plan.targets())?;
    match plan.mismatch(&poses) {
        Some(why) => Err(CliError::Failure(format!("--plan = {name}: {why}"))),
        None => Ok(poses),
    }
}

#[derive(Debug, Serialize)]
struct PoseRow {
    cycle: usize,
    x_mm: f64,
    y_mm: f64,
    heading_deg: f64,
}

/// Reads a schedule file.
pub fn read_schedule(path: &Path) -> Result<Vec<ScheduleRow>, CliError> {
    let text = super::input::read_text("--schedule", path)?;
    let name = crate::escape::path(path);
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let mut out = Vec::new();
    for (i, row) in r.deserialize::<ScheduleRow>().enumerate() {
        if i >= MAX_SCHEDULE_ROWS {
            return Err(CliError::Input(format!(
                "--schedule = {name}: more than {MAX_SCHEDULE_ROWS} rows"
            )));
        }
        out.push(row.map_err(|e| {
            CliError::Input(format!(
                "--schedule = {name}: row {}: {e}; the columns are t_s, cycle, phase \
                 (expand or contract), phi_l_deg, phi_r_deg",
                i + 1
            ))
        })?);
    }
    Ok(out)
}

pub fn run_crawl(a: &CrawlArgs, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let robot = Robot::new(p);
    let poses = match (&a.schedule, &a.plan) {
        (Some(path), _) => {
            let rows_in = read_schedule(path)?;
            let targets = schedule_targets(
                &rows_in,
                robot.tower.max_phi().to_degrees(),
                robot.tower.omega_rad_s.to_degrees(),
            )
            .map_err(|e| {
                CliError::Input(format!("--schedule = {}: {e}", crate::escape::path(path)))
            })?;
            robot.crawl_targets(&targets)?
        }
        (None, Some(path)) => crawl_plan(path, &robot)?,
        (None, None) => {
            return Err(CliError::Input(
                "give --schedule FILE.csv or --plan FILE.json".into(),
            ));
        }
    };
    let table: Vec<PoseRow> = poses
        .iter()
        .enumerate()
        .map(|(i, f)| PoseRow {
            cycle: i + 1,
            x_mm: r6(f.x_mm),
            y_mm: r6(f.y_mm),
            heading_deg: r6(f.heading_rad.to_degrees()),
        })
        .collect();
    rows(format, &table, Default::default(), out)
}
