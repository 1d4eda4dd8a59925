//! The drive tab of the plot panel: a top view of the floor where a click sets the goal (a
//! drag sets its heading) and obstacles are added, dragged and deleted; "Plan" asks the
//! simulation thread for the fewest cycles there, drawn with a ghost of the body at each
//! cycle; the drive buttons and arrow keys add one cycle at a time (forward, left, right, by a
//! turn amount) and Peri crawls it at once in the 3D view; Backspace takes the last one back.
//! The plan and its servo schedule are saved from here, and a plan file opened.

use super::command::Command;
use super::numfield::{Typed, number_box};
use super::playback::Showing;
use super::state::{Refused, ViewState};
use crate::model::plan::{Goal, Obstacle, Schedule};
use crate::model::robot::{FloorPose, Robot};
use crate::sim::drive::{Actions, DRIVE_GRID, DRIVE_TURNS, DriveRequest, DriveSnapshot, PlanQuery};
use egui::{Color32, Pos2, Rect, Stroke, Ui, pos2, vec2};
use std::collections::BTreeMap;
use std::sync::Arc;

/// What a press in the top view does where it finds no obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// Sets the goal (a drag sets its heading).
    Goal,
    /// Adds a circle.
    Circle,
    /// Adds a rectangle.
    Rect,
}

/// Which route the 3D view crawls: the cycles driven by hand, or the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteKind {
    Driven,
    Planned,
    /// The cycles of a plan file opened.
    Loaded,
}

/// A goal as the tab edits it (degrees for people; the planner's `Goal` in radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalForm {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_deg: f64,
}

/// The top view's mapping from the floor (mm, +Y up) to the screen, as last drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopFrame {
    pub rect: Rect,
    /// The floor point at the rectangle's centre, mm.
    pub centre: [f64; 2],
    /// Points per mm.
    pub scale: f64,
}

impl TopFrame {
    /// Where the floor point `p` (mm) is on screen.
    pub fn to_screen(&self, p: [f64; 2]) -> Pos2 {
        let c = self.rect.center();
        pos2(
            c.x + ((p[0] - self.centre[0]) * self.scale) as f32,
            c.y - ((p[1] - self.centre[1]) * self.scale) as f32,
        )
    }

    /// The floor point (mm) under the screen position `s`.
    pub fn to_floor(&self, s: Pos2) -> [f64; 2] {
        let c = self.rect.center();
        [
            self.centre[0] + (s.x - c.x) as f64 / self.scale,
            self.centre[1] - (s.y - c.y) as f64 / self.scale,
        ]
    }
}

/// A press being dragged in the top view.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Drag {
    /// The goal was just set; the drag turns its heading.
    Goal,
    /// An obstacle is moved; `offset` from the pointer to its centre.
    Obstacle { index: usize, offset: [f64; 2] },
}

/// The drive tab's state.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveState {
    /// The plot panel shows the drive tab (instead of a figure).
    pub(crate) shown: bool,
    pub(crate) schedule: Schedule,
    /// The turn amount of the left and right keys, 1..=`DRIVE_TURNS`.
    pub(crate) turn: usize,
    pub(crate) tool: Tool,
    pub(crate) goal: Option<GoalForm>,
    pub(crate) tol_mm: f64,
    pub(crate) tol_deg: f64,
    pub(crate) max_cycles: usize,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) selected: Option<usize>,
    /// The cycles driven by hand: each a turn (0 straight, k > 0 left, k < 0 right).
    pub(crate) driven: Vec<i32>,
    pub(crate) route: RouteKind,
    /// The plan file opened last.
    pub(crate) loaded: Option<crate::io::plan::PlanFile>,
    /// The plan asked of the simulation thread (the goal and obstacles when "Plan" was
    /// pressed).
    pub(crate) query: Option<PlanQuery>,
    /// The plan file for save / open, and the schedule file and its rate.
    pub(crate) plan_file: String,
    pub(crate) schedule_file: String,
    pub(crate) rate_hz: f64,
    /// Values typed and refused (key: the field's name).
    pub(crate) refused: BTreeMap<String, Refused>,
    /// The top view as last drawn.
    pub(crate) frame: Option<TopFrame>,
    /// Where the drive tab's button and the Plan button were last drawn (for tests driving
    /// the page by its pixels).
    pub(crate) tab_rect: Option<Rect>,
    pub(crate) plan_rect: Option<Rect>,
    /// Where the top view looks while something is dragged (the view holds still).
    held: Option<([f64; 2], f64)>,
    drag: Option<Drag>,
}

impl Default for DriveState {
    fn default() -> Self {
        DriveState {
            shown: false,
            schedule: Schedule::Staged,
            turn: DRIVE_TURNS,
            tool: Tool::Goal,
            goal: None,
            tol_mm: 10.0,
            tol_deg: 10.0,
            max_cycles: 400,
            obstacles: Vec::new(),
            selected: None,
            driven: Vec::new(),
            route: RouteKind::Driven,
            loaded: None,
            query: None,
            plan_file: "peri-plan.json".into(),
            schedule_file: "peri-schedule.csv".into(),
            rate_hz: 100.0,
            refused: BTreeMap::new(),
            frame: None,
            tab_rect: None,
            plan_rect: None,
            held: None,
            drag: None,
        }
    }
}

/// The new circle's radius and the new rectangle's size, mm.
const NEW_CIRCLE_MM: f64 = 25.0;
const NEW_RECT_MM: (f64, f64) = (80.0, 20.0);

impl DriveState {
    pub fn shown(&self) -> bool {
        self.shown
    }

