//! The right panel: the pose the servos give, the turning metrics of the design (the numbers of
//! `peri sweep`) and the gait's step table; the plots are in the plot panel.

use crate::sim::{SimError, Snapshot};
use egui::Ui;

/// Heading shown for the current pose, degrees (the kittest UI tests read it back).
pub const HEADING_LABEL: &str = "heading ψ";

pub fn ui(ui: &mut Ui, snap: Option<&Snapshot>, error: Option<&SimError>) {
    let Some(s) = snap else {
        ui.label("computing…");
        return;
    };
    if let Some(e) = error {
        ui.add(
            egui::Label::new(
                egui::RichText::new(format!("model: {}", e.message))
                    .color(ui.visuals().error_fg_color),
            )
            .wrap(),
        );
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
}

fn row(ui: &mut Ui, name: &str, a: f64, b: f64, digits: usize) {
    ui.label(name);
    ui.label(format!("{a:.digits$}"));
    ui.label(format!("{b:.digits$}"));
    ui.end_row();
}
