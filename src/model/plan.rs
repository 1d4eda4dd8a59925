//! Driving Peri (docs/model.md §14): motion primitives (one crawl cycle to final servo angles,
//! under the dynamic model), the inverse query on their table, a planner over sequences of
//! primitives around obstacles, and the servo schedule a controller plays.
//!
//! A cycle's rigid motion is [`Robot::cycle_transform`] of its expanded pose: the back feet
//! grip while the servos turn out (expansion), the front feet while they turn back
//! (contraction, taken as the expansion's exact reversal, as the paper does).

use super::robot::{FloorPose, Robot};
use super::solve1d::find_root;
use super::tower::TowerError;
use crate::scene::geometry::dims;
use rustc_hash::FxHashMap;
use std::collections::BinaryHeap;

/// How a cycle's servos reach their final angles.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// Table-1 style: four stop-and-stare steps, each a quarter of the final angles.
    Staged,
    /// Both servos straight to their final angles, then stop-and-stare.
    Direct,
}

impl Schedule {
    pub fn name(self) -> &'static str {
        match self {
            Schedule::Staged => "staged",
            Schedule::Direct => "direct",
        }
    }

    /// The stop-and-stare targets of a cycle to final angles `phi` (degrees).
    pub fn targets(self, phi: [f64; 2]) -> Vec<[f64; 2]> {
        match self {
            Schedule::Staged => (1..=4)
                .map(|k| [phi[0] * k as f64 / 4.0, phi[1] * k as f64 / 4.0])
                .collect(),
            Schedule::Direct => vec![phi],
        }
    }
}

/// One crawl cycle and what it does.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Final servo angles φL, φR, degrees.
    pub phi_deg: [f64; 2],
    pub schedule: Schedule,
    /// The stop-and-stare targets of the expansion, degrees.
    pub targets_deg: Vec<[f64; 2]>,
    /// How long each expansion step lasts until both plates are at rest, s.
    pub step_s: Vec<f64>,
    /// The front plate's frame relative to the back plate after each expansion step, the rest
    /// first.
    pub front: Vec<FloorPose>,
    /// The body's rigid motion over the cycle (the back plate's frame after it, in the frame
    /// before).
    pub motion: FloorPose,
}

impl Primitive {
    /// Heading change per cycle, rad.
    pub fn heading_rad(&self) -> f64 {
        self.motion.heading_rad
    }

    /// Distance the body travels per cycle, mm.
    pub fn travel_mm(&self) -> f64 {
        self.motion.x_mm.hypot(self.motion.y_mm)
    }

    /// Turning radius of the cycle (the arc through the back plate's centre before and after
    /// it, as the design metrics take it), mm; infinite without a turn.
    pub fn radius_mm(&self) -> f64 {
        super::robot::turning_radius_mm(self.travel_mm(), self.heading_rad())
    }

    /// What the cycle does and how, in words: "left 7.5°/cycle (φL 150.0°, φR 200.0°)",
    /// "straight (φL 200.0°, φR 200.0°)".
    pub fn label(&self) -> String {
        let h = self.heading_rad().to_degrees();
        let turn = if h.abs() < 0.05 {
            "straight".to_string()
        } else if h > 0.0 {
            format!("left {h:.1}°/cycle")
        } else {
            format!("right {:.1}°/cycle", -h)
        };
        format!(
            "{turn} (φL {:.1}°, φR {:.1}°)",
            self.phi_deg[0], self.phi_deg[1]
        )
    }

    /// The expansion's stop-and-stare targets, radians, as `Robot::trace` takes them.
    pub fn schedule_rad(&self) -> Vec<(f64, f64)> {
        self.targets_deg
            .iter()
            .map(|t| (t[0].to_radians(), t[1].to_radians()))
            .collect()
    }

    /// Duration of the expansion (the contraction takes as long), s.
    pub fn expansion_s(&self) -> f64 {
        self.step_s.iter().sum()
    }

    /// The body's plate frames (back, front) along the cycle, at the stop-and-stare poses and
    /// `between` points linearly between consecutive ones: the expansion with the back plate
    /// fixed, then the contraction (its reversal) with the front plate fixed. In the frame the
    /// cycle starts in.
    pub fn sweep(&self, between: usize) -> Vec<(FloorPose, FloorPose)> {
        let lerp = |a: &FloorPose, b: &FloorPose, t: f64| FloorPose {
            x_mm: a.x_mm + (b.x_mm - a.x_mm) * t,
            y_mm: a.y_mm + (b.y_mm - a.y_mm) * t,
            heading_rad: a.heading_rad + (b.heading_rad - a.heading_rad) * t,
        };
        let mut rel = Vec::new();
        for w in self.front.windows(2) {
            for i in 0..=between {
                rel.push(lerp(&w[0], &w[1], i as f64 / (between + 1) as f64));
            }
        }
        let expanded = *self.front.last().unwrap_or(&FloorPose::IDENTITY);
        rel.push(expanded);
        let mut out: Vec<(FloorPose, FloorPose)> =
            rel.iter().map(|f| (FloorPose::IDENTITY, *f)).collect();
        out.extend(
            rel.iter()
                .rev()
                .map(|f| (expanded.compose(&f.inverse()), expanded)),
        );
        out
    }
}