    /// Shows the drive tab in the plot panel (or the figures again).
    pub fn show(&mut self, on: bool) {
        self.shown = on;
    }

    pub fn goal(&self) -> Option<GoalForm> {
        self.goal
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The cycles driven by hand (0 straight, k > 0 left, k < 0 right).
    pub fn driven(&self) -> &[i32] {
        &self.driven
    }

    pub fn route_kind(&self) -> RouteKind {
        self.route
    }

    /// The top view as last drawn.
    pub fn frame(&self) -> Option<TopFrame> {
        self.frame
    }

    /// What the simulation thread is asked for: while the tab or a route is shown.
    pub fn request(&self, showing_route: bool) -> Option<DriveRequest> {
        (self.shown || showing_route).then(|| DriveRequest {
            schedule: self.schedule,
            grid: DRIVE_GRID,
            turns: DRIVE_TURNS,
            plan: self.query.clone(),
        })
    }

    /// The planner's goal of the form.
    fn planner_goal(&self) -> Option<Goal> {
        self.goal.map(|g| Goal {
            x_mm: g.x_mm,
            y_mm: g.y_mm,
            heading_rad: g.heading_deg.to_radians(),
            tol_mm: self.tol_mm,
            tol_rad: self.tol_deg.to_radians(),
        })
    }

    /// The cycles of the route shown, as indices into `actions.prims`: the plan (if it is of
    /// these actions and was found) or the cycles driven.
    pub fn order(&self, drive: &DriveSnapshot) -> Option<(Arc<Actions>, Vec<usize>)> {
        let actions = drive.actions.as_ref().ok()?;
        let order = match self.route {
            RouteKind::Planned => drive
                .plan
                .as_ref()
                .and_then(|p| p.plan.as_ref().ok())
                .map(|p| p.cycles.clone())?,
            RouteKind::Driven => self
                .driven
                .iter()
                .filter_map(|&t| actions.pick(t))
                .collect(),
            RouteKind::Loaded => loaded_order(self.loaded.as_ref()?, actions).ok()?,
        };
        Some((Arc::clone(actions), order))
    }

    /// The route's duration, s, as its crawl plays it (each cycle's expansion and its
    /// reversal).
    pub fn duration_s(&self, drive: Option<&DriveSnapshot>) -> f64 {
        drive
            .and_then(|s| self.order(s))
            .map_or(0.0, |(a, order)| route_crawl(&a, &order).duration_s())
    }
}

/// The cycles of a plan file as indices into `actions.prims`, or why they are not this
/// design's primitives.
pub fn loaded_order(
    file: &crate::io::plan::PlanFile,
    actions: &Actions,
) -> Result<Vec<usize>, String> {
    if file.schedule != actions.schedule {
        return Err(format!(
            "the plan's cycles are {}; the drive computes {} cycles",
            file.schedule.name(),
            actions.schedule.name()
        ));
    }
    file.cycles
        .iter()
        .enumerate()
        .map(|(i, c)| {
            actions
                .prims
                .iter()
                .position(|p| p.phi_deg == c.phi_deg)
                .ok_or_else(|| {
                    format!(
                        "cycle {} (φL {}°, φR {}°) is not one of this design's primitives ({} × {} table, {} turns each way, as `peri plan` makes them by default): the plan was made with another design, grid or turns",
                        i + 1,
                        c.phi_deg[0],
                        c.phi_deg[1],
                        actions.grid,
                        actions.grid,
                        actions.turns
                    )
                })
        })
        .collect()
}

/// The crawl of a route of `actions`.
pub fn route_crawl<'a>(actions: &'a Actions, order: &[usize]) -> crate::scene::anim::Crawl<'a> {
    let legs = actions
        .prims
        .iter()
        .zip(&actions.rows)
        .map(|(p, rows)| crate::scene::anim::Leg {
            rows: rows.as_slice().into(),
            steps: p.targets_deg.len(),
            label: Some(p.label().into()),
            exact: Some(crate::scene::anim::Exact::of(p)),
        })
        .collect();
    crate::scene::anim::Crawl::route(&actions.robot, legs, order)
}

