//! The central 3D view: what the scene shows (the pose the servos ask for, or a point of the
//! crawl), the overlays the toolbar switches, and the camera driven by the mouse. The window
//! draws the scene under the UI, in the area [`ui`] leaves for it.

use super::command::Command;
use super::drive::route_crawl;
use super::playback::Showing;
use super::state::ViewState;
use super::studio::ViewArea;
use crate::scene::anim::{AnimFrame, Crawl};
use crate::scene::camera::{Camera, CameraPreset};
use crate::scene::{RobotShape, SceneData, SceneOptions, SceneState, build_with};
use crate::sim::drive::DriveSnapshot;
use crate::sim::{Snapshot, TIMELINE_DT_S};
use egui::Ui;

/// How much farther than a tight fit the camera stands when it frames the robot.
const FRAME_MARGIN: f32 = 1.35;

/// What the 3D view draws besides the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewOptions {
    /// The kinematic model's pose as a translucent ghost.
    pub ghost: bool,
    /// The path of the front-plate centroid.
    pub front_path: bool,
    /// The floor path of the crawl cycles.
    pub floor_path: bool,
    /// Creases, bellows and the link chain (the vector loop).
    pub scene: SceneOptions,
    /// Keep the camera on the robot as it crawls.
    pub follow: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            ghost: true,
            front_path: true,
            floor_path: true,
            scene: SceneOptions::default(),
            follow: true,
        }
    }
}

/// The scene of this frame: the robot, its ghost and the paths (and on a route, the caption
/// of the frame shown).
pub fn scene_state(
    view: &ViewState,
    s: &Snapshot,
    drive: Option<&DriveSnapshot>,
) -> (SceneState, Option<AnimFrame>) {
    let opts = &view.options;
    let rest = || SceneState {
        robot: RobotShape::from_pose(&s.robot, &s.gait_table[0].dynamic, 0.0, 0.0),
        ghost: None,
        trace_mm: Vec::new(),
    };
    let state = match view.playback.showing {
        Showing::Route => {
            let Some((actions, order)) = drive.and_then(|d| view.drive.order(d)) else {
                return (rest(), None);
            };
            let crawl = route_crawl(&actions, &order);
            if crawl.is_empty() {
                return (rest(), None);
            }
            let i = crawl.frame_at(view.playback.t_s);
            // At most about 4000 points of trail, however long the route.
            let every = (i / 4000).max(4);
            let trace = if opts.front_path {
                (0..=i)
                    .step_by(every)
                    .chain([i])
                    .filter_map(|j| crawl.front_mm(j))
                    .collect()
            } else {
                Vec::new()
            };
            let Some(f) = crawl.frame(i) else {
                return (rest(), None);
            };
            return (
                SceneState {
                    robot: f.robot.clone(),
                    ghost: None,
                    trace_mm: trace,
                },
                Some(f),
            );
        }
        Showing::Pose => {
            let (l, r) = (
                s.inputs.phi_l_deg.to_radians(),
                s.inputs.phi_r_deg.to_radians(),
            );
            let mut trace = if opts.front_path {
                s.pose_path_mm.clone()
            } else {
                Vec::new()
            };
            if opts.floor_path {
                // The cycles this pose would crawl, continuing the path from its end.
                trace.extend(s.front_path_mm(&s.pose.dynamic).into_iter().skip(1));
            }
            SceneState {
                robot: RobotShape::from_pose(&s.robot, &s.pose.dynamic, l, r),
                ghost: opts
                    .ghost
                    .then(|| RobotShape::from_pose(&s.robot, &s.pose.kinematic, l, r)),
                trace_mm: trace,
            }
        }
        Showing::Crawl => {
            let crawl = Crawl::from_rows(&s.robot, &s.timeline, s.inputs.cycles);
            let i = ((view.playback.t_s / TIMELINE_DT_S).round() as usize)
                .min(crawl.len().saturating_sub(1));
            let frame = crawl.frame(i);
            let trace = if opts.front_path {
                (0..=i)
                    .step_by(4)
                    .chain([i])
                    .filter_map(|j| crawl.frame(j).map(|f| f.front_mm))
                    .collect()
            } else {
                Vec::new()
            };
            match frame {
                Some(f) => SceneState {
                    robot: f.robot,
                    ghost: None,
                    trace_mm: trace,
                },
                None => rest(),
            }
        }
    };
    (state, None)
}