impl Robot {
    /// The primitive to final angles `phi_deg` under `schedule` (docs/model.md §14).
    pub fn primitive(
        &self,
        phi_deg: [f64; 2],
        schedule: Schedule,
    ) -> Result<Primitive, TowerError> {
        let targets = schedule.targets(phi_deg);
        let (step_s, poses) = self.expand(&targets)?;
        let frame = |p: &super::robot::RobotPose| FloorPose {
            x_mm: p.solved.centroid_mm[0],
            y_mm: p.solved.centroid_mm[1],
            heading_rad: p.heading_rad,
        };
        let front = poses.iter().map(frame).collect();
        let prev = *poses.last().expect("the rest pose at least");
        Ok(Primitive {
            phi_deg,
            schedule,
            targets_deg: targets,
            step_s,
            front,
            motion: self.cycle_transform(&prev),
        })
    }

    /// An expansion through stop-and-stare `targets` (degrees, converted to radians here, as a
    /// schedule read from a file is: the same radians): each step's duration until both plates
    /// rest, and the dynamic poses, the rest pose first, each continued from the one before.
    fn expand(
        &self,
        targets: &[[f64; 2]],
    ) -> Result<(Vec<f64>, Vec<super::robot::RobotPose>), TowerError> {
        let left: Vec<f64> = targets.iter().map(|t| t[0].to_radians()).collect();
        let right: Vec<f64> = targets.iter().map(|t| t[1].to_radians()).collect();
        let (l, r) = (self.tower_run(&left)?, self.tower_run(&right)?);
        let mut step_s = Vec::with_capacity(targets.len());
        let (mut tl, mut tr) = (0.0, 0.0);
        let mut poses = vec![self.rest_pose()];
        for (sl, sr) in l.iter().zip(&r) {
            step_s.push((sl.t_s - tl).max(sr.t_s - tr));
            (tl, tr) = (sl.t_s, sr.t_s);
            let prev = poses.last().copied();
            poses.push(self.pose(&self.tower.cells(sl), &self.tower.cells(sr), prev.as_ref()));
        }
        Ok((step_s, poses))
    }

    /// Primitives on an n × n grid of final angles over (0, max] for both servos (row-major,
    /// row = φR index), in parallel.
    pub fn primitive_table(
        &self,
        n: usize,
        schedule: Schedule,
        cancel: &(dyn Fn() -> bool + Sync),
    ) -> Result<Option<Vec<Primitive>>, TowerError> {
        use rayon::prelude::*;
        let max = self.tower.max_phi().to_degrees();
        let angles: Vec<f64> = (1..=n).map(|i| max * i as f64 / n as f64).collect();
        (0..n * n)
            .into_par_iter()
            .map(|k| {
                if cancel() {
                    return Ok(None);
                }
                self.primitive([angles[k % n], angles[k / n]], schedule)
                    .map(Some)
            })
            .collect::<Result<Option<Vec<_>>, _>>()
    }
}

/// How close a refined crossing must come to what is wanted (rad of heading, or 1/mm of
/// curvature) to count: a crossing refined onto a jump of the heading does not.
const CROSSING_TOL: f64 = 1e-9;

/// What the inverse query asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Want {
    /// A turning radius, mm (positive: either side; the sign of `left` picks it).
    Radius { mm: f64, left: bool },
    /// A heading change per cycle, rad (positive turns left).
    Heading { rad: f64 },
}

/// The cycle that does what `want` asks with the most travel: along the table's grid edges
/// the crossings of the wanted radius (or heading), each refined by evaluating the primitive
/// there (secant steps on the grid edge), the one travelling furthest returned. None when no
/// cycle of the table's range does it.
pub fn inverse(
    robot: &Robot,
    table: &[Primitive],
    n: usize,
    want: Want,
) -> Result<Option<Primitive>, TowerError> {
    // g(p) = 0 where p does what is wanted; compared in heading (or curvature) so that a
    // straight cycle (infinite radius) is no special case.
    let g = |p: &Primitive| match want {
        Want::Heading { rad } => p.heading_rad() - rad,
        Want::Radius { mm, left } => {
            let k = 1.0 / p.radius_mm();
            let signed = if p.heading_rad() >= 0.0 { k } else { -k };
            signed - if left { 1.0 / mm } else { -1.0 / mm }
        }
    };
    let mut best: Option<Primitive> = None;
    let schedule = table.first().map_or(Schedule::Staged, |p| p.schedule);
    let mut consider = |a: &Primitive, b: &Primitive| -> Result<(), TowerError> {
        let (ga, gb) = (g(a), g(b));
        if !(ga.is_finite() && gb.is_finite()) || ga.signum() == gb.signum() && ga != 0.0 {
            return Ok(());
        }
        // Illinois along the edge a → b, on the real primitive; a model error inside the edge
        // makes its point a miss.
        let at = |t: f64| {
            [
                a.phi_deg[0] + (b.phi_deg[0] - a.phi_deg[0]) * t,
                a.phi_deg[1] + (b.phi_deg[1] - a.phi_deg[1]) * t,
            ]
        };
        let t = find_root(
            |t| robot.primitive(at(t), schedule).map_or(f64::NAN, |p| g(&p)),
            0.0,
            1.0,
            ga,
            gb,
            1e-13,
        );
        let Ok(found) = robot.primitive(at(t), schedule) else {
            return Ok(());
        };
        // A jump of the heading inside the edge (a snap changing across it) is no crossing.
        if g(&found).abs() > CROSSING_TOL {
            return Ok(());
        }
        if best
            .as_ref()
            .is_none_or(|b| found.travel_mm() > b.travel_mm())
        {
            best = Some(found);
        }
        Ok(())
    };
    // Each grid edge in SUBDIVIDE pieces: the heading need not be monotone along an edge, and
    // two crossings inside one piece are missed.
    const SUBDIVIDE: usize = 8;
    let edges: Vec<(&Primitive, &Primitive)> = (0..n * n)
        .flat_map(|k| {
            let (row, col) = (k / n, k % n);
            [
                (col + 1 < n).then(|| (&table[k], &table[k + 1])),
                (row + 1 < n).then(|| (&table[k], &table[k + n])),
            ]
        })
        .flatten()
        .collect();
    // A point where the model fails (a plate that never comes to rest) is a gap in its edge.
    let pieces: Vec<Vec<Option<Primitive>>> = {
        use rayon::prelude::*;
        edges
            .par_iter()
            .map(|(a, b)| {
                let mut v = vec![Some((*a).clone())];
                for i in 1..SUBDIVIDE {
                    let t = i as f64 / SUBDIVIDE as f64;
                    let phi = [
                        a.phi_deg[0] + (b.phi_deg[0] - a.phi_deg[0]) * t,
                        a.phi_deg[1] + (b.phi_deg[1] - a.phi_deg[1]) * t,
                    ];
                    v.push(robot.primitive(phi, schedule).ok());
                }
                v.push(Some((*b).clone()));
                v
            })
            .collect()
    };
    for edge in &pieces {
        for w in edge.windows(2) {
            if let [Some(a), Some(b)] = w {
                consider(a, b)?;
            }
        }
    }
    Ok(best)
}