/// The drive tab: the top view on the left, its controls beside it.
pub fn ui(
    ui: &mut Ui,
    d: &mut DriveState,
    view: &mut ViewState,
    drive: Option<&DriveSnapshot>,
    planning: bool,
    live: Option<[f64; 2]>,
    out: &mut Vec<Command>,
) {
    let size = vec2(ui.available_width(), ui.available_height().max(220.0));
    let (full, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let controls_w = (full.width() * 0.45).clamp(120.0, 380.0);
    let top = Rect::from_min_max(full.min, pos2(full.max.x - controls_w - 8.0, full.max.y));
    let side = Rect::from_min_max(pos2(top.max.x + 8.0, full.min.y), full.max);
    top_view(ui, d, drive, live, top);
    let mut child = ui.new_child(egui::UiBuilder::new().max_rect(side));
    egui::ScrollArea::vertical()
        .id_salt("drive controls")
        .auto_shrink([false, false])
        .show(&mut child, |ui| {
            controls(ui, d, view, drive, planning, out);
        });
}

/// The robot's outline at rest with its back plate at `back`.
fn rest_outline(actions: &Actions, back: &FloorPose) -> Vec<[f64; 2]> {
    let front = actions
        .prims
        .first()
        .map_or(FloorPose::IDENTITY, |p| p.front[0]);
    actions.foot.outline(back, &back.compose(&front))
}

fn top_view(
    ui: &mut Ui,
    d: &mut DriveState,
    drive: Option<&DriveSnapshot>,
    live: Option<[f64; 2]>,
    rect: Rect,
) {
    let actions = drive.and_then(|s| s.actions.as_ref().ok()).cloned();
    let route = drive.and_then(|s| d.order(s));
    // The poses after each cycle of the route, from the origin.
    let poses: Vec<FloorPose> = match &route {
        Some((a, order)) => std::iter::once(FloorPose::IDENTITY)
            .chain(order.iter().scan(FloorPose::IDENTITY, |p, &k| {
                *p = p.compose(&a.prims[k].motion);
                Some(*p)
            }))
            .collect(),
        None => vec![FloorPose::IDENTITY],
    };
    // What to frame: the start, the goal, the obstacles and the route.
    // The view holds still while the pointer is over it (a click lands where it was aimed)
    // and frames everything again when it leaves.
    let hovered = ui
        .input(|i| i.pointer.hover_pos())
        .is_some_and(|p| rect.contains(p));
    let kept = d
        .frame
        .filter(|f| hovered && f.rect == rect)
        .map(|f| (f.centre, f.scale));
    // Or while everything still fits in it: the view only moves to show what left it.
    let fits = |f: &TopFrame| {
        let inside = |p: [f64; 2], r: f64| {
            let s = f.to_screen(p);
            let r = (r * f.scale) as f32;
            f.rect.shrink(2.0).contains(s - vec2(r, r))
                && f.rect.shrink(2.0).contains(s + vec2(r, r))
        };
        poses.iter().all(|p| inside([p.x_mm, p.y_mm], 60.0))
            && d.goal.is_none_or(|g| inside([g.x_mm, g.y_mm], 20.0))
            && d.obstacles
                .iter()
                .all(|o| o.outline(16).iter().all(|&p| inside(p, 0.0)))
    };
    let still = d
        .frame
        .filter(|f| f.rect == rect && fits(f))
        .map(|f| (f.centre, f.scale));
    let (centre, scale) = match d.held.or(kept).or(still) {
        Some(h) => h,
        None => {
            let mut lo = [-100.0f64, -60.0];
            let mut hi = [100.0f64, 160.0];
            let mut add = |p: [f64; 2], r: f64| {
                lo = [lo[0].min(p[0] - r), lo[1].min(p[1] - r)];
                hi = [hi[0].max(p[0] + r), hi[1].max(p[1] + r)];
            };
            for p in &poses {
                add([p.x_mm, p.y_mm], 80.0);
            }
            if let Some(g) = d.goal {
                add([g.x_mm, g.y_mm], 60.0);
            }
            for o in &d.obstacles {
                for p in o.outline(16) {
                    add(p, 10.0);
                }
            }
            let span = [(hi[0] - lo[0]).max(1.0), (hi[1] - lo[1]).max(1.0)];
            let scale = (rect.width() as f64 / span[0])
                .min(rect.height() as f64 / span[1])
                .max(1e-6);
            ([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0], scale)
        }
    };
    let f = TopFrame {
        rect,
        centre,
        scale,
    };
    d.frame = Some(f);
    if !(rect.width() > 1.0 && rect.height() > 1.0) {
        return;
    }
    let response = ui.interact(
        rect,
        egui::Id::unique("drive top view"),
        egui::Sense::click_and_drag(),
    );
    interact(ui, d, &response, &f);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(250));
    // A 100 mm grid.
    let (a, b) = (f.to_floor(rect.left_bottom()), f.to_floor(rect.right_top()));
    // Lines at least 12 points apart: 100 mm, or the power of ten that keeps them apart.
    let grid = 10f64.powf((12.0 / scale).log10().ceil()).max(100.0);
    let mut x = (a[0] / grid).floor() * grid;
    while x <= b[0] {
        let (p, q) = (f.to_screen([x, a[1]]), f.to_screen([x, b[1]]));
        painter.line_segment([p, q], Stroke::new(1.0, Color32::from_gray(228)));
        x += grid;
    }
    let mut y = (a[1] / grid).floor() * grid;
    while y <= b[1] {
        let (p, q) = (f.to_screen([a[0], y]), f.to_screen([b[0], y]));
        painter.line_segment([p, q], Stroke::new(1.0, Color32::from_gray(228)));
        y += grid;
    }
    painter.text(
        rect.left_bottom() + vec2(4.0, -4.0),
        egui::Align2::LEFT_BOTTOM,
        format!("grid {grid:.0} mm"),
        egui::FontId::proportional(11.0),
        Color32::GRAY,
    );
    let poly = |pts: &[[f64; 2]]| pts.iter().map(|p| f.to_screen(*p)).collect::<Vec<_>>();
    for (i, o) in d.obstacles.iter().enumerate() {
        let stroke = if d.selected == Some(i) {
            Stroke::new(2.0, Color32::from_rgb(200, 90, 0))
        } else {
            Stroke::new(1.0, Color32::from_gray(80))
        };
        painter.add(egui::Shape::convex_polygon(
            poly(&o.outline(32)),
            Color32::from_gray(170),
            stroke,
        ));
    }
    if let Some(g) = d.goal {
        let c = f.to_screen([g.x_mm, g.y_mm]);
        let r = (d.tol_mm * scale) as f32;
        let green = Color32::from_rgb(20, 140, 60);
        painter.circle_stroke(c, r.max(3.0), Stroke::new(1.5, green));
        let h = g.heading_deg.to_radians();
        let tip = f.to_screen([g.x_mm - 40.0 * h.sin(), g.y_mm + 40.0 * h.cos()]);
        painter.arrow(c, tip - c, Stroke::new(2.0, green));
        painter.text(
            c + vec2(6.0, 6.0),
            egui::Align2::LEFT_TOP,
            "goal",
            egui::FontId::proportional(12.0),
            green,
        );
    }
    if let Some(a) = &actions {
        // A ghost of the body at rest after each cycle, and the path of its back plate.
        let blue = Color32::from_rgba_unmultiplied(40, 90, 200, 110);
        // At most about 400 ghosts, however long the route (the last always).
        let every = (poses.len() / 400).max(1);
        let ghosts = poses
            .iter()
            .step_by(every)
            .chain(poses.last().filter(|_| every > 1));
        for p in ghosts {
            painter.add(egui::Shape::closed_line(
                poly(&rest_outline(a, p)),
                Stroke::new(1.0, blue),
            ));
        }
        painter.text(
            f.to_screen([0.0, 0.0]),
            egui::Align2::CENTER_CENTER,
            "start, facing +Y",
            egui::FontId::proportional(11.0),
            Color32::from_gray(90),
        );
        let path: Vec<Pos2> = poses
            .iter()
            .map(|p| f.to_screen([p.x_mm, p.y_mm]))
            .collect();
        painter.add(egui::Shape::line(
            path,
            Stroke::new(2.0, Color32::from_rgb(40, 90, 200)),
        ));
    }
    if let Some(p) = live {
        painter.circle_filled(f.to_screen(p), 4.0, Color32::from_rgb(200, 40, 40));
    }
}

