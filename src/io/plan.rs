//! The plan file (JSON), written by `peri plan --out` and the window's "save plan", read back
//! by `peri crawl --plan`, `peri record --plan` and the window's "open plan": the goal, the
//! obstacles, the schedule kind, and every cycle's final servo angles (full precision) with
//! the pose it is expected to reach. Errors name the field and the value.

use crate::model::plan::{Obstacle, Primitive, Schedule};
use crate::model::robot::FloorPose;
use serde::{Deserialize, Serialize};

/// Most cycles a plan file may hold (as `peri plan --max-cycles` allows).
pub const MAX_PLAN_CYCLES: usize = crate::model::plan::MAX_CYCLES;
/// Most obstacles a file may hold.
pub const MAX_OBSTACLES: usize = 10_000;

/// A plan as its file holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    pub goal: GoalJson,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    pub schedule: Schedule,
    pub omega_deg_s: f64,
    pub cycles: Vec<PlannedCycle>,
    pub duration_s: f64,
}

/// The goal and its tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalJson {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_deg: f64,
    pub tol_mm: f64,
    pub tol_deg: f64,
}

/// One cycle of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedCycle {
    pub cycle: usize,
    /// The cycle's final servo angles at full precision (what is run again).
    pub phi_deg: [f64; 2],
    /// What the primitive does (rounded, for people; not read back).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primitive: Option<PrimitiveRow>,
    /// The body's pose after the cycle (back-plate centre, heading).
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_deg: f64,
}

/// A primitive as the command line prints it (values rounded to 1e-6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrimitiveRow {
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
    pub schedule: Schedule,
    pub heading_deg: f64,
    /// Null / empty for a straight cycle.
    pub radius_mm: Option<f64>,
    pub travel_mm: f64,
    pub x_mm: f64,
    pub y_mm: f64,
    pub expansion_s: f64,
}

/// Rounds to 1e-6 (nanometres, micro-newtons) for stable, readable output; maps −0 to 0.
pub fn r6(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 { 0.0 } else { r }
}

/// Most rows a schedule file may hold.
pub const MAX_SCHEDULE_ROWS: usize = 2_000_000;