/// An obstacle on the floor (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    Circle {
        x_mm: f64,
        y_mm: f64,
        radius_mm: f64,
    },
    /// A rectangle centred at (x, y), `width` across and `height` along, turned by `angle_deg`
    /// anticlockwise.
    Rect {
        x_mm: f64,
        y_mm: f64,
        width_mm: f64,
        height_mm: f64,
        #[serde(default)]
        angle_deg: f64,
    },
}

type P2 = [f64; 2];

impl Obstacle {
    /// Its centre, mm.
    pub fn centre(&self) -> P2 {
        match *self {
            Obstacle::Circle { x_mm, y_mm, .. } | Obstacle::Rect { x_mm, y_mm, .. } => [x_mm, y_mm],
        }
    }

    /// The same obstacle centred at `at`.
    pub fn moved_to(&self, at: P2) -> Obstacle {
        let mut o = *self;
        match &mut o {
            Obstacle::Circle { x_mm, y_mm, .. } | Obstacle::Rect { x_mm, y_mm, .. } => {
                (*x_mm, *y_mm) = (at[0], at[1]);
            }
        }
        o
    }

    /// Its outline for drawing: the rectangle's corners, or the circle as a polygon of
    /// `segments` corners (anticlockwise).
    pub fn outline(&self, segments: usize) -> Vec<P2> {
        match (*self, self.corners()) {
            (_, Some(c)) => c.to_vec(),
            (
                Obstacle::Circle {
                    x_mm,
                    y_mm,
                    radius_mm,
                },
                None,
            ) => (0..segments.max(3))
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / segments.max(3) as f64;
                    [x_mm + radius_mm * a.cos(), y_mm + radius_mm * a.sin()]
                })
                .collect(),
            (Obstacle::Rect { .. }, None) => Vec::new(),
        }
    }

    /// Whether the point `p` is inside it (or on its edge).
    pub fn contains(&self, p: P2) -> bool {
        match (*self, self.corners()) {
            (_, Some(c)) => (0..4).all(|i| {
                let (a, b) = (c[i], c[(i + 1) % 4]);
                (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
            }),
            (
                Obstacle::Circle {
                    x_mm,
                    y_mm,
                    radius_mm,
                },
                None,
            ) => (p[0] - x_mm).hypot(p[1] - y_mm) <= radius_mm,
            (Obstacle::Rect { .. }, None) => false,
        }
    }

    /// Its outline as a convex polygon (anticlockwise) for a rectangle.
    fn corners(&self) -> Option<[P2; 4]> {
        match *self {
            Obstacle::Circle { .. } => None,
            Obstacle::Rect {
                x_mm,
                y_mm,
                width_mm,
                height_mm,
                angle_deg,
            } => {
                let (s, c) = angle_deg.to_radians().sin_cos();
                let (hw, hh) = (width_mm / 2.0, height_mm / 2.0);
                let at = |u: f64, v: f64| [x_mm + c * u - s * v, y_mm + s * u + c * v];
                Some([at(-hw, -hh), at(hw, -hh), at(hw, hh), at(-hw, hh)])
            }
        }
    }

    /// Centre and a radius enclosing it.
    fn bound(&self) -> (P2, f64) {
        match *self {
            Obstacle::Circle {
                x_mm,
                y_mm,
                radius_mm,
            } => ([x_mm, y_mm], radius_mm),
            Obstacle::Rect {
                x_mm,
                y_mm,
                width_mm,
                height_mm,
                ..
            } => ([x_mm, y_mm], 0.5 * width_mm.hypot(height_mm)),
        }
    }

    /// Whether the convex polygon `poly` comes within `clearance` of the obstacle.
    pub fn touches(&self, poly: &[P2], clearance: f64) -> bool {
        match *self {
            Obstacle::Circle {
                x_mm,
                y_mm,
                radius_mm,
            } => {
                let c = [x_mm, y_mm];
                inside(poly, c) || distance_to_outline(poly, c) <= radius_mm + clearance
            }
            Obstacle::Rect { .. } => {
                let Some(r) = self.corners() else {
                    return false;
                };
                !separated(poly, &r, clearance)
            }
        }
    }
}