/// Forgets what was typed and refused into the selected obstacle's boxes (another one is
/// selected, or none).
fn clear_obstacle_refusals(d: &mut DriveState) {
    for k in ["radius", "width", "height", "angle"] {
        d.refused.remove(k);
    }
}

/// Press, drag and right-click in the top view.
fn interact(ui: &Ui, d: &mut DriveState, r: &egui::Response, f: &TopFrame) {
    let pointer = r.interact_pointer_pos().or(r.hover_pos());
    let hit = |d: &DriveState, p: [f64; 2]| {
        d.obstacles.iter().rposition(|o| {
            o.contains(p) || {
                // Thin shapes are picked within 4 points of their centre too.
                let c = o.centre();
                (c[0] - p[0]).hypot(c[1] - p[1]) * f.scale <= 4.0
            }
        })
    };
    if r.secondary_clicked()
        && let Some(s) = pointer
        && let Some(i) = hit(d, f.to_floor(s))
    {
        d.obstacles.remove(i);
        d.selected = None;
        d.drag = None;
        clear_obstacle_refusals(d);
        return;
    }
    let pressed = r.drag_started_by(egui::PointerButton::Primary)
        || (r.clicked_by(egui::PointerButton::Primary) && d.drag.is_none());
    if pressed && let Some(s) = pointer {
        let p = f.to_floor(s);
        d.held = Some((f.centre, f.scale));
        if let Some(i) = hit(d, p) {
            let c = d.obstacles[i].centre();
            if d.selected != Some(i) {
                clear_obstacle_refusals(d);
            }
            d.selected = Some(i);
            d.drag = Some(Drag::Obstacle {
                index: i,
                offset: [c[0] - p[0], c[1] - p[1]],
            });
        } else {
            match d.tool {
                Tool::Goal => {
                    for k in ["goal x", "goal y", "goal heading"] {
                        d.refused.remove(k);
                    }
                    let heading_deg = d.goal.map_or(0.0, |g| g.heading_deg);
                    d.goal = Some(GoalForm {
                        x_mm: p[0],
                        y_mm: p[1],
                        heading_deg,
                    });
                    d.drag = Some(Drag::Goal);
                }
                Tool::Circle => {
                    d.obstacles.push(Obstacle::Circle {
                        x_mm: p[0],
                        y_mm: p[1],
                        radius_mm: NEW_CIRCLE_MM,
                    });
                    d.selected = Some(d.obstacles.len() - 1);
                    d.drag = None;
                    clear_obstacle_refusals(d);
                }
                Tool::Rect => {
                    d.obstacles.push(Obstacle::Rect {
                        x_mm: p[0],
                        y_mm: p[1],
                        width_mm: NEW_RECT_MM.0,
                        height_mm: NEW_RECT_MM.1,
                        angle_deg: 0.0,
                    });
                    d.selected = Some(d.obstacles.len() - 1);
                    d.drag = None;
                    clear_obstacle_refusals(d);
                }
            }
        }
    }
    if r.dragged_by(egui::PointerButton::Primary)
        && let Some(s) = pointer
    {
        let p = f.to_floor(s);
        match d.drag {
            Some(Drag::Goal) => {
                if let Some(g) = &mut d.goal {
                    let (dx, dy) = (p[0] - g.x_mm, p[1] - g.y_mm);
                    if dx.hypot(dy) * f.scale > 6.0 {
                        // Anticlockwise from +Y, as the planner takes it.
                        g.heading_deg = (-dx).atan2(dy).to_degrees();
                    }
                }
            }
            Some(Drag::Obstacle { index, offset }) => {
                if let Some(o) = d.obstacles.get_mut(index) {
                    *o = o.moved_to([p[0] + offset[0], p[1] + offset[1]]);
                }
            }
            None => {}
        }
    }
    let down = ui.input(|i| i.pointer.primary_down());
    if !down && (r.drag_stopped() || r.clicked() || d.drag.is_some()) {
        d.drag = None;
        d.held = None;
    }
}

