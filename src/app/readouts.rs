//! The right panel: the pose the servos give, the turning metrics of the design (the numbers of
//! `peri sweep`), the gait's step table and plots of the motion.

use super::playback::Showing;
use super::studio::Studio;
use crate::model::robot::GAIT_STEPS;
use crate::sim::Snapshot;
use egui::Ui;
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};

/// Heading shown for the current pose, degrees (the kittest UI tests read it back).
pub const HEADING_LABEL: &str = "heading ψ";

pub fn ui(st: &mut Studio, ui: &mut Ui, snap: Option<&Snapshot>) {
    let Some(s) = snap else {
        ui.label("computing…");
        return;
    };
    if let Some(e) = st.sim_error() {
        ui.colored_label(ui.visuals().error_fg_color, format!("model: {}", e.message));
        ui.small("showing the last good result");
    }
    ui.heading("Pose");
    let d = &s.pose.dynamic;
    let k = &s.pose.kinematic;
    ui.small(format!(
        "both servos from rest to φL = {:.1}°, φR = {:.1}°",
        s.inputs.phi_l_deg, s.inputs.phi_r_deg
    ));
    egui::Grid::new("pose")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            ui.strong("dynamic");
            ui.strong("kinematic");
            ui.end_row();
            row(ui, "x (mm)", d.x_mm, k.x_mm, 3);
            row(ui, "y (mm)", d.y_mm, k.y_mm, 3);
            row(
                ui,
                "heading (°)",
                d.heading_rad.to_degrees(),
                k.heading_rad.to_degrees(),
                3,
            );
            row(
                ui,
                "β middle links (°)",
                d.beta_rad.to_degrees(),
                k.beta_rad.to_degrees(),
                3,
            );
            row(ui, "loop residual (mm)", d.residual_mm, k.residual_mm, 6);
        });
    ui.label(format!(
        "{HEADING_LABEL} = {:.3}° (left turn > 0)",
        d.heading_rad.to_degrees()
    ))
    .on_hover_text("front-plate heading of the dynamic pose, counter-clockwise positive");
    ui.label(format!(
        "servo torque demand: left {:.2} N·mm, right {:.2} N·mm",
        s.torque_nmm[0], s.torque_nmm[1]
    ));
    ui.separator();
    ui.heading("Turning (this design)");
    let m = &s.metrics;
    egui::Grid::new("metrics").num_columns(2).show(ui, |ui| {
        ui.label("forward locomotion D");
        ui.label(format!("{:.3} mm / cycle", m.forward_mm));
        ui.end_row();
        ui.label("heading per left cycle ψ");
        ui.label(format!("{:.3}°", m.heading_rad.to_degrees()));
        ui.end_row();
        ui.label("turning radius ρ");
        ui.label(if m.radius_mm.is_finite() {
            format!("{:.1} mm", m.radius_mm)
        } else {
            "infinite (no turn)".into()
        });
        ui.end_row();
        ui.label("curvature κ");
        ui.label(format!("{:.2} 1/m", m.curvature_per_m));
        ui.end_row();
    });
    ui.separator();
    ui.heading(format!("{} gait, step by step", s.inputs.gait.name()));
    egui::Grid::new("steps")
        .num_columns(5)
        .striped(true)
        .show(ui, |ui| {
            for h in [
                "step",
                "φL, φR (°)",
                "dyn y (mm)",
                "kin y (mm)",
                "dyn ψ (°)",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            for (i, p) in s.gait_table.iter().enumerate() {
                let (l, r) = s.inputs.gait.step_deg(i);
                ui.label(format!("{i}"));
                ui.label(format!("{l:.0}, {r:.0}"));
                ui.label(format!("{:.3}", p.dynamic.y_mm));
                ui.label(format!("{:.3}", p.kinematic.y_mm));
                ui.label(format!("{:.2}", p.dynamic.heading_rad.to_degrees()));
                ui.end_row();
            }
        });
    step_plot(ui, s);
    time_plot(st, ui, s);
}

fn row(ui: &mut Ui, name: &str, a: f64, b: f64, digits: usize) {
    ui.label(name);
    ui.label(format!("{a:.digits$}"));
    ui.label(format!("{b:.digits$}"));
    ui.end_row();
}

/// Forward expansion after each step: dynamic against kinematic.
fn step_plot(ui: &mut Ui, s: &Snapshot) {
    let pts = |dynamic: bool| -> PlotPoints<'static> {
        s.gait_table
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let pose = if dynamic { &p.dynamic } else { &p.kinematic };
                [i as f64, pose.y_mm]
            })
            .collect()
    };
    Plot::new("step plot")
        .height(140.0)
        .legend(Legend::default())
        .x_axis_label("step")
        .y_axis_label("forward expansion y (mm)")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(0.0)
        .include_x(GAIT_STEPS as f64)
        .show(ui, |p| {
            p.line(Line::new("dynamic", pts(true)));
            p.points(Points::new("dynamic steps", pts(true)).radius(3.0));
            p.line(Line::new("kinematic", pts(false)));
        });
}

/// Both half plates' forward motion over the expansion, with the playback time.
fn time_plot(st: &Studio, ui: &mut Ui, s: &Snapshot) {
    let series = |left: bool| -> PlotPoints<'static> {
        s.timeline
            .iter()
            .map(|r| {
                let t = if left { &r.left } else { &r.right };
                [r.t_s, t.y_mm]
            })
            .collect()
    };
    let expansion = s.timeline.last().map_or(0.0, |r| r.t_s);
    Plot::new("time plot")
        .height(150.0)
        .legend(Legend::default())
        .x_axis_label("simulation time (s)")
        .y_axis_label("half-plate y (mm)")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |p| {
            p.line(Line::new("left tower", series(true)));
            p.line(Line::new("right tower", series(false)));
            if st.playback.showing == Showing::Crawl && expansion > 0.0 {
                // Where the playback is within its cycle (the contraction replays it backwards).
                let cycle = 2.0 * expansion;
                let u = st.playback.t_s % cycle;
                let t = if u <= expansion { u } else { cycle - u };
                p.vline(VLine::new("playback", t));
            }
        });
}