fn inside(poly: &[P2], p: P2) -> bool {
    (0..poly.len()).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
    })
}

fn distance_to_outline(poly: &[P2], p: P2) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1])
        })
        .fold(f64::INFINITY, f64::min)
}

/// Separating axis test of two convex polygons (anticlockwise), one grown by `gap`.
fn separated(a: &[P2], b: &[P2], gap: f64) -> bool {
    let axes = |poly: &[P2]| -> Vec<P2> {
        (0..poly.len())
            .map(|i| {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                let (nx, ny) = (q[1] - p[1], p[0] - q[0]);
                let len = nx.hypot(ny).max(1e-300);
                [nx / len, ny / len]
            })
            .collect()
    };
    let project = |poly: &[P2], n: P2| {
        poly.iter()
            .map(|p| p[0] * n[0] + p[1] * n[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    axes(a).into_iter().chain(axes(b)).any(|n| {
        let (a0, a1) = project(a, n);
        let (b0, b1) = project(b, n);
        a1 + gap < b0 || b1 + gap < a0
    })
}

/// Convex hull (anticlockwise, monotone chain).
fn hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: P2, a: P2, b: P2| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut lower: Vec<P2> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<P2> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The robot's outline on the floor: each plate with its feet, a rectangle in its own frame,
/// and the bellows and towers between them (the convex hull of both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Half the plates' width across the robot, mm.
    pub half_width_mm: f64,
    /// Half a plate's depth along the robot with its feet, mm.
    pub half_depth_mm: f64,
}

impl Footprint {
    pub fn of(robot: &Robot) -> Footprint {
        Footprint {
            half_width_mm: robot.spacing_mm / 2.0
                + robot.tower.cell().radius_mm
                + dims::PLATE_MARGIN,
            half_depth_mm: (dims::PLATE_T / 2.0).max(dims::FOOT_HALF[1]),
        }
    }

    /// The outline with the back plate's frame at `back` and the front plate's at `front`.
    pub fn outline(&self, back: &FloorPose, front: &FloorPose) -> Vec<P2> {
        let (w, d) = (self.half_width_mm, self.half_depth_mm);
        let mut pts = Vec::with_capacity(8);
        for f in [back, front] {
            for (u, v) in [(-w, -d), (w, -d), (w, d), (-w, d)] {
                let p = f.compose(&FloorPose {
                    x_mm: u,
                    y_mm: v,
                    heading_rad: 0.0,
                });
                pts.push([p.x_mm, p.y_mm]);
            }
        }
        hull(pts)
    }
}

/// A goal pose on the floor with its tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
    pub tol_mm: f64,
    pub tol_rad: f64,
}

/// Bounds of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub max_cycles: usize,
    pub max_expansions: usize,
    /// Position cells of the lattice, mm, and heading bins, rad.
    pub cell_mm: f64,
    pub bin_rad: f64,
    /// Clearance kept from every obstacle, mm.
    pub clearance_mm: f64,
    /// Weight of the heuristic (1: the fewest cycles the lattice allows; w > 1: at most w
    /// times as many, found much faster).
    pub weight: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_cycles: 400,
            max_expansions: 400_000,
            cell_mm: 10.0,
            bin_rad: 5f64.to_radians(),
            clearance_mm: 2.0,
            weight: 1.2,
        }
    }
}

/// Why there is no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the start pose touches an obstacle")]
    StartBlocked,
    #[error("the goal pose touches an obstacle (the robot at the goal would overlap it)")]
    GoalBlocked,
    #[error(
        "blocked: every pose the primitives reach from the start ({explored} lattice poses) was \
         searched and none is at the goal; the obstacles close it off, or the goal lies outside \
         what these cycles reach"
    )]
    Blocked { explored: usize },
    #[error(
        "the goal position was reached within {tol_mm} mm, but never with the heading within \
         {tol_deg}° (closest {closest_deg:.2}° off); loosen the heading tolerance (the lattice \
         resolves {bin_deg:.2}°)"
    )]
    HeadingTooTight {
        tol_mm: f64,
        tol_deg: f64,
        closest_deg: f64,
        bin_deg: f64,
    },
    #[error(
        "out of reach: the goal is {distance_mm:.0} mm away, more than {max_cycles} cycles of at \
         most {travel_mm:.2} mm"
    )]
    OutOfReach {
        distance_mm: f64,
        max_cycles: usize,
        travel_mm: f64,
    },
    #[error("the search was stopped after {expansions} expansions (its bound); no plan found yet")]
    Budget { expansions: usize },
    #[error("cancelled")]
    Cancelled,
    #[error("no primitives to plan with")]
    NoPrimitives,
    /// The planner itself failed (a bug, caught): the message says how.
    #[error("{0}")]
    Failed(String),
}

/// A plan: which primitive each cycle uses and the pose after it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub cycles: Vec<usize>,
    pub poses: Vec<FloorPose>,
    pub expansions: usize,
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI
}

/// A primitive's sweep on the floor in the frame its cycle starts in: the outline at every
/// sampled pose, the hull of them all, and a circle around that hull.
struct Swept {
    outlines: Vec<Vec<P2>>,
    union: Vec<P2>,
    centre: P2,
    radius: f64,
}