/// A check of a typed value: finite and within ±`limit` (`shown` as the message writes it).
fn within(limit: f64, shown: &'static str) -> impl Fn(f64) -> Result<(), String> + Copy {
    move |v| {
        if v.is_finite() && v.abs() <= limit {
            Ok(())
        } else {
            Err(format!("{v}: allowed within ±{shown}"))
        }
    }
}

/// A check of a typed value: above 0 and at most `most` (`shown` as the message writes it).
fn above_zero_up_to(most: f64, shown: &'static str) -> impl Fn(f64) -> Result<(), String> + Copy {
    move |v| {
        if v > 0.0 && v <= most {
            Ok(())
        } else {
            Err(format!("{v}: allowed above 0 up to {shown}"))
        }
    }
}

/// A number typed into the tab's box `key`: applied whole if it parses and `ok` takes it, else
/// refused as typed with why (shown under the box).
fn number(
    ui: &mut Ui,
    d_refused: &mut BTreeMap<String, Refused>,
    key: &str,
    label: &str,
    value: &mut f64,
    ok: impl Fn(f64) -> Result<(), String>,
) {
    ui.horizontal(|ui| {
        let l = ui.label(label).id;
        let shown = d_refused.get(key).map_or_else(
            || super::numfield::format_value(*value),
            |r| r.typed.clone(),
        );
        let (b, typed) = number_box(ui, egui::Id::unique(("drive", key)), &shown, 64.0);
        b.labelled_by(l);
        match typed {
            Some(Typed::Value(v)) => match ok(v) {
                Ok(()) => {
                    *value = v;
                    d_refused.remove(key);
                }
                Err(why) => {
                    d_refused.insert(
                        key.into(),
                        Refused::new(super::numfield::format_value(v), format!("{label} = {why}")),
                    );
                }
            },
            Some(Typed::Refused { text, why }) => {
                d_refused.insert(key.into(), Refused::new(text, format!("{label} = {why}")));
            }
            None => {}
        }
    });
    if let Some(r) = d_refused.get(key) {
        ui.colored_label(ui.visuals().error_fg_color, &r.why);
    }
}

