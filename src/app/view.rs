//! The central 3D view: what the scene shows (the pose the servos ask for, or a point of the
//! crawl), the overlays the toolbar switches, and the camera driven by the mouse.

use super::playback::Showing;
use super::studio::Studio;
use crate::model::robot::FloorPose;
use crate::scene::anim::Crawl;
use crate::scene::camera::{Camera, CameraPreset};
use crate::scene::{RobotShape, SceneOptions, SceneState, build_with};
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

/// Length of the crawl the snapshot describes (N cycles of expansion and contraction), s.
pub fn crawl_duration_s(s: &Snapshot) -> f64 {
    let expansion = s.timeline.last().map_or(0.0, |r| r.t_s);
    2.0 * expansion * s.inputs.cycles as f64
}

/// Where the front-plate centroid goes over `cycles` crawl cycles that each expand to `pose`:
/// the points the floor path is drawn through (world frame, mm).
pub fn floor_path_mm(s: &Snapshot, expanded: &crate::model::robot::RobotPose) -> Vec<[f64; 2]> {
    let per_cycle = s.robot.cycle_transform(expanded);
    let rest_front = FloorPose {
        x_mm: 0.0,
        y_mm: s.robot.rest_length_mm(),
        heading_rad: 0.0,
    };
    let mut back = FloorPose::IDENTITY;
    let mut out = Vec::with_capacity(s.inputs.cycles + 1);
    let front = |b: &FloorPose| {
        let f = b.compose(&rest_front);
        [f.x_mm, f.y_mm]
    };
    out.push(front(&back));
    for _ in 0..s.inputs.cycles {
        back = back.compose(&per_cycle);
        out.push(front(&back));
    }
    out
}

/// The scene of this frame: the robot, its ghost and the paths.
pub fn scene_state(st: &Studio, s: &Snapshot) -> SceneState {
    match st.playback.showing {
        Showing::Pose => {
            let (l, r) = (
                s.inputs.phi_l_deg.to_radians(),
                s.inputs.phi_r_deg.to_radians(),
            );
            let mut trace = if st.view.front_path {
                s.pose_path_mm.clone()
            } else {
                Vec::new()
            };
            if st.view.floor_path {
                // The cycles this pose would crawl, continuing the path from its end.
                trace.extend(floor_path_mm(s, &s.pose.dynamic).into_iter().skip(1));
            }
            SceneState {
                robot: RobotShape::from_pose(&s.robot, &s.pose.dynamic, l, r),
                ghost: st
                    .view
                    .ghost
                    .then(|| RobotShape::from_pose(&s.robot, &s.pose.kinematic, l, r)),
                trace_mm: trace,
            }
        }
        Showing::Crawl => {
            let crawl = Crawl::from_rows(&s.robot, &s.timeline, s.inputs.cycles);
            let i = ((st.playback.t_s / TIMELINE_DT_S).round() as usize)
                .min(crawl.len().saturating_sub(1));
            let frame = crawl.frame(i);
            let trace = if st.view.front_path {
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
                None => SceneState {
                    robot: RobotShape::from_pose(&s.robot, &s.gait_table[0].dynamic, 0.0, 0.0),
                    ghost: None,
                    trace_mm: Vec::new(),
                },
            }
        }
    }
}

pub fn ui(st: &mut Studio, ui: &mut Ui, snap: Option<&Snapshot>) {
    toolbar(st, ui);
    let rect = ui.available_rect_before_wrap();
    let ppp = ui.ctx().pixels_per_point();
    let px = (
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    );
    st.scene_px = Some(px);
    st.camera.aspect = px.0 as f32 / px.1 as f32;
    if let Some(s) = snap {
        let state = scene_state(st, s);
        build_with(&state, &st.view.scene, &mut st.scene);
        if st.view.follow
            && st.playback.showing == Showing::Crawl
            && let Some(b) = st.scene.robot_bounds
        {
            // Follow: the camera keeps its angles and distance and aims at the robot.
            st.camera.target = b.center();
        }
        if st.reframe {
            st.camera = Camera::framing(
                st.camera_preset,
                &st.scene.view_bounds(&state),
                st.camera.aspect,
            );
            // Room for the robot to expand and turn without leaving the view.
            st.camera.zoom(FRAME_MARGIN);
            st.reframe = false;
        }
    }
    let response = if st.window_draws_view {
        // The window puts the 3D view here, under the UI: nothing is painted.
        st.scene_rect = Some(rect);
        ui.allocate_rect(rect, egui::Sense::click_and_drag())
    } else {
        let r = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "3D view",
            egui::FontId::proportional(16.0),
            ui.visuals().weak_text_color(),
        );
        r
    };
    camera_input(st, ui, &response, rect);
}

fn toolbar(st: &mut Studio, ui: &mut Ui) {
    ui.horizontal_wrapped(|ui| {
        ui.toggle_value(&mut st.show_controls, "controls")
            .on_hover_text("show or hide the left panel");
        ui.toggle_value(&mut st.show_readouts, "readouts")
            .on_hover_text("show or hide the right panel");
        ui.separator();
        ui.label("camera");
        for p in [CameraPreset::Top, CameraPreset::Iso, CameraPreset::Side] {
            if ui
                .selectable_label(st.camera_preset == p, p.name())
                .clicked()
            {
                st.camera_preset = p;
                st.reframe = true;
            }
        }
        ui.separator();
        ui.checkbox(&mut st.view.ghost, "kinematic ghost");
        ui.checkbox(&mut st.view.front_path, "front-plate path");
        ui.checkbox(&mut st.view.floor_path, "floor path (N cycles)");
        ui.checkbox(&mut st.view.scene.links, "link chain")
            .on_hover_text("the vector loop: three links per tower, joints, β and ψ");
        ui.checkbox(&mut st.view.scene.creases, "creases");
        ui.checkbox(&mut st.view.scene.bellows, "bellows");
        ui.checkbox(&mut st.view.follow, "follow")
            .on_hover_text("during playback the camera follows the robot");
    });
}

/// Left drag orbits, right drag (or Shift+drag) pans, the wheel zooms, double-click frames.
fn camera_input(st: &mut Studio, ui: &Ui, r: &egui::Response, rect: egui::Rect) {
    let h = rect.height().max(1.0);
    let shift = ui.input(|i| i.modifiers.shift);
    if r.dragged_by(egui::PointerButton::Secondary)
        || r.dragged_by(egui::PointerButton::Middle)
        || (shift && r.dragged_by(egui::PointerButton::Primary))
    {
        let d = r.drag_delta();
        st.camera.pan(-d.x / h, d.y / h);
    } else if r.dragged_by(egui::PointerButton::Primary) {
        let d = r.drag_delta();
        st.camera.orbit(d.x * 0.01, d.y * 0.01);
    }
    if r.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            st.camera.zoom((-scroll * 0.002).exp());
        }
    }
    if r.double_clicked() {
        st.reframe = true;
    }
}