impl Swept {
    fn of(prim: &Primitive, foot: &Footprint) -> Swept {
        let outlines: Vec<Vec<P2>> = prim
            .sweep(3)
            .iter()
            .map(|(b, f)| foot.outline(b, f))
            .collect();
        let union = hull(outlines.iter().flatten().copied().collect());
        let n = union.len().max(1) as f64;
        let centre = [
            union.iter().map(|p| p[0]).sum::<f64>() / n,
            union.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let radius = union
            .iter()
            .map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]))
            .fold(0.0, f64::max);
        Swept {
            outlines,
            union,
            centre,
            radius,
        }
    }

    /// Whether the cycle run from `pose` keeps `clearance` from every obstacle: a circle
    /// around the whole sweep first, then the hull of the sweep, then each sampled outline.
    fn clear(&self, pose: &FloorPose, obstacles: &[Obstacle], clearance: f64) -> bool {
        self.clear_turned(pose, pose.heading_rad.sin_cos(), obstacles, clearance)
    }

    /// As `clear`, with the sine and cosine of the pose's heading given.
    fn clear_turned(
        &self,
        pose: &FloorPose,
        (s, c): (f64, f64),
        obstacles: &[Obstacle],
        clearance: f64,
    ) -> bool {
        let place = |p: &P2| {
            [
                pose.x_mm + c * p[0] - s * p[1],
                pose.y_mm + s * p[0] + c * p[1],
            ]
        };
        let centre = place(&self.centre);
        let mut union: Option<Vec<P2>> = None;
        for o in obstacles {
            let (oc, or) = o.bound();
            if (oc[0] - centre[0]).hypot(oc[1] - centre[1]) > or + self.radius + clearance {
                continue;
            }
            let u = union.get_or_insert_with(|| self.union.iter().map(place).collect());
            if !o.touches(u, clearance) {
                continue;
            }
            if self
                .outlines
                .iter()
                .any(|poly| o.touches(&poly.iter().map(place).collect::<Vec<_>>(), clearance))
            {
                return false;
            }
        }
        true
    }
}

/// A* priority: the lower bound f = g + h first, then the one nearer the goal (smaller h).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Priority {
    f: f64,
    h: f64,
}

impl Eq for Priority {}

impl PartialOrd for Priority {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Priority {
    /// Reversed, for a max-heap that pops the smallest f (then the smallest h).
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.f.total_cmp(&self.f).then(other.h.total_cmp(&self.h))
    }
}