fn controls(
    ui: &mut Ui,
    d: &mut DriveState,
    view: &mut ViewState,
    drive: Option<&DriveSnapshot>,
    planning: bool,
    out: &mut Vec<Command>,
) {
    ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Wrap);
    ui.horizontal_wrapped(|ui| {
        ui.label("click sets:");
        ui.selectable_value(&mut d.tool, Tool::Goal, "goal")
            .on_hover_text("click the floor to set the goal, drag to turn its heading");
        ui.selectable_value(&mut d.tool, Tool::Circle, "circle")
            .on_hover_text("click the floor to add a circle (drag an obstacle to move it)");
        ui.selectable_value(&mut d.tool, Tool::Rect, "rectangle")
            .on_hover_text("click the floor to add a rectangle (right-click one to delete it)");
    });
    // Plan.
    ui.horizontal_wrapped(|ui| {
        let goal = d.planner_goal();
        let plan = ui
            .add_enabled(goal.is_some(), egui::Button::new("Plan"))
            .on_hover_text("the fewest cycles to the goal around the obstacles")
            .on_disabled_hover_text("click the top view to set a goal first");
        d.plan_rect = Some(plan.rect);
        if plan.clicked()
            && let Some(goal) = goal
        {
            d.query = Some(PlanQuery {
                goal,
                obstacles: d.obstacles.clone(),
                max_cycles: d.max_cycles,
            });
            d.route = RouteKind::Planned;
            view.playback.showing = Showing::Route;
            view.playback.playing = false;
            view.playback.t_s = 0.0;
        }
        if planning {
            ui.spinner();
            ui.label("planning…");
        }
    });
    let outcome = drive.and_then(|s| s.plan.as_ref());
    if let Some(o) = outcome {
        let stale = d
            .query
            .as_ref()
            .is_some_and(|q| Some(q.goal) != d.planner_goal() || q.obstacles != d.obstacles);
        match &o.plan {
            Ok(p) => {
                let duration: f64 = drive
                    .and_then(|s| s.actions.as_ref().ok())
                    .map_or(0.0, |a| {
                        p.cycles
                            .iter()
                            .map(|&k| 2.0 * a.prims[k].expansion_s())
                            .sum()
                    });
                ui.label(format!(
                    "planned: {} cycles, {duration:.1} s of crawling ({} expansions, {:.0} ms)",
                    p.cycles.len(),
                    p.expansions,
                    o.compute_s * 1e3
                ));
            }
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("no plan: {e}"));
            }
        }
        if stale {
            ui.label("(of the goal and obstacles as they were: Plan again)");
        }
    }
    ui.horizontal_wrapped(|ui| {
        let has_plan = outcome.is_some_and(|o| o.plan.is_ok());
        if ui
            .add_enabled(has_plan, egui::Button::new("play plan"))
            .clicked()
        {
            d.route = RouteKind::Planned;
            view.playback.showing = Showing::Route;
            view.playback.t_s = 0.0;
            view.playback.playing = true;
        }
        if ui
            .add_enabled(!d.driven.is_empty(), egui::Button::new("play drive"))
            .clicked()
        {
            d.route = RouteKind::Driven;
            view.playback.showing = Showing::Route;
            view.playback.t_s = 0.0;
            view.playback.playing = true;
        }
    });
    ui.separator();
    // Drive.
    ui.horizontal_wrapped(|ui| {
        ui.label("drive:");
        let n = d.turn as i32;
        if ui
            .button("left")
            .on_hover_text("left arrow key: a cycle turning left")
            .clicked()
        {
            out.push(Command::Drive(n));
        }
        if ui
            .button("forward")
            .on_hover_text("up arrow key: the straightest cycle")
            .clicked()
        {
            out.push(Command::Drive(0));
        }
        if ui
            .button("right")
            .on_hover_text("right arrow key: a cycle turning right")
            .clicked()
        {
            out.push(Command::Drive(-n));
        }
        if ui
            .add_enabled(!d.driven.is_empty(), egui::Button::new("undo cycle"))
            .on_hover_text("Backspace: take back the last cycle")
            .clicked()
        {
            out.push(Command::UndoDrive);
        }
        if ui
            .add_enabled(!d.driven.is_empty(), egui::Button::new("clear"))
            .clicked()
        {
            d.driven.clear();
            view.playback.t_s = 0.0;
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("turn amount:");
        for k in 1..=DRIVE_TURNS {
            ui.selectable_value(&mut d.turn, k, format!("{k}/{DRIVE_TURNS}"));
        }
    });
    if let Some((a, order)) = drive.and_then(|s| d.order(s)) {
        let end = order
            .iter()
            .fold(FloorPose::IDENTITY, |p, &k| p.compose(&a.prims[k].motion));
        ui.label(format!(
            "{} cycles {}: body at ({:.1}, {:.1}) mm, heading {:.1}°",
            order.len(),
            match d.route {
                RouteKind::Driven => "driven",
                RouteKind::Planned => "planned",
                RouteKind::Loaded => "of the plan file",
            },
            end.x_mm,
            end.y_mm,
            end.heading_rad.to_degrees()
        ));
    }
    if d.route == RouteKind::Loaded
        && let (Some(file), Some(Ok(a))) = (&d.loaded, drive.map(|s| &s.actions))
    {
        match loaded_order(file, a) {
            Err(why) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("plan file: {why}"));
            }
            Ok(order) => {
                let poses: Vec<FloorPose> = order
                    .iter()
                    .scan(FloorPose::IDENTITY, |p, &k| {
                        *p = p.compose(&a.prims[k].motion);
                        Some(*p)
                    })
                    .collect();
                match file.mismatch(&poses) {
                    Some(why) => {
                        ui.colored_label(ui.visuals().error_fg_color, format!("plan file: {why}"));
                    }
                    None => {
                        ui.label("plan file: every cycle ends where the file expects");
                    }
                }
            }
        }
    }
    if let Some(Err(e)) = drive.map(|s| &s.actions) {
        ui.colored_label(ui.visuals().error_fg_color, format!("no primitives: {e}"));
    }
    ui.separator();
    // The goal and the selected obstacle, typed.
    let mut refused = std::mem::take(&mut d.refused);
    if let Some(mut g) = d.goal {
        let finite = within(1e7, "1e7");
        number(
            ui,
            &mut refused,
            "goal x",
            "goal x, mm",
            &mut g.x_mm,
            finite,
        );
        number(
            ui,
            &mut refused,
            "goal y",
            "goal y, mm",
            &mut g.y_mm,
            finite,
        );
        number(
            ui,
            &mut refused,
            "goal heading",
            "goal heading, ° (anticlockwise from +Y)",
            &mut g.heading_deg,
            finite,
        );
        d.goal = Some(g);
    }
    number(
        ui,
        &mut refused,
        "tol mm",
        "within, mm",
        &mut d.tol_mm,
        above_zero_up_to(1e6, "1e6"),
    );
    number(
        ui,
        &mut refused,
        "tol deg",
        "within, °",
        &mut d.tol_deg,
        above_zero_up_to(180.0, "180"),
    );
    if let Some(i) = d.selected.filter(|&i| i < d.obstacles.len()) {
        let positive = above_zero_up_to(1e6, "1e6");
        let mut o = d.obstacles[i];
        match &mut o {
            Obstacle::Circle { radius_mm, .. } => {
                number(
                    ui,
                    &mut refused,
                    "radius",
                    "radius, mm",
                    radius_mm,
                    positive,
                );
            }
            Obstacle::Rect {
                width_mm,
                height_mm,
                angle_deg,
                ..
            } => {
                number(ui, &mut refused, "width", "width, mm", width_mm, positive);
                number(
                    ui,
                    &mut refused,
                    "height",
                    "height, mm",
                    height_mm,
                    positive,
                );
                number(
                    ui,
                    &mut refused,
                    "angle",
                    "angle, °",
                    angle_deg,
                    within(1e6, "1e6"),
                );
            }
        }
        d.obstacles[i] = o;
        ui.horizontal(|ui| {
            if ui.button("delete obstacle").clicked() {
                d.obstacles.remove(i);
                d.selected = None;
                d.drag = None;
            }
        });
    }
    d.refused = refused;
    ui.horizontal_wrapped(|ui| {
        if !d.obstacles.is_empty() && ui.button("clear obstacles").clicked() {
            d.obstacles.clear();
            d.selected = None;
            d.drag = None;
        }
        ui.label("cycles:");
        for s in [Schedule::Staged, Schedule::Direct] {
            ui.selectable_value(&mut d.schedule, s, s.name())
                .on_hover_text(match s {
                    Schedule::Staged => "four stop-and-stare steps of a quarter each (Table 1)",
                    Schedule::Direct => "both servos straight to their final angles",
                });
        }
    });
    ui.separator();
    // Files.
    ui.horizontal_wrapped(|ui| {
        let l = ui.label("plan file").id;
        ui.add(egui::TextEdit::singleline(&mut d.plan_file).desired_width(140.0))
            .labelled_by(l);
        if ui.button("save plan").clicked() {
            out.push(Command::SavePlan(d.plan_file.clone()));
        }
        if ui.button("open plan").clicked() {
            out.push(Command::OpenPlan(d.plan_file.clone()));
        }
    });
    ui.horizontal_wrapped(|ui| {
        let l = ui.label("schedule file").id;
        ui.add(egui::TextEdit::singleline(&mut d.schedule_file).desired_width(140.0))
            .labelled_by(l);
        if ui
            .button("save schedule")
            .on_hover_text("t_s, cycle, phase, phi_l_deg, phi_r_deg: what a controller plays")
            .clicked()
        {
            out.push(Command::SaveSchedule(d.schedule_file.clone()));
        }
    });
    let mut refused = std::mem::take(&mut d.refused);
    number(
        ui,
        &mut refused,
        "rate",
        "schedule rows per s",
        &mut d.rate_hz,
        |v| {
            if (1.0..=10_000.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{v}: allowed 1..=10000"))
            }
        },
    );
    d.refused = refused;
}