/// The servo schedule as CSV text.
pub fn schedule_csv(rows: &[crate::model::plan::ScheduleRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

impl PrimitiveRow {
    pub fn of(p: &Primitive) -> PrimitiveRow {
        PrimitiveRow {
            phi_l_deg: r6(p.phi_deg[0]),
            phi_r_deg: r6(p.phi_deg[1]),
            schedule: p.schedule,
            heading_deg: r6(p.heading_rad().to_degrees()),
            radius_mm: p.radius_mm().is_finite().then(|| r6(p.radius_mm())),
            travel_mm: r6(p.travel_mm()),
            x_mm: r6(p.motion.x_mm),
            y_mm: r6(p.motion.y_mm),
            expansion_s: r6(p.expansion_s()),
        }
    }
}

impl PlanFile {
    /// The file of a plan: its goal, obstacles, the primitives of its cycles and the poses
    /// after them.
    pub fn new(
        goal: GoalJson,
        obstacles: &[Obstacle],
        schedule: Schedule,
        omega_deg_s: f64,
        used: &[&Primitive],
        poses: &[FloorPose],
    ) -> PlanFile {
        PlanFile {
            goal,
            obstacles: obstacles.to_vec(),
            schedule,
            omega_deg_s,
            duration_s: used.iter().map(|p| 2.0 * p.expansion_s()).sum(),
            cycles: used
                .iter()
                .zip(poses)
                .enumerate()
                .map(|(i, (prim, pose))| PlannedCycle {
                    cycle: i + 1,
                    phi_deg: prim.phi_deg,
                    primitive: Some(PrimitiveRow::of(prim)),
                    x_mm: pose.x_mm,
                    y_mm: pose.y_mm,
                    heading_deg: pose.heading_rad.to_degrees(),
                })
                .collect(),
        }
    }

    /// The file's text: pretty JSON ending in a newline.
    pub fn to_text(&self) -> String {
        let text = serde_json::to_string_pretty(self).unwrap_or_else(|e| {
            // Only non-finite numbers could fail, and a plan's are finite.
            format!("{{\"error\": \"{e}\"}}")
        });
        format!("{text}\n")
    }

    /// Reads a plan file's text and checks it: every number finite, the goal's tolerances
    /// positive, the obstacles as `check_obstacles` asks, at most `MAX_PLAN_CYCLES` cycles,
    /// each servo angle within 0..=`max_phi_deg`. The message names the field and its value.
    pub fn parse(text: &str, max_phi_deg: f64) -> Result<PlanFile, String> {
        let plan: PlanFile = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let g = &plan.goal;
        for (f, v) in [
            ("goal.x_mm", g.x_mm),
            ("goal.y_mm", g.y_mm),
            ("goal.heading_deg", g.heading_deg),
        ] {
            if !v.is_finite() || v.abs() > 1e7 {
                return Err(format!(
                    "{f} = {}: expected a finite number within ±1e7",
                    fmt(v)
                ));
            }
        }
        if !(g.tol_mm > 0.0 && g.tol_mm <= 1e6) {
            return Err(format!(
                "goal.tol_mm = {}: allowed above 0 up to 1e6",
                fmt(g.tol_mm)
            ));
        }
        if !(g.tol_deg > 0.0 && g.tol_deg <= 180.0) {
            return Err(format!(
                "goal.tol_deg = {}: allowed above 0 up to 180",
                fmt(g.tol_deg)
            ));
        }
        check_obstacles(&plan.obstacles)?;
        if plan.cycles.len() > MAX_PLAN_CYCLES {
            return Err(format!(
                "cycles: {} cycles; at most {MAX_PLAN_CYCLES}",
                plan.cycles.len()
            ));
        }
        for (i, c) in plan.cycles.iter().enumerate() {
            for (k, v) in c.phi_deg.iter().enumerate() {
                if !(v.is_finite() && (0.0..=max_phi_deg).contains(v)) {
                    return Err(format!(
                        "cycle {}: phi_deg[{k}] = {}: allowed 0..={} for this design",
                        i + 1,
                        fmt(*v),
                        fmt(max_phi_deg)
                    ));
                }
            }
            for (f, v) in [
                ("x_mm", c.x_mm),
                ("y_mm", c.y_mm),
                ("heading_deg", c.heading_deg),
            ] {
                if !v.is_finite() {
                    return Err(format!(
                        "cycle {}: {f} = {}: expected a finite number",
                        i + 1,
                        fmt(v)
                    ));
                }
            }
        }
        Ok(plan)
    }

    /// Each cycle's expansion targets, degrees.
    pub fn targets(&self) -> Vec<Vec<[f64; 2]>> {
        self.cycles
            .iter()
            .map(|c| self.schedule.targets(c.phi_deg))
            .collect()
    }

    /// The poses the file expects after each cycle.
    pub fn poses(&self) -> Vec<FloorPose> {
        self.cycles
            .iter()
            .map(|c| FloorPose {
                x_mm: c.x_mm,
                y_mm: c.y_mm,
                heading_rad: c.heading_deg.to_radians(),
            })
            .collect()
    }

    /// The first cycle whose pose as crawled (`crawled`, after each cycle) is not the one the
    /// file expects (within 1e-9 mm and degrees), with what it expected and what it got.
    pub fn mismatch(&self, crawled: &[FloorPose]) -> Option<String> {
        for (i, (c, p)) in self.cycles.iter().zip(crawled).enumerate() {
            let off = (p.x_mm - c.x_mm)
                .hypot(p.y_mm - c.y_mm)
                .max((p.heading_rad.to_degrees() - c.heading_deg).abs());
            if off.is_nan() || off > 1e-9 {
                return Some(format!(
                    "cycle {} should end at ({}, {}) mm, {}°, but its cycles crawl to ({}, {}) \
                     mm, {}° with this design (a plan made for another design?)",
                    i + 1,
                    c.x_mm,
                    c.y_mm,
                    c.heading_deg,
                    p.x_mm,
                    p.y_mm,
                    p.heading_rad.to_degrees()
                ));
            }
        }
        None
    }
}

/// A number in a message: its shortest form, in exponent form where long.
fn fmt(v: f64) -> String {
    crate::model::params::fmt_num(v)
}

/// Checks obstacles: every number finite and within ±1e9, sizes above 0, at most
/// `MAX_OBSTACLES`. The message names the obstacle (1-based), its shape and the field.
pub fn check_obstacles(obstacles: &[Obstacle]) -> Result<(), String> {
    if obstacles.len() > MAX_OBSTACLES {
        return Err(format!(
            "{} obstacles; at most {MAX_OBSTACLES}",
            obstacles.len()
        ));
    }
    for (i, o) in obstacles.iter().enumerate() {
        let field = |f: &str, v: f64, positive: bool| -> Result<(), String> {
            if !v.is_finite() || (positive && v <= 0.0) || v.abs() > 1e9 {
                return Err(format!(
                    "obstacle {} ({}): {f} = {}: expected a finite number{} within ±1e9",
                    i + 1,
                    match o {
                        Obstacle::Circle { .. } => "circle",
                        Obstacle::Rect { .. } => "rect",
                    },
                    fmt(v),
                    if positive { " above 0" } else { "" }
                ));
            }
            Ok(())
        };
        match *o {
            Obstacle::Circle {
                x_mm,
                y_mm,
                radius_mm,
            } => {
                field("x_mm", x_mm, false)?;
                field("y_mm", y_mm, false)?;
                field("radius_mm", radius_mm, true)?;
            }
            Obstacle::Rect {
                x_mm,
                y_mm,
                width_mm,
                height_mm,
                angle_deg,
            } => {
                field("x_mm", x_mm, false)?;
                field("y_mm", y_mm, false)?;
                field("width_mm", width_mm, true)?;
                field("height_mm", height_mm, true)?;
                field("angle_deg", angle_deg, false)?;
            }
        }
    }
    Ok(())
}