/// A* over sequences of `primitives` from `start` to `goal` on a lattice of poses (cells of
/// `limits.cell_mm`, headings in bins of `limits.bin_rad`), fewest cycles first; the pose of
/// each node is the exact composition of its cycles, so the plan's poses are what its cycles
/// do. Bounded by `limits`; `cancel` stops it.
///
/// Written here rather than with `pathfinding::astar`: a node carries the exact pose its
/// cycles reach, while the search deduplicates by lattice cell; `astar` keys nodes by value,
/// which would make either the poses inexact or the lattice unbounded.
pub fn plan(
    start: FloorPose,
    goal: &Goal,
    obstacles: &[Obstacle],
    primitives: &[Primitive],
    foot: &Footprint,
    limits: &Limits,
    cancel: &dyn Fn() -> bool,
) -> Result<Plan, PlanError> {
    if primitives.is_empty() {
        return Err(PlanError::NoPrimitives);
    }
    let swept: Vec<Swept> = primitives.iter().map(|p| Swept::of(p, foot)).collect();
    // The robot standing at rest, for the start and the goal.
    let rest = {
        let outline = foot.outline(&FloorPose::IDENTITY, &primitives[0].front[0]);
        Swept {
            union: outline.clone(),
            centre: [0.0, primitives[0].front[0].y_mm / 2.0],
            radius: outline
                .iter()
                .map(|p| p[0].hypot(p[1] - primitives[0].front[0].y_mm / 2.0))
                .fold(0.0, f64::max),
            outlines: vec![outline],
        }
    };
    let touches_at = |p: &FloorPose| !rest.clear(p, obstacles, 0.0);
    // How far any part of the robot gets from the back plate's centre within a cycle.
    let reach = swept
        .iter()
        .map(|w| w.centre[0].hypot(w.centre[1]) + w.radius)
        .fold(0.0, f64::max);
    if touches_at(&start) {
        return Err(PlanError::StartBlocked);
    }
    let goal_pose = FloorPose {
        x_mm: goal.x_mm,
        y_mm: goal.y_mm,
        heading_rad: goal.heading_rad,
    };
    if touches_at(&goal_pose) {
        return Err(PlanError::GoalBlocked);
    }
    let travel = primitives
        .iter()
        .map(Primitive::travel_mm)
        .fold(0.0, f64::max);
    let turn = primitives
        .iter()
        .map(|p| p.heading_rad().abs())
        .fold(0.0, f64::max);
    let distance = (goal.x_mm - start.x_mm).hypot(goal.y_mm - start.y_mm);
    if travel <= 0.0 || (distance - goal.tol_mm) > travel * limits.max_cycles as f64 {
        return Err(PlanError::OutOfReach {
            distance_mm: distance,
            max_cycles: limits.max_cycles,
            travel_mm: travel,
        });
    }
    // Fewest cycles: a lower bound from the distance and the turn still to make.
    let h = |p: &FloorPose| -> f64 {
        let d = ((goal.x_mm - p.x_mm).hypot(goal.y_mm - p.y_mm) - goal.tol_mm).max(0.0);
        let a = (wrap(goal.heading_rad - p.heading_rad).abs() - goal.tol_rad).max(0.0);
        let by_a = if turn > 0.0 {
            a / turn
        } else if a > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        (d / travel).max(by_a)
    };
    let key = |p: &FloorPose| {
        (
            (p.x_mm / limits.cell_mm).round() as i64,
            (p.y_mm / limits.cell_mm).round() as i64,
            (wrap(p.heading_rad) / limits.bin_rad).round() as i64,
        )
    };
    struct Node {
        pose: FloorPose,
        parent: usize,
        prim: usize,
        g: usize,
    }
    let mut nodes = vec![Node {
        pose: start,
        parent: usize::MAX,
        prim: usize::MAX,
        g: 0,
    }];
    let mut best: FxHashMap<(i64, i64, i64), usize> = FxHashMap::default();
    best.insert(key(&start), 0);
    let mut open = BinaryHeap::new();
    let h0 = h(&start);
    open.push((Priority { f: h0, h: h0 }, 0usize));
    let mut expansions = 0usize;
    let mut closest_heading = f64::INFINITY;
    while let Some((_, i)) = open.pop() {
        let (pose, g) = (nodes[i].pose, nodes[i].g);
        if best.get(&key(&pose)) != Some(&i) {
            // A shorter way to this cell was found after this entry was queued.
            continue;
        }
        let dist = (goal.x_mm - pose.x_mm).hypot(goal.y_mm - pose.y_mm);
        if dist <= goal.tol_mm {
            let off = wrap(goal.heading_rad - pose.heading_rad).abs();
            if off <= goal.tol_rad {
                let mut cycles = Vec::new();
                let mut poses = Vec::new();
                let mut at = i;
                while at != 0 {
                    cycles.push(nodes[at].prim);
                    poses.push(nodes[at].pose);
                    at = nodes[at].parent;
                }
                cycles.reverse();
                poses.reverse();
                return Ok(Plan {
                    cycles,
                    poses,
                    expansions,
                });
            }
            closest_heading = closest_heading.min(off);
        }
        if g >= limits.max_cycles {
            continue;
        }
        expansions += 1;
        if expansions > limits.max_expansions {
            return Err(PlanError::Budget {
                expansions: limits.max_expansions,
            });
        }
        if expansions.is_multiple_of(1024) && cancel() {
            return Err(PlanError::Cancelled);
        }
        let turned = pose.heading_rad.sin_cos();
        let (sn, cs) = turned;
        // The obstacles near enough to matter for any cycle from here.
        let near: Vec<Obstacle> = obstacles
            .iter()
            .filter(|o| {
                let (oc, or) = o.bound();
                (oc[0] - pose.x_mm).hypot(oc[1] - pose.y_mm) <= or + reach + limits.clearance_mm
            })
            .copied()
            .collect();
        for (k, prim) in primitives.iter().enumerate() {
            let m = &prim.motion;
            let next = FloorPose {
                x_mm: pose.x_mm + cs * m.x_mm - sn * m.y_mm,
                y_mm: pose.y_mm + sn * m.x_mm + cs * m.y_mm,
                heading_rad: pose.heading_rad + m.heading_rad,
            };
            let kk = key(&next);
            if best.get(&kk).is_some_and(|&j| nodes[j].g <= g + 1) {
                continue;
            }
            if !near.is_empty() && !swept[k].clear_turned(&pose, turned, &near, limits.clearance_mm)
            {
                continue;
            }
            nodes.push(Node {
                pose: next,
                parent: i,
                prim: k,
                g: g + 1,
            });
            let j = nodes.len() - 1;
            best.insert(kk, j);
            let hn = h(&next);
            if hn.is_finite() {
                open.push((
                    Priority {
                        f: (g + 1) as f64 + limits.weight * hn,
                        h: hn,
                    },
                    j,
                ));
            }
        }
    }
    if closest_heading.is_finite() {
        return Err(PlanError::HeadingTooTight {
            tol_mm: goal.tol_mm,
            tol_deg: goal.tol_rad.to_degrees(),
            closest_deg: closest_heading.to_degrees(),
            bin_deg: limits.bin_rad.to_degrees(),
        });
    }
    Err(PlanError::Blocked {
        explored: best.len(),
    })
}

/// The primitives a plan chooses from: of a table, the straightest cycle with the most travel
/// and, for each of `turns` heading changes per cycle evenly spread up to the largest the
/// table turns (either way), the cycle nearest to it with the most travel.
pub fn actions(table: &[Primitive], turns: usize) -> Vec<Primitive> {
    let max_turn = table
        .iter()
        .map(|p| p.heading_rad().abs())
        .fold(0.0, f64::max);
    let mut out: Vec<Primitive> = Vec::new();
    let targets: Vec<f64> = std::iter::once(0.0)
        .chain((1..=turns).flat_map(|k| {
            let a = max_turn * k as f64 / turns as f64;
            [a, -a]
        }))
        .collect();
    let width = if turns > 0 {
        max_turn / turns as f64 / 2.0
    } else {
        max_turn
    };
    for t in targets {
        let pick = table
            .iter()
            .filter(|p| (p.heading_rad() - t).abs() <= width.max(1e-3))
            .max_by(|a, b| a.travel_mm().total_cmp(&b.travel_mm()));
        if let Some(p) = pick
            && !out.iter().any(|q| q.phi_deg == p.phi_deg)
        {
            out.push(p.clone());
        }
    }
    out
}