impl super::Studio {
    /// The drive tab as data (the page's `peri_state()` and tests): whether it is shown,
    /// where its tab, its Plan button and its top view are, the primitives, the cycles driven,
    /// the route shown and where it ends, the goal and the plan's outcome.
    pub fn drive_state(&self) -> serde_json::Value {
        let d = &self.view.drive;
        let snap = self.sim.drive();
        let rect = |r: Option<Rect>| r.map(|r| [r.min.x, r.min.y, r.max.x, r.max.y]);
        let route = snap.as_deref().and_then(|s| d.order(s));
        let end = route.as_ref().map(|(a, order)| {
            let p = order
                .iter()
                .fold(FloorPose::IDENTITY, |p, &k| p.compose(&a.prims[k].motion));
            [p.x_mm, p.y_mm, p.heading_rad.to_degrees()]
        });
        serde_json::json!({
            "shown": d.shown,
            "tab": rect(d.tab_rect),
            "plan_button": rect(d.plan_rect),
            "top": d.frame.map(|f| serde_json::json!({
                "rect": rect(Some(f.rect)),
                "centre_mm": f.centre,
                "points_per_mm": f.scale,
            })),
            "actions": snap.as_deref().map(|s| match &s.actions {
                Ok(a) => serde_json::json!(a.prims.len()),
                Err(e) => serde_json::json!(e),
            }),
            "driven": d.driven.len(),
            "route_cycles": route.as_ref().map(|(_, o)| o.len()),
            "route_end": end,
            "goal": d.goal.map(|g| [g.x_mm, g.y_mm, g.heading_deg]),
            "plan": snap.as_deref().and_then(|s| s.plan.as_ref()).map(|o| match &o.plan {
                Ok(p) => serde_json::json!({"cycles": p.cycles.len()}),
                Err(e) => serde_json::json!({"error": e.to_string()}),
            }),
        })
    }

    /// One more cycle driven: it starts at once, playback at its first frame.
    pub(crate) fn drive_cycle(&mut self, turn: i32) {
        let snap = self.sim.drive();
        let n = self.view.drive.driven.len();
        if n >= crate::model::plan::MAX_CYCLES {
            return self.say(super::state::Status::error(format!(
                "the drive has {n} cycles, the most a plan may have; undo or clear some first"
            )));
        }
        let d = &mut self.view.drive;
        d.route = RouteKind::Driven;
        let start = d.duration_s(snap.as_deref());
        d.driven.push(turn);
        let p = &mut self.view.playback;
        p.showing = Showing::Route;
        p.t_s = start;
        p.playing = true;
    }

    /// The last cycle driven taken back; playback shows where the drive now ends.
    pub(crate) fn undo_drive(&mut self) {
        let snap = self.sim.drive();
        self.view.drive.route = RouteKind::Driven;
        if self.view.drive.driven.pop().is_none() {
            return self.say(super::state::Status::info("no cycle driven to take back"));
        }
        let d = &self.view.drive;
        let end = d.duration_s(snap.as_deref());
        let p = &mut self.view.playback;
        p.showing = Showing::Route;
        p.playing = false;
        p.t_s = end;
    }