/// Builds the scene of the snapshot into `scene` and moves the camera as the view asks: it
/// follows the crawling robot, and frames it after a preset change, R or a double-click.
pub fn build(
    view: &mut ViewState,
    s: &Snapshot,
    drive: Option<&DriveSnapshot>,
    scene: &mut SceneData,
) -> Option<AnimFrame> {
    let (state, frame) = scene_state(view, s, drive);
    build_with(&state, &view.options.scene, scene);
    if view.drive.shown() || view.playback.showing == Showing::Route {
        let d = &view.drive;
        let goal = d
            .goal()
            .map(|g| ([g.x_mm, g.y_mm], g.heading_deg, d.tol_mm));
        crate::scene::floor_items(d.obstacles(), goal, scene, None);
    }
    if view.options.follow
        && view.playback.showing != Showing::Pose
        && let Some(b) = scene.robot_bounds
    {
        // Follow: the camera keeps its angles and distance and aims at the robot.
        view.camera.target = b.center();
    }
    if view.reframe {
        let aspect = view.camera.aspect;
        view.camera = Camera::framing(view.camera_preset, &scene.view_bounds(&state), aspect);
        // Room for the robot to expand and turn without leaving the view.
        view.camera.zoom(FRAME_MARGIN);
        view.reframe = false;
    }
    frame
}

/// The toolbar and the room for the 3D view (the window draws it there, under the UI), with
/// the camera driven by the mouse over it.
pub fn ui(ui: &mut Ui, view: &mut ViewState, out: &mut Vec<Command>) -> ViewArea {
    toolbar(ui, view, out);
    let rect = ui.available_rect_before_wrap();
    let ppp = ui.ctx().pixels_per_point();
    let px = (
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    );
    let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
    camera_input(view, ui, &response, rect);
    ViewArea { rect, px }
}

/// The toolbar wraps between its tools, never inside one; a tool wider than the view, or more
/// rows than a third of its height, scroll (in a small window nothing is drawn over anything
/// else).
fn toolbar(ui: &mut Ui, view: &mut ViewState, out: &mut Vec<Command>) {
    let max_height = (ui.available_height() / 3.0).max(24.0);
    egui::ScrollArea::both()
        .id_salt("toolbar")
        .max_height(max_height)
        .min_scrolled_height(max_height.min(64.0))
        .auto_shrink([false, true])
        .show(ui, |ui| {
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
            tools(ui, view, out);
        });
}

fn tools(ui: &mut Ui, view: &mut ViewState, out: &mut Vec<Command>) {
    ui.horizontal_wrapped(|ui| {
        ui.toggle_value(&mut view.show_controls, "controls")
            .on_hover_text("show or hide the left panel");
        ui.toggle_value(&mut view.show_readouts, "readouts")
            .on_hover_text("show or hide the right panel");
        ui.toggle_value(&mut view.plots.shown, "plots")
            .on_hover_text("show or hide the plot panel below the 3D view");
        if ui
            .button("screenshot")
            .on_hover_text("the 3D view as a PNG in the working directory (Ctrl+P)")
            .clicked()
        {
            out.push(Command::Screenshot);
        }
        ui.separator();
        ui.label("camera");
        for p in [CameraPreset::Top, CameraPreset::Iso, CameraPreset::Side] {
            if ui
                .selectable_label(view.camera_preset == p, p.name())
                .clicked()
            {
                view.camera_preset = p;
                view.reframe = true;
            }
        }
        ui.separator();
        let o = &mut view.options;
        ui.checkbox(&mut o.ghost, "kinematic ghost");
        ui.checkbox(&mut o.front_path, "front-plate path");
        ui.checkbox(&mut o.floor_path, "floor path (N cycles)");
        ui.checkbox(&mut o.scene.links, "link chain")
            .on_hover_text("the vector loop: three links per tower, joints, β and ψ");
        ui.checkbox(&mut o.scene.creases, "creases");
        ui.checkbox(&mut o.scene.bellows, "bellows");
        ui.checkbox(&mut o.follow, "follow")
            .on_hover_text("during playback the camera follows the robot");
    });
}

/// Left drag orbits, right drag (or Shift+drag) pans, the wheel zooms, double-click frames.
fn camera_input(view: &mut ViewState, ui: &Ui, r: &egui::Response, rect: egui::Rect) {
    let h = rect.height().max(1.0);
    let shift = ui.input(|i| i.modifiers.shift);
    if r.dragged_by(egui::PointerButton::Secondary)
        || r.dragged_by(egui::PointerButton::Middle)
        || (shift && r.dragged_by(egui::PointerButton::Primary))
    {
        let d = r.drag_delta();
        view.camera.pan(-d.x / h, d.y / h);
    } else if r.dragged_by(egui::PointerButton::Primary) {
        let d = r.drag_delta();
        view.camera.orbit(d.x * 0.01, d.y * 0.01);
    }
    if r.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            view.camera.zoom((-scroll * 0.002).exp());
        }
    }
    if r.double_clicked() {
        view.reframe = true;
    }
}