/// A row of a servo schedule: time, servo angles, which cycle and phase.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScheduleRow {
    pub t_s: f64,
    pub cycle: usize,
    pub phase: Phase,
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Expand,
    Contract,
}

/// The servo schedule of a sequence of cycles, sampled every `dt_s` with every start and stop
/// of the servos as a row of its own: each expansion step drives both servos at `omega_deg_s`
/// towards its target and holds them until both plates rest (the step's duration from the
/// dynamic model); the contraction runs the expansion's steps back to 0 in reverse, step for
/// step as long.
pub fn servo_schedule(cycles: &[&Primitive], omega_deg_s: f64, dt_s: f64) -> Vec<ScheduleRow> {
    let mut rows = Vec::new();
    let mut t0 = 0.0;
    for (c, prim) in cycles.iter().enumerate() {
        let mut segs: Vec<([f64; 2], [f64; 2], f64, Phase)> = Vec::new();
        let mut from = [0.0, 0.0];
        for (k, to) in prim.targets_deg.iter().enumerate() {
            segs.push((from, *to, prim.step_s[k], Phase::Expand));
            from = *to;
        }
        for k in (0..prim.targets_deg.len()).rev() {
            let to = if k == 0 {
                [0.0, 0.0]
            } else {
                prim.targets_deg[k - 1]
            };
            segs.push((from, to, prim.step_s[k], Phase::Contract));
            from = to;
        }
        for (a, b, dur, phase) in segs {
            let moving = (b[0] - a[0]).abs().max((b[1] - a[1]).abs()) / omega_deg_s;
            // A servo that has arrived is at its target exactly (so that a schedule read back
            // holds the very angles its cycle was computed with).
            let at = |t: f64| {
                if t >= moving {
                    return b;
                }
                let f = |x: f64, y: f64| {
                    let d = t * omega_deg_s;
                    if d >= (y - x).abs() {
                        y
                    } else {
                        x + d * (y - x).signum()
                    }
                };
                [f(a[0], b[0]), f(a[1], b[1])]
            };
            let mut times = vec![0.0];
            let mut t = dt_s;
            while t < dur {
                times.push(t);
                t += dt_s;
            }
            times.push(moving.min(dur));
            times.sort_by(f64::total_cmp);
            times.dedup();
            for t in times {
                let phi = at(t);
                rows.push(ScheduleRow {
                    t_s: t0 + t,
                    cycle: c + 1,
                    phase,
                    phi_l_deg: phi[0],
                    phi_r_deg: phi[1],
                });
            }
            t0 += dur;
        }
    }
    rows.push(ScheduleRow {
        t_s: t0,
        cycle: cycles.len(),
        phase: Phase::Contract,
        phi_l_deg: 0.0,
        phi_r_deg: 0.0,
    });
    rows
}

/// Most cycles a schedule or a plan may have.
pub const MAX_CYCLES: usize = 10_000;
/// Most stop-and-stare steps one cycle of a schedule may have.
pub const MAX_TARGETS: usize = 64;

/// Rows [`servo_schedule`] writes for `cycles` at one row every `dt_s` (an upper bound).
pub fn schedule_rows(cycles: &[&Primitive], dt_s: f64) -> f64 {
    cycles
        .iter()
        .map(|p| 2.0 * p.expansion_s() / dt_s + 4.0 * p.targets_deg.len() as f64 + 2.0)
        .sum::<f64>()
        + 1.0
}

/// Why a servo schedule cannot be played.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("schedule row {row}: {why}")]
pub struct ScheduleError {
    pub row: usize,
    pub why: String,
}