    /// The drive's newest actions if they are of the design as it is now (a design just
    /// changed has its primitives recomputed first), else why not.
    pub(crate) fn current_drive(&self) -> Result<Arc<DriveSnapshot>, &'static str> {
        let snap = self
            .sim
            .drive()
            .ok_or("the primitives are still being computed")?;
        let req = self
            .view
            .drive
            .request(true)
            .ok_or("the drive tab is not in use")?;
        match &snap.actions {
            Ok(a) if a.answers(&self.design.params, &req) => Ok(snap),
            Ok(_) => Err("the primitives of the design as it is now are still being computed"),
            Err(_) => Err("this design has no primitives (see the drive tab)"),
        }
    }

    /// The route shown as `record` takes it, if the 3D view shows one.
    pub(crate) fn recorded_route(&self) -> Option<crate::record::animation::Route> {
        if self.view.playback.showing != Showing::Route {
            return None;
        }
        let snap = self.current_drive().ok()?;
        let (a, order) = self.view.drive.order(&snap)?;
        let d = &self.view.drive;
        (!order.is_empty()).then(|| crate::record::animation::Route {
            schedule: a.schedule,
            cycles: order.iter().map(|&k| a.prims[k].phi_deg).collect(),
            obstacles: d.obstacles.clone(),
            goal: d.goal.map(|g| ([g.x_mm, g.y_mm], g.heading_deg, d.tol_mm)),
        })
    }

    /// The route shown (the plan, or the drive if no plan is shown), its primitives in order,
    /// and the poses after each cycle; or why there is none.
    fn route_for_file(&self) -> Result<RouteForFile, String> {
        let snap = self.current_drive()?;
        let (a, order) = self
            .view
            .drive
            .order(&snap)
            .ok_or("no route: plan one, or drive some cycles")?;
        if order.is_empty() {
            return Err("no route: plan one, or drive some cycles".into());
        }
        let poses = order
            .iter()
            .scan(FloorPose::IDENTITY, |p, &k| {
                *p = p.compose(&a.prims[k].motion);
                Some(*p)
            })
            .collect();
        Ok((a, order, poses))
    }

    /// Writes the route shown as a plan file.
    pub(crate) fn save_plan(&mut self, path: String) {
        let path = std::path::PathBuf::from(path.trim());
        let (a, order, poses) = match self.route_for_file() {
            Ok(r) => r,
            Err(why) => {
                return self.say(super::state::Status::error(format!(
                    "cannot save {}: {why}",
                    path.display()
                )));
            }
        };
        let d = &self.view.drive;
        let end = poses.last().copied().unwrap_or(FloorPose::IDENTITY);
        // A drive without a goal: its end, as where it went.
        let goal = d.goal.unwrap_or(GoalForm {
            x_mm: end.x_mm,
            y_mm: end.y_mm,
            heading_deg: end.heading_rad.to_degrees(),
        });
        let used: Vec<&crate::model::plan::Primitive> =
            order.iter().map(|&k| &a.prims[k]).collect();
        let file = crate::io::plan::PlanFile::new(
            crate::io::plan::GoalJson {
                x_mm: goal.x_mm,
                y_mm: goal.y_mm,
                heading_deg: goal.heading_deg,
                tol_mm: d.tol_mm,
                tol_deg: d.tol_deg,
            },
            &d.obstacles,
            a.schedule,
            a.robot.tower.omega_rad_s.to_degrees(),
            &used,
            &poses,
        );
        let text = file.to_text();
        self.jobs.file_busy = Some(format!("saving {}…", path.display()));
        self.platform
            .write(path, Box::new(move || Ok(text.into_bytes())));
    }

    /// Writes the route's servo schedule.
    pub(crate) fn save_schedule(&mut self, path: String) {
        let path = std::path::PathBuf::from(path.trim());
        let (a, order, _) = match self.route_for_file() {
            Ok(r) => r,
            Err(why) => {
                return self.say(super::state::Status::error(format!(
                    "cannot save {}: {why}",
                    path.display()
                )));
            }
        };
        let rate = self.view.drive.rate_hz;
        let owned = used_owned(&a, &order);
        let rows = {
            let used: Vec<&crate::model::plan::Primitive> = owned.iter().collect();
            crate::model::plan::schedule_rows(&used, 1.0 / rate)
        };
        let most = crate::io::plan::MAX_SCHEDULE_ROWS;
        if rows > most as f64 {
            return self.say(super::state::Status::error(format!(
                "cannot save {}: the schedule would have {rows:.0} rows, more than the {most} a \
                 schedule may have; lower the rate",
                path.display()
            )));
        }
        let omega = a.robot.tower.omega_rad_s.to_degrees();
        self.jobs.file_busy = Some(format!("saving {}…", path.display()));
        self.platform.write(
            path,
            Box::new(move || {
                let used: Vec<&crate::model::plan::Primitive> = owned.iter().collect();
                let sched = crate::model::plan::servo_schedule(&used, omega, 1.0 / rate);
                crate::io::plan::schedule_csv(&sched)
                    .map_err(|e| super::command::ContentError::Schedule(e.to_string()))
            }),
        );
    }

    /// A plan file read: its goal, obstacles and schedule kind are taken, and its cycles shown
    /// if they are this design's primitives.
    pub(crate) fn plan_opened(&mut self, path: &std::path::Path, text: &str) {
        let max = Robot::new(&self.design.params).tower.max_phi().to_degrees();
        let file = match crate::io::plan::PlanFile::parse(text, max) {
            Ok(f) => f,
            Err(why) => {
                return self.say(super::state::Status::error(format!(
                    "cannot open {}: {why}",
                    path.display()
                )));
            }
        };
        let d = &mut self.view.drive;
        d.goal = Some(GoalForm {
            x_mm: file.goal.x_mm,
            y_mm: file.goal.y_mm,
            heading_deg: file.goal.heading_deg,
        });
        d.tol_mm = file.goal.tol_mm;
        d.tol_deg = file.goal.tol_deg;
        d.obstacles = file.obstacles.clone();
        d.selected = None;
        d.schedule = file.schedule;
        d.refused.clear();
        d.loaded = Some(file);
        d.route = RouteKind::Loaded;
        d.shown = true;
        self.view.playback.showing = Showing::Route;
        self.view.playback.t_s = 0.0;
        self.view.playback.playing = false;
        self.say(super::state::Status::info(format!(
            "opened {}: its cycles are shown once this design's primitives are computed",
            path.display()
        )));
    }
}

/// A route for a file: its actions, their order, the poses after each cycle.
type RouteForFile = (Arc<Actions>, Vec<usize>, Vec<FloorPose>);

/// The primitives of a route, owned (for a closure run off the UI thread).
fn used_owned(a: &Actions, order: &[usize]) -> Vec<crate::model::plan::Primitive> {
    order.iter().map(|&k| a.prims[k].clone()).collect()
}
