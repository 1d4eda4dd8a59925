//! The right panel: the pose the servos give, the turning metrics of the design (the numbers of
//! `peri sweep`) and the gait's step table; the plots are in the plot panel.

use crate::model::robust::{Probability, Robust, Stats};
use crate::sim::{RobustSnapshot, SimError, Snapshot};
use egui::Ui;
use std::sync::Arc;

/// Heading shown for the current pose, degrees (the kittest UI tests read it back).
pub const HEADING_LABEL: &str = "heading ψ";

/// The switch's label for the design as built (the kittest UI tests click it).
pub const AS_BUILT_LABEL: &str = "as built";
/// The switch's label for the design as designed.
pub const AS_DESIGNED_LABEL: &str = "as designed";

/// What the readouts show of the design as built.
pub struct AsBuilt {
    /// The newest distributions published (possibly of another design).
    pub shown: Option<Arc<RobustSnapshot>>,
    /// The pass under way: samples evaluated, samples in the pass.
    pub progress: Option<(usize, usize)>,
    /// The samples of the passes, coarse first.
    pub samples: [usize; 2],
    /// Computed between frames on the page's one thread (fewer samples).
    pub polled: bool,
}

/// Where the crawl of the drive tab's route is in the frame shown.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteNow {
    /// Cycle (1-based) of how many, and its primitive.
    pub cycle: usize,
    pub cycles: usize,
    pub primitive: String,
    /// The body (back plate centre) and its heading, and the front plate's centre, on the
    /// floor: mm, degrees.
    pub back: [f64; 3],
    pub front_mm: [f64; 2],
    pub expanding: bool,
}

pub fn ui(
    ui: &mut Ui,
    snap: Option<&Snapshot>,
    error: Option<&SimError>,
    as_built: &mut bool,
    built: &AsBuilt,
    route: Option<&RouteNow>,
) {
    if let Some(r) = route {
        ui.heading("Route");
        ui.small(format!(
            "cycle {} of {}: {} ({})",
            r.cycle,
            r.cycles,
            r.primitive,
            if r.expanding {
                "expanding"
            } else {
                "contracting"
            }
        ));
        egui::Grid::new("route now")
            .num_columns(2)
            .striped(true)
            .show(ui, |ui| {
                ui.label("body x, y (mm)");
                ui.label(format!("{:.1}, {:.1}", r.back[0], r.back[1]));
                ui.end_row();
                ui.label("body heading (°)");
                ui.label(format!("{:.1}", r.back[2]));
                ui.end_row();
                ui.label("front plate x, y (mm)");
                ui.label(format!("{:.1}, {:.1}", r.front_mm[0], r.front_mm[1]));
                ui.end_row();
            });
        ui.separator();
    }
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
    ui.horizontal(|ui| {
        ui.selectable_value(as_built, false, AS_DESIGNED_LABEL)
            .on_hover_text("the metrics of the design exactly as designed");
        ui.selectable_value(as_built, true, AS_BUILT_LABEL)
            .on_hover_text(
                "beside them, their distributions over the fabrication tolerances (the \
                 tolerance under each parameter), as `peri robust` computes them",
            );
    });
    if *as_built {
        as_built_readouts(ui, s, built);
    }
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

/// The metrics as built beside the nominal ones, the probabilities of the events behind
/// them, how many samples they are from, or that they are being computed.
fn as_built_readouts(ui: &mut Ui, s: &Snapshot, built: &AsBuilt) {
    let current = built.shown.as_ref().filter(|r| r.params == s.inputs.params);
    let [coarse, full] = built.samples;
    match current.map(|r| (r, &r.robust)) {
        None => {
            let text = match built.progress {
                Some((done, total)) if total > 0 => {
                    format!("as built: computing… ({done} of {total} samples)")
                }
                _ => "as built: computing…".to_string(),
            };
            ui.add(egui::Label::new(text).wrap());
        }
        Some((_, Err(why))) => {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!("as built: {why}"))
                        .color(ui.visuals().error_fg_color),
                )
                .wrap(),
            );
        }
        Some((r, Ok(robust))) => {
            let m = &s.metrics;
            for line in [
                as_built_line("D", m.forward_mm, &robust.forward_mm, "mm", 1),
                as_built_line("ψ", m.heading_rad.to_degrees(), &robust.heading_deg, "°", 1),
                as_built_line("κ", m.curvature_per_m, &robust.curvature_per_m, "1/m", 2),
            ] {
                ui.add(egui::Label::new(line).wrap());
            }
            ui.add(egui::Label::new(egui::RichText::new(events_text(robust)).small()).wrap());
            let mut note = format!("from {} samples of the tolerances", r.samples);
            if r.coarse {
                match built.progress {
                    Some((done, total)) if total > 0 => {
                        note += &format!("; computing {total}… ({done} of {total})");
                    }
                    _ => note += &format!("; computing {full}…"),
                }
            }
            if built.polled {
                note += &format!(
                    " (in the page {coarse} then {full} samples; the desktop app takes {})",
                    crate::sim::AS_BUILT_SAMPLES[1]
                );
            }
            ui.add(egui::Label::new(egui::RichText::new(note).small().weak()).wrap());
        }
    }
}

/// `D 15.7 mm · as built 23.0 mm, P10–P90 12.3–29.2 mm`.
pub fn as_built_line(
    symbol: &str,
    nominal: f64,
    stats: &Stats,
    unit: &str,
    digits: usize,
) -> String {
    let sep = if unit == "°" { "" } else { " " };
    format!(
        "{symbol} {nominal:.digits$}{sep}{unit} · as built {:.digits$}{sep}{unit}, P10–P90 \
         {:.digits$}–{:.digits$}{sep}{unit}",
        stats.mean, stats.p10, stats.p90
    )
}

/// The probabilities of the events behind the distributions, in per cent.
pub fn events_text(r: &Robust) -> String {
    let pct = |p: &Probability| {
        if p.p.is_finite() {
            format!("{:.0} %", 100.0 * p.p)
        } else {
            "–".to_string()
        }
    };
    let snaps: Vec<String> = r.snaps.iter().map(pct).collect();
    format!(
        "P(stall) {}, P(loop open) {}, runs failed {}; each cell snaps within its step \
         (in deployment order): {}",
        pct(&r.stall),
        pct(&r.loop_open),
        pct(&r.failed),
        if snaps.is_empty() {
            "–".to_string()
        } else {
            snaps.join(", ")
        }
    )
}