/// The expansion targets of each cycle of a schedule: where both servos hold still (a row
/// equal to the next) and the last row of each expansion, consecutive duplicates dropped.
/// Checks that times increase, angles stay within 0..=`max_deg`, servos move no faster than
/// `omega_deg_s` (1 % slack) and every cycle ends at 0°, 0°.
pub fn schedule_targets(
    rows: &[ScheduleRow],
    max_deg: f64,
    omega_deg_s: f64,
) -> Result<Vec<Vec<[f64; 2]>>, ScheduleError> {
    let bad = |row: usize, why: String| ScheduleError { row: row + 1, why };
    // A plan of no cycles (its start already at the goal): one row at rest, cycle 0.
    if let [only] = rows
        && only.cycle == 0
        && only.phi_l_deg == 0.0
        && only.phi_r_deg == 0.0
    {
        return Ok(Vec::new());
    }
    let mut cycles: Vec<Vec<[f64; 2]>> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        for (name, v) in [("phi_l_deg", r.phi_l_deg), ("phi_r_deg", r.phi_r_deg)] {
            if !(v.is_finite() && (-1e-9..=max_deg + 1e-9).contains(&v)) {
                return Err(bad(i, format!("{name} = {v}: allowed 0..={max_deg:.6}")));
            }
        }
        if !r.t_s.is_finite() {
            return Err(bad(i, format!("t_s = {}: not a finite time", r.t_s)));
        }
        if i > 0 {
            let p = &rows[i - 1];
            let dt = r.t_s - p.t_s;
            if dt < 0.0 {
                return Err(bad(
                    i,
                    format!("t_s = {} is before the row above ({})", r.t_s, p.t_s),
                ));
            }
            let dphi = (r.phi_l_deg - p.phi_l_deg)
                .abs()
                .max((r.phi_r_deg - p.phi_r_deg).abs());
            if dphi > omega_deg_s * dt * 1.01 + 1e-9 {
                return Err(bad(
                    i,
                    format!(
                        "the servos move {dphi:.6}° in {dt:.6} s, faster than the design's {omega_deg_s}°/s"
                    ),
                ));
            }
            if r.cycle < p.cycle || r.cycle > p.cycle + 1 {
                return Err(bad(
                    i,
                    format!("cycle = {}: cycles are numbered 1, 2, … in order", r.cycle),
                ));
            }
            if r.cycle == p.cycle + 1 && (p.phi_l_deg.abs() > 1e-9 || p.phi_r_deg.abs() > 1e-9) {
                return Err(bad(
                    i,
                    format!(
                        "cycle {} starts before cycle {} has contracted to 0°, 0°",
                        r.cycle, p.cycle
                    ),
                ));
            }
        } else if r.cycle != 1 {
            return Err(bad(i, format!("cycle = {}: the first cycle is 1", r.cycle)));
        }
        if cycles.len() < r.cycle {
            if r.cycle > MAX_CYCLES {
                return Err(bad(
                    i,
                    format!("cycle = {}: at most {MAX_CYCLES} cycles", r.cycle),
                ));
            }
            cycles.push(Vec::new());
        }
        if r.phase != Phase::Expand {
            continue;
        }
        let hold = rows.get(i + 1).is_none_or(|n| {
            n.phase != Phase::Expand || (n.phi_l_deg == r.phi_l_deg && n.phi_r_deg == r.phi_r_deg)
        });
        let here = [r.phi_l_deg.max(0.0), r.phi_r_deg.max(0.0)];
        let list = cycles.last_mut().expect("pushed above");
        if hold && here != [0.0, 0.0] && list.last() != Some(&here) {
            if list.len() >= MAX_TARGETS {
                return Err(bad(
                    i,
                    format!(
                        "cycle {} holds its servos still more than {MAX_TARGETS} times in its \
                         expansion (each hold is a stop-and-stare step)",
                        r.cycle
                    ),
                ));
            }
            list.push(here);
        }
    }
    if let Some(last) = rows.last()
        && (last.phi_l_deg.abs() > 1e-9 || last.phi_r_deg.abs() > 1e-9)
    {
        return Err(bad(
            rows.len() - 1,
            "the schedule ends before its last cycle has contracted to 0°, 0°".into(),
        ));
    }
    if rows.is_empty() {
        return Err(bad(0, "the schedule has no rows".into()));
    }
    Ok(cycles)
}

impl Robot {
    /// The body's pose after each cycle of a schedule's expansion targets (degrees), from the
    /// identity: each cycle's rigid motion under the dynamic model.
    pub fn crawl_targets(&self, cycles: &[Vec<[f64; 2]>]) -> Result<Vec<FloorPose>, TowerError> {
        let mut pose = FloorPose::IDENTITY;
        let mut out = Vec::with_capacity(cycles.len());
        for targets in cycles {
            let motion = if targets.is_empty() {
                FloorPose::IDENTITY
            } else {
                let (_, poses) = self.expand(targets)?;
                self.cycle_transform(poses.last().expect("the rest pose at least"))
            };
            pose = pose.compose(&motion);
            out.push(pose);
        }
        Ok(out)
    }
}

/// A primitive as built: what its cycle does over samples of the design's own tolerances
/// (docs/model.md §13), the same samples for every primitive (common random numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveAsBuilt {
    pub samples: usize,
    /// Samples that cannot make the cycle: a servo range that ends short of its angles, or a
    /// run the model gave up.
    pub failed: usize,
    /// Heading change per cycle, degrees, and travel per cycle, mm, of the others.
    pub heading_deg: super::robust::Stats,
    pub travel_mm: super::robust::Stats,
}

/// The primitive to `phi_deg` under `schedule` of `n` samples of `params` as built (seed
/// `seed`), in parallel.
pub fn primitive_as_built(
    params: &super::params::Params,
    phi_deg: [f64; 2],
    schedule: Schedule,
    n: usize,
    seed: u32,
) -> Result<PrimitiveAsBuilt, super::params::ParamError> {
    use rayon::prelude::*;
    super::robust::check_samples(n)?;
    let designs = super::tolerance::samples(params, &params.tolerance, n, seed)?;
    let done: Vec<Option<(f64, f64)>> = designs
        .par_iter()
        .map(|q| {
            let r = Robot::new(q);
            let max = r.tower.max_phi().to_degrees();
            if phi_deg.iter().any(|&a| a > max) {
                return None;
            }
            r.primitive(phi_deg, schedule)
                .ok()
                .map(|p| (p.heading_rad().to_degrees(), p.travel_mm()))
        })
        .collect();
    let ok: Vec<(f64, f64)> = done.iter().flatten().copied().collect();
    let (h, t): (Vec<f64>, Vec<f64>) = ok.iter().copied().unzip();
    Ok(PrimitiveAsBuilt {
        samples: n,
        failed: n - ok.len(),
        heading_deg: super::robust::Stats::of(&h),
        travel_mm: super::robust::Stats::of(&t),
    })
}
