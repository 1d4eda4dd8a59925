//! The plot panel below the 3D view: one tab per figure of [`crate::figures`], computed on the
//! simulation thread for the design and servo angles now shown, and drawn here by egui_plot —
//! a thin backend: series, bars, heat maps and marks as the figure defines them, the colour bar
//! from [`Heatmap::colour_bar`]. Hovering shows values; clicking a point of a Pareto front, a
//! design-map cell or a turning-map cell loads it; during playback the time cursor follows
//! and dragging it scrubs; the figure shown can be saved as SVG, PNG or CSV.
//!
//! Below the 3D view rather than beside the readouts: at 1280×800 the side panels leave the
//! middle ~650 px wide, room for two or three plots side by side (the Pareto figure has three,
//! the maps need their colour bars), while a tab in the 320 px right panel would squeeze
//! every plot to a sliver and push the step table off screen.

use super::command::{Command, FigureFormat};
use super::numfield::{Typed, number_box};
use super::playback::Showing;
use super::state::{Design, DrawnPanel, Refused, ViewState};
use crate::figures::axes::{AxisError, axis_bounds, axis_range, explored};
use crate::figures::build::COARSE_MAP;
use crate::figures::{
    Cursor, Figure, FigureId, Heatmap, Item, Mark, Panel, Pick, Rgb, Shape, Stroke,
};
use crate::model::params::{Field, PARAMS, ParamSpec, Params};
use crate::sim::{FigureProgress, FigureSnapshot, Snapshot};
use egui::{Color32, Ui};
use egui_plot::{
    AxisHints, Bar, BarChart, Line, LineStyle, MarkerShape, Plot, PlotImage, PlotPoint, PlotPoints,
    Points, VLine, uniform_grid_spacer,
};
use std::collections::BTreeMap;

/// What the drive tab shows besides its state: the newest actions and plan, whether a plan is
/// being computed, and where the front plate is now (floor, mm) on a route.
pub struct DriveShown<'a> {
    pub snapshot: Option<&'a crate::sim::drive::DriveSnapshot>,
    pub planning: bool,
    pub live: Option<[f64; 2]>,
}

fn colour(c: Rgb) -> Color32 {
    Color32::from_rgb(c.0, c.1, c.2)
}

/// The panel: tabs, the settings of the figure shown, the figure, save buttons. It fills its
/// height whatever it shows (a panel takes the size of its content when it is first laid out,
/// and "computing…" is one line).
pub fn ui(
    ui: &mut Ui,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    (figure, progress): (Option<&FigureSnapshot>, Option<FigureProgress>),
    drive: &DriveShown<'_>,
    out: &mut Vec<Command>,
) {
    // What does not fit a small panel scrolls: content taller than a bottom panel would
    // move its top edge (egui sizes it to its content) over the 3D view. (A mouse drag is
    // the plots' own, scrubbing; only touch drags scroll.)
    egui::ScrollArea::both()
        .id_salt("plot panel")
        .auto_shrink(false)
        .show(ui, |ui| {
            contents(ui, view, design, snap, (figure, progress), drive, out);
            let rest = ui.available_size();
            if rest.y > 0.0 {
                ui.allocate_space(egui::vec2(0.0, rest.y));
            }
        });
}

fn contents(
    ui: &mut Ui,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    (figure, progress): (Option<&FigureSnapshot>, Option<FigureProgress>),
    drive: &DriveShown<'_>,
    out: &mut Vec<Command>,
) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 2.0;
        // A tab wraps to the next row whole, never inside its name.
        ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
        let tab = ui
            .selectable_label(view.drive.shown, "drive")
            .on_hover_text("plan a crawl to a goal around obstacles, or drive it cycle by cycle");
        view.drive.tab_rect = Some(tab.rect);
        if tab.clicked() {
            view.drive.shown = true;
        }
        for id in FigureId::ALL {
            let on = !view.drive.shown && view.plots.tab == id;
            if ui
                .selectable_label(on, id.short())
                .on_hover_text(format!("{} (file name {})", id.short(), id.name()))
                .clicked()
            {
                view.plots.tab = id;
                view.drive.shown = false;
            }
        }
    });
    if view.drive.shown {
        let mut d = std::mem::take(&mut view.drive);
        super::drive::ui(
            ui,
            &mut d,
            view,
            drive.snapshot,
            drive.planning,
            drive.live,
            out,
        );
        view.drive = d;
        return;
    }
    let tab = view.plots.tab;
    // Wrapped: a row wider than the panel would widen what is laid out under it past the
    // panel's edge, where it is clipped.
    ui.horizontal_wrapped(|ui| save_buttons(ui, tab, &mut view.plots.save_dir, out));
    settings(ui, view, design);
    let shown = figure.filter(|f| f.id == tab);
    // The designs the pass under way has evaluated (a sweep, a map): it is redrawn as they
    // come in.
    let designs = progress
        .filter(|p| p.id == tab && p.total > 0 && shown.is_none_or(|f| f.version <= p.version))
        .map(|p| {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
            (p.done, p.total, p.unit)
        });
    let Some(f) = shown else {
        match designs {
            Some((done, total, unit)) => {
                ui.add(
                    egui::ProgressBar::new(done as f32 / total as f32)
                        .desired_width(240.0)
                        .text(format!("computing… {done} of {total} {unit}")),
                );
            }
            None => {
                ui.label("computing…");
            }
        }
        return;
    };
    let fig = match &f.figure {
        Ok(fig) => fig,
        Err(e) => {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!("{}: {e}", tab.short()))
                        .color(ui.visuals().error_fg_color),
                )
                .wrap(),
            );
            return;
        }
    };
    let mut caption = fig.caption.clone();
    if f.coarse {
        let done = designs.map_or(String::new(), |(d, t, u)| format!(" ({d} of {t} {u})"));
        caption = format!(
            "coarse first pass ({COARSE_MAP} per axis or fewer designs), refining{done}… {caption}"
        );
    }
    ui.add(egui::Label::new(egui::RichText::new(caption).small()).truncate())
        .on_hover_text(&fig.caption);
    draw(ui, fig, view, design, snap, out);
}

/// The sweep or map axes of the figure shown: each a parameter chosen from the parameter table
/// and its range, typed.
/// The turning map's radius contour, typed: empty for none, else a radius in mm (negative for
/// a right turn), applied whole on Enter or refused as typed.
fn radius_row(ui: &mut Ui, radius: &mut Option<f64>, refused: &mut BTreeMap<String, Refused>) {
    const KEY: &str = "turning radius";
    ui.horizontal_wrapped(|ui| {
        let l = ui.label("cycles of radius, mm").id;
        let shown = refused.get(KEY).map_or_else(
            || radius.map_or_else(String::new, super::numfield::format_value),
            |r| r.typed.clone(),
        );
        let (b, typed) =
            super::numfield::text_box(ui, ui.scope_id().with(KEY), &shown, 64.0);
        b.labelled_by(l).on_hover_text(
            "draws where crawl cycles turn with this radius (negative: to the right) and marks the one that travels furthest; empty for none",
        );
        ui.label("(− for right)");
        if let Some(text) = typed {
            if text.trim().is_empty() {
                *radius = None;
                refused.remove(KEY);
            } else {
                match super::numfield::parse_number(&text) {
                    Ok(v) if v.is_finite() && v.abs() >= 1.0 && v.abs() <= 1e6 => {
                        *radius = Some(v);
                        refused.remove(KEY);
                    }
                    Ok(v) => {
                        refused.insert(
                            KEY.into(),
                            Refused::new(
                                text,
                                format!(
                                    "radius = {v}: allowed 1..=1e6 mm either way (negative: a \
                                     right turn), or empty for none"
                                ),
                            ),
                        );
                    }
                    Err(why) => {
                        refused.insert(KEY.into(), Refused::new(text, format!("radius = {why}")));
                    }
                }
            }
        }
    });
    if let Some(r) = refused.get(KEY) {
        ui.colored_label(ui.visuals().error_fg_color, &r.why);
    }
}

fn settings(ui: &mut Ui, view: &mut ViewState, design: &Design) {
    let p = &mut view.plots;
    match p.tab {
        FigureId::ParetoBellows | FigureId::ParetoFriction | FigureId::Events => {
            let (id, sweep) = match p.tab {
                FigureId::ParetoBellows => ("sweep b", &mut p.bellows_sweep),
                FigureId::ParetoFriction => ("sweep f", &mut p.friction_sweep),
                _ => ("sweep e", &mut p.events_sweep),
            };
            let mut axis = AxisEdit {
                id,
                name: "sweep",
                key: &mut sweep.key,
                range: &mut sweep.range,
                other: None,
            };
            axis_row(ui, &mut axis, &design.params, &mut p.refused);
            if p.tab != FigureId::Events {
                stat_row(ui, &mut p.stat, "per design");
            }
        }
        FigureId::TurningMap => {
            stat_row(ui, &mut p.stat, "of the design");
            radius_row(ui, &mut p.turning_radius_mm, &mut p.refused);
        }
        FigureId::DesignMap => {
            stat_row(ui, &mut p.stat, "per design");
            let m = &mut p.map;
            let (y_key, y_range) = (m.y_key.clone(), m.y_range);
            let mut x = AxisEdit {
                id: "map x",
                name: "x",
                key: &mut m.x_key,
                range: &mut m.x_range,
                other: Some((&y_key, y_range)),
            };
            axis_row(ui, &mut x, &design.params, &mut p.refused);
            let (x_key, x_range) = (m.x_key.clone(), m.x_range);
            let mut y = AxisEdit {
                id: "map y",
                name: "y",
                key: &mut m.y_key,
                range: &mut m.y_range,
                other: Some((&x_key, x_range)),
            };
            axis_row(ui, &mut y, &design.params, &mut p.refused);
        }
        _ => {}
    }
}

/// The statistic a front or a map shows: as designed, or one as built over each design's
/// tolerances (`per`: what the samples are of, "per design" or "of the design"). A browser
/// page, which computes the designs between frames, takes fewer samples and says so.
fn stat_row(ui: &mut Ui, stat: &mut crate::model::robust::StatSpec, per: &str) {
    use crate::model::robust::Stat;
    ui.horizontal_wrapped(|ui| {
        let label = ui.label("statistic").id;
        egui::ComboBox::from_id_salt("figure statistic")
            .selected_text(stat.stat.label())
            .show_ui(ui, |ui| {
                for s in Stat::ALL {
                    ui.selectable_value(&mut stat.stat, s, s.label());
                }
            })
            .response
            .labelled_by(label);
        if stat.stat.sampled() {
            let page = if cfg!(target_arch = "wasm32") {
                " in the page"
            } else {
                ""
            };
            ui.label(format!("as built, {} samples {per}{page}", stat.samples));
        }
    });
}

/// One sweep or map axis being edited: its name in the panel (`x`, `y`, `sweep`), its
/// parameter and range, and the other axis of a map (which limits it where the two parameters
/// are limited together).
pub struct AxisEdit<'a> {
    /// Tells apart the axes of different figures that share a name.
    pub id: &'static str,
    pub name: &'static str,
    pub key: &'a mut String,
    pub range: &'a mut (f64, f64),
    pub other: Option<(&'a str, (f64, f64))>,
}

impl AxisEdit<'_> {
    /// Puts the axis on parameter `key`, spanning its exploration range narrowed to what the
    /// design and the other axis allow ([`axis_range`]). Returns why there is no such range,
    /// if there is none (the axis then spans the exploration range, and the figure says why
    /// it has no data).
    pub fn choose(&mut self, key: &str, params: &Params) -> Option<AxisError> {
        key.clone_into(self.key);
        match axis_range(params, key, self.other) {
            Ok(r) => {
                *self.range = r;
                None
            }
            Err(why) => {
                *self.range = explored(key);
                Some(why)
            }
        }
    }

    /// A typed end (`end` 0: from, 1: to): the new range, or why not. A range end is a value
    /// of the parameter the design allows (with the other axis anywhere along its range), a
    /// whole number for a whole-number parameter, and from below to.
    fn typed_end(&self, end: usize, v: f64, params: &Params) -> Result<(f64, f64), EndError> {
        let spec = ParamSpec::find(self.key);
        let unit = spec.map_or("", |s| s.unit);
        let whole = spec.is_some_and(|s| matches!(s.field, Field::Integer { .. }));
        if whole && v.fract() != 0.0 {
            return Err(EndError::NotWhole(
                spec.map_or(self.key.as_str(), |s| s.symbol).to_string(),
            ));
        }
        let (lo, hi) = axis_bounds(params, self.key, self.other)?;
        if !(lo..=hi).contains(&v) {
            let with = self.other.map_or(String::new(), |(k, (a, b))| {
                let sym = ParamSpec::find(k).map_or(k, |s| s.symbol);
                format!(" and {sym} anywhere from {} to {}", fmt(a), fmt(b))
            });
            return Err(EndError::Outside { lo, hi, unit, with });
        }
        let mut r = *self.range;
        if end == 0 {
            r.0 = v;
        } else {
            r.1 = v;
        }
        if r.0 >= r.1 {
            let (name, other, at) = if end == 0 {
                ("to", "below", r.1)
            } else {
                ("from", "above", r.0)
            };
            return Err(EndError::Order {
                other,
                axis: self.name,
                end: name,
                at,
            });
        }
        Ok(r)
    }
}

/// Why a typed end of an axis range is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum EndError {
    /// The parameter (its symbol) takes whole numbers.
    #[error("{0} takes whole numbers")]
    NotWhole(String),
    #[error(transparent)]
    Axis(#[from] AxisError),
    /// Beyond what the design allows (`with`: the other axis, as " and SYMBOL anywhere from A to
    /// B", or empty).
    #[error("allowed {}…{} {unit} with this design{with}", fmt(*.lo), fmt(*.hi))]
    Outside {
        lo: f64,
        hi: f64,
        unit: &'static str,
        with: String,
    },
    /// The end would pass the other end (`other`: "below" or "above" the `end` of the `axis`).
    #[error("not {other} {axis} {end} = {}", fmt(*.at))]
    Order {
        other: &'static str,
        axis: &'static str,
        end: &'static str,
        at: f64,
    },
}

fn fmt(v: f64) -> String {
    super::numfield::format_value(v)
}

/// An axis: its parameter (a combo box of the table's numeric parameters), the two ends of its
/// range as number boxes (applied whole on Enter, refused as typed), the unit, and a reset to
/// the range a new axis starts with; what was refused is said under the row, wrapped.
fn axis_row(
    ui: &mut Ui,
    axis: &mut AxisEdit<'_>,
    params: &Params,
    refused: &mut BTreeMap<String, Refused>,
) {
    let (id, name) = (axis.id, axis.name);
    // Where the refusals are kept, and how they are named.
    let keys = [
        format!("{id} from"),
        format!("{id} to"),
        format!("{id} axis"),
    ];
    let names = [format!("{name} from"), format!("{name} to")];
    ui.horizontal_wrapped(|ui| {
        let label = ui.label(name).id;
        let before = axis.key.clone();
        let mut chosen = before.clone();
        egui::ComboBox::from_id_salt(("axis", id))
            .selected_text(ParamSpec::find(&before).map_or(before.clone(), |s| s.label()))
            .show_ui(ui, |ui| {
                for s in PARAMS.iter().filter(|s| s.is_numeric()) {
                    ui.selectable_value(&mut chosen, s.name(), s.label())
                        .on_hover_text(s.name());
                }
            })
            .response
            .labelled_by(label);
        if chosen != before {
            for k in &keys {
                refused.remove(k);
            }
            if let Some(why) = axis.choose(&chosen, params) {
                refused.insert(keys[2].clone(), Refused::new("", format!("{name}: {why}")));
            }
        }
        let unit = ParamSpec::find(axis.key).map_or("", |s| s.unit);
        for (end, word) in ["from", "to"].into_iter().enumerate() {
            let word_label = ui.label(word).id;
            let key = &keys[end];
            let value = if end == 0 { axis.range.0 } else { axis.range.1 };
            let text = refused
                .get(key)
                .map_or_else(|| fmt(value), |r| r.typed.clone());
            let (b, typed) = number_box(ui, egui::Id::unique(("axis end", key)), &text, 56.0);
            b.labelled_by(label).labelled_by(word_label);
            match typed {
                Some(Typed::Value(v)) => match axis.typed_end(end, v, params) {
                    Ok(r) => {
                        *axis.range = r;
                        refused.remove(key);
                    }
                    Err(why) => {
                        let shown = format!("{} = {}: {why}", names[end], fmt(v));
                        refused.insert(key.clone(), Refused::new(fmt(v), shown));
                    }
                },
                Some(Typed::Refused { text, why }) => {
                    let shown = format!("{} = {why}", names[end]);
                    refused.insert(key.clone(), Refused::new(text, shown));
                }
                None => {}
            }
        }
        ui.label(super::controls::unit_text(unit));
        if ui
            .small_button("reset")
            .on_hover_text(
                "the parameter's exploration range, narrowed to what the design (and the other \
                 axis) allows",
            )
            .clicked()
        {
            for k in &keys {
                refused.remove(k);
            }
            let key = axis.key.clone();
            if let Some(why) = axis.choose(&key, params) {
                refused.insert(keys[2].clone(), Refused::new("", format!("{name}: {why}")));
            }
        }
    });
    for k in &keys {
        if let Some(r) = refused.get(k) {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(r.why.as_str())
                        .color(ui.visuals().error_fg_color)
                        .small(),
                )
                .wrap(),
            );
        }
    }
}

fn save_buttons(ui: &mut Ui, tab: FigureId, dir: &mut String, out: &mut Vec<Command>) {
    ui.label("save as");
    for format in FigureFormat::ALL {
        let name = format!("{}.{}", tab.name(), format.extension());
        let path = std::path::Path::new(dir.trim()).join(&name);
        if ui
            .small_button(format.extension())
            .on_hover_text(format!("write {} (as `peri figures` does)", path.display()))
            .clicked()
        {
            out.push(Command::SaveFigure {
                id: tab,
                format,
                path: path.display().to_string(),
            });
        }
    }
    let label = ui.label("in");
    ui.add(egui::TextEdit::singleline(dir).desired_width(80.0))
        .labelled_by(label.id)
        .on_hover_text("the folder the figure files go into");
}

/// Where the playback is within one expansion, s (the contraction plays it backwards).
fn expansion_time(view: &ViewState, snap: &Snapshot) -> Option<f64> {
    let expansion = snap.timeline.last()?.t_s;
    if view.playback.showing != Showing::Crawl || expansion <= 0.0 {
        return None;
    }
    let cycle = 2.0 * expansion;
    let u = view.playback.t_s % cycle;
    Some(if u <= expansion { u } else { cycle - u })
}

/// The servo angle (the faster servo) of the gait at simulation time `t`, degrees.
fn servo_at(snap: &Snapshot, t: f64) -> f64 {
    let i = snap.timeline.partition_point(|r| r.t_s < t);
    snap.timeline
        .get(i.min(snap.timeline.len().saturating_sub(1)))
        .map_or(0.0, |r| r.left.phi_rad.max(r.right.phi_rad).to_degrees())
}

/// The first time the gait's faster servo reaches `deg`, s.
fn time_at_servo(snap: &Snapshot, deg: f64) -> f64 {
    snap.timeline
        .iter()
        .find(|r| r.left.phi_rad.max(r.right.phi_rad).to_degrees() >= deg)
        .or(snap.timeline.last())
        .map_or(0.0, |r| r.t_s)
}

fn draw(
    ui: &mut Ui,
    fig: &Figure,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    out: &mut Vec<Command>,
) {
    let n = fig.panels.len().max(1);
    view.plots.drawn.truncate(n);
    let height = ui.available_height().max(80.0);
    // A bar chart needs a row of text per bar: where the panel is lower than that, the figure
    // scrolls rather than dropping the names of some bars.
    let needed = fig
        .panels
        .iter()
        .filter(|p| !p.categories.is_empty())
        // The rows, egui_plot's margin of a row or so, the legend and the x axis.
        .map(|p| (p.categories.len() as f32 + 1.5) * CATEGORY_ROW + 70.0)
        .fold(0.0, f32::max);
    if needed > height {
        egui::ScrollArea::vertical()
            .id_salt(("figure", fig.id.name()))
            .show(ui, |ui| panels(ui, fig, needed, view, design, snap, out));
    } else {
        panels(ui, fig, height, view, design, snap, out);
    }
}

/// Height of a bar chart's row, points: room for its name in [`CATEGORY_FONT`].
const CATEGORY_ROW: f32 = 15.0;
const CATEGORY_FONT: f32 = 12.0;

/// The figure's panels side by side, `height` high.
fn panels(
    ui: &mut Ui,
    fig: &Figure,
    height: f32,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    out: &mut Vec<Command>,
) {
    let n = fig.panels.len().max(1);
    let width = ui.available_width();
    ui.horizontal_top(|ui| {
        let gap = ui.spacing().item_spacing.x;
        let each = (width - gap * (n as f32 - 1.0)) / n as f32;
        for (k, panel) in fig.panels.iter().enumerate() {
            // The colour bar and the gap before it (what is wider than the panel would
            // scroll).
            let bar = if panel.heatmap().is_some() {
                56.0 + ui.spacing().item_spacing.x
            } else {
                0.0
            };
            ui.allocate_ui(egui::vec2(each, height), |ui| {
                ui.horizontal_top(|ui| {
                    draw_panel(
                        ui,
                        fig,
                        k,
                        panel,
                        each - bar,
                        height,
                        view,
                        design,
                        snap,
                        out,
                    );
                    if let Some(h) = panel.heatmap() {
                        colour_bar(ui, h, 56.0, height, (fig.id.name(), k));
                    }
                });
            });
        }
    });
}

/// A panel: its legend above the plot, wrapped to its width (over the plot it would hide
/// points: a Pareto front, a bar), then the plot in the height left.
#[allow(clippy::too_many_arguments)]
fn draw_panel(
    ui: &mut Ui,
    fig: &Figure,
    k: usize,
    panel: &Panel,
    width: f32,
    height: f32,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    out: &mut Vec<Command>,
) {
    let layout = egui::Layout::top_down(egui::Align::Min);
    ui.allocate_ui_with_layout(egui::vec2(width, height), layout, |ui| {
        ui.set_width(width);
        let top = ui.cursor().top();
        let entries = legend_entries(panel);
        if !entries.is_empty() {
            legend(ui, &entries);
        }
        let left = (height - (ui.cursor().top() - top)).max(60.0);
        plot_panel(ui, fig, k, panel, width, left, view, design, snap, out);
    });
}

/// What a legend entry is drawn with.
enum Swatch {
    Line(Stroke),
    Marker(Shape, bool),
    Bar,
    VLine,
}

/// The legend of a panel: its series and marks (not a heat map's cells, which the colour bar
/// names), each name once.
fn legend_entries(panel: &Panel) -> Vec<(String, Color32, Swatch)> {
    let mut entries: Vec<(String, Color32, Swatch)> = Vec::new();
    if panel.heatmap().is_some() {
        // A map's cells are what one clicks: the caption names its dots and the cross.
        return entries;
    }
    let series = panel.series.iter().filter_map(|s| {
        let swatch = match &s.item {
            Item::Line { stroke, .. } => Swatch::Line(*stroke),
            Item::Points { shape, filled, .. } => Swatch::Marker(*shape, *filled),
            Item::HBars { .. } => Swatch::Bar,
            Item::Heatmap(_) => return None,
        };
        Some((s.name.clone(), colour(s.colour), swatch))
    });
    let marks = panel.marks.iter().map(|m| {
        let swatch = if m.vertical {
            Swatch::VLine
        } else {
            Swatch::Marker(m.shape(), m.filled())
        };
        (m.label.clone(), colour(m.colour()), swatch)
    });
    for e in series.chain(marks) {
        if !entries.iter().any(|(n, ..)| *n == e.0) {
            entries.push(e);
        }
    }
    entries
}

fn legend(ui: &mut Ui, entries: &[(String, Color32, Swatch)]) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing = egui::vec2(4.0, 0.0);
        for (name, c, swatch) in entries {
            legend_entry(ui, name, *c, swatch);
            ui.add_space(6.0);
        }
    });
}

/// A swatch and its name as one widget, so that the legend wraps between entries (an entry of
/// two widgets laid out in a row of its own would never wrap).
fn legend_entry(ui: &mut Ui, name: &str, c: Color32, swatch: &Swatch) {
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text = ui.visuals().text_color();
    let galley = ui.painter().layout_no_wrap(name.to_owned(), font, text);
    let size = egui::vec2(20.0 + galley.size().x, galley.size().y.max(12.0));
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::hover());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::accesskit::Role::Label, true, name));
    let p = ui.painter();
    let key = egui::Rect::from_min_size(rect.min, egui::vec2(16.0, rect.height()));
    let (mid, r) = (key.center(), 4.0);
    let line = egui::Stroke::new(2.0, c);
    match swatch {
        Swatch::Line(Stroke::Solid) => {
            p.line_segment([key.left_center(), key.right_center()], line);
        }
        Swatch::Line(Stroke::Dashed) => {
            for i in 0..3 {
                let x = key.left() + 6.0 * i as f32;
                p.line_segment([egui::pos2(x, mid.y), egui::pos2(x + 3.5, mid.y)], line);
            }
        }
        Swatch::Bar => {
            let bar = egui::Rect::from_center_size(mid, egui::vec2(12.0, 8.0));
            p.rect_filled(bar, 0.0, c);
        }
        Swatch::VLine => {
            p.line_segment([key.center_top(), key.center_bottom()], line);
        }
        Swatch::Marker(shape, filled) => {
            let fill = if *filled { c } else { Color32::TRANSPARENT };
            let v = egui::vec2;
            let corners = match shape {
                Shape::Circle => {
                    p.circle(mid, r, fill, line);
                    Vec::new()
                }
                Shape::Cross => {
                    p.line_segment([mid + v(-r, -r), mid + v(r, r)], line);
                    p.line_segment([mid + v(-r, r), mid + v(r, -r)], line);
                    Vec::new()
                }
                Shape::Square => vec![v(-r, -r), v(r, -r), v(r, r), v(-r, r)],
                Shape::Diamond => vec![v(0.0, -r), v(r, 0.0), v(0.0, r), v(-r, 0.0)],
                Shape::Triangle => vec![v(0.0, -r), v(r, r), v(-r, r)],
            };
            if !corners.is_empty() {
                let pts = corners.into_iter().map(|d| mid + d).collect();
                p.add(egui::epaint::PathShape::convex_polygon(pts, fill, line));
            }
        }
    }
    let at = egui::pos2(rect.left() + 20.0, rect.center().y - galley.size().y / 2.0);
    p.galley(at, galley, text);
}

/// Grid steps of an axis at 1, 2 or 5 times a power of ten, each a multiple of the next
/// finer one. The labelled (coarsest) step is the finest at least `preferred` points apart if
/// that still labels the axis three times, else the coarsest at least `least` points apart
/// that does (or the finest that far apart): egui_plot's own steps go by tens, which leaves
/// a 0–50 axis a few hundred points wide with its "0" alone. Labels that would touch are
/// dropped by egui_plot all the same.
fn nice_steps(input: egui_plot::GridInput, least: f64, preferred: f64) -> [f64; 3] {
    // `base_step_size` is the value of egui_plot's finest grid spacing, 8 points.
    let per_point = input.base_step_size / 8.0;
    let span = input.bounds.1 - input.bounds.0;
    if !(per_point.is_finite() && per_point > 0.0 && span.is_finite() && span > 0.0) {
        return [1.0; 3];
    }
    let start = 10f64.powf((per_point * least).log10().floor());
    let candidates: Vec<f64> = (0..8)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| m * start * 10f64.powi(k)))
        .filter(|c| *c >= per_point * least * (1.0 - 1e-9))
        .collect();
    let labels = |c: f64| (span / c).floor() as usize;
    let top = candidates
        .iter()
        .copied()
        .find(|c| *c >= per_point * preferred && labels(*c) >= 3)
        .or_else(|| candidates.iter().copied().rev().find(|c| labels(*c) >= 3))
        .unwrap_or_else(|| candidates.first().copied().unwrap_or(1.0));
    // 1 → 0.5, 2 → 1, 5 → 1: the finer steps divide the coarser ones.
    let finer = |s: f64| {
        let m = (s / 10f64.powf(s.log10().floor())).round();
        if m == 5.0 { s / 5.0 } else { s / 2.0 }
    };
    let mid = finer(top);
    [finer(mid), mid, top]
}

/// Points between labels along x: at least 24, preferably 48 (a label is a few digits wide).
fn x_steps(input: egui_plot::GridInput) -> [f64; 3] {
    nice_steps(input, 24.0, 48.0)
}

/// Along y, at least 18, preferably 30 (a label is a line high).
fn y_steps(input: egui_plot::GridInput) -> [f64; 3] {
    nice_steps(input, 18.0, 30.0)
}

/// The labelled step of an axis, from its grid spacer to its tick formatter (egui_plot labels
/// every grid step far enough apart; only the coarsest is labelled here, so that the labels
/// are evenly spaced and do not crowd).
type Labelled = std::rc::Rc<std::cell::Cell<f64>>;

type Spacer = Box<dyn Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark>>;

fn ticked(steps: fn(egui_plot::GridInput) -> [f64; 3], top: &Labelled) -> Spacer {
    let top = top.clone();
    uniform_grid_spacer(move |input| {
        let s = steps(input);
        top.set(s[2]);
        s
    })
}

fn tick_label(mark: egui_plot::GridMark, top: &Labelled) -> String {
    if mark.step_size >= top.get() * (1.0 - 1e-6) {
        tick_text(mark)
    } else {
        String::new()
    }
}

/// A tick label with the decimals its step needs (egui_plot's own drops the one of a step of
/// 0.5 and writes 0.5 as "0"), without trailing zeros.
fn tick_text(mark: egui_plot::GridMark) -> String {
    let step = mark.step_size.abs();
    let decimals = if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        0
    };
    // No "-0" from a value a rounding error below zero.
    let v = if mark.value.abs() < step * 1e-6 {
        0.0
    } else {
        mark.value
    };
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// A grid line and a label at every row of a bar chart.
fn row_steps(_: egui_plot::GridInput) -> [f64; 3] {
    [1.0; 3]
}

#[allow(clippy::too_many_arguments)]
fn plot_panel(
    ui: &mut Ui,
    fig: &Figure,
    k: usize,
    panel: &Panel,
    width: f32,
    height: f32,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    out: &mut Vec<Command>,
) {
    let (bx, by) = panel.bounds();
    let heat = panel.heatmap().cloned();
    let categories = panel.categories.clone();
    let cursor_at = snap.and_then(|s| {
        let t = expansion_time(view, s)?;
        match panel.cursor? {
            Cursor::TimeS => Some(t),
            Cursor::ServoDeg => Some(servo_at(s, t)),
        }
    });
    let y_label = panel.y.label.clone();
    let (x_top, y_top) = (Labelled::default(), Labelled::default());
    let mut plot = Plot::new(("figure", fig.id.name(), k))
        .width(width)
        .height(height)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(bx[0])
        .include_x(bx[1])
        .include_y(by[0])
        .include_y(by[1])
        .x_grid_spacer(ticked(x_steps, &x_top))
        // Labels as close as `x_steps` puts them (egui_plot's 60–80 points leave a narrow
        // panel's axis bare).
        .custom_x_axes(vec![
            AxisHints::new_x()
                .label(panel.x.label.clone())
                .formatter(move |mark, _| tick_label(mark, &x_top))
                .label_spacing(20.0..=24.0),
        ])
        .label_formatter(move |pos| hover_text(pos, heat.as_ref(), &categories));
    if categories_of(panel) {
        let cats = panel.categories.clone();
        // Every row named, in a font that fits the row (the plot is made tall enough).
        let names = AxisHints::new_y()
            .formatter(move |mark, _| {
                let i = mark.value.round();
                if (mark.value - i).abs() < 1e-9 && i >= 0.0 {
                    cats.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_spacing(0.0..=1.0)
            .tick_label_font(egui::FontId::proportional(CATEGORY_FONT));
        plot = plot
            .custom_y_axes(vec![names])
            .y_grid_spacer(uniform_grid_spacer(row_steps));
    } else {
        plot = plot.y_grid_spacer(ticked(y_steps, &y_top));
        let ticks = AxisHints::new_y()
            .label(y_label)
            .formatter(move |mark, _| tick_label(mark, &y_top))
            .label_spacing(16.0..=18.0);
        plot = plot.custom_y_axes(vec![ticks]);
    }
    if panel.equal_aspect {
        plot = plot.data_aspect(1.0);
    }
    if panel.heatmap().is_some() {
        // The map is an image, which egui_plot paints before its grid: no grid over the cells.
        plot = plot.show_grid(false);
    }
    let response = plot.show(ui, |p| {
        for s in &panel.series {
            let c = colour(s.colour);
            match &s.item {
                Item::Line {
                    points,
                    stroke,
                    width,
                } => {
                    let style = match stroke {
                        Stroke::Solid => LineStyle::Solid,
                        Stroke::Dashed => LineStyle::dashed_dense(),
                    };
                    p.line(
                        Line::new(s.name.clone(), PlotPoints::from(points.clone()))
                            .color(c)
                            .width(*width)
                            .style(style),
                    );
                }
                Item::Points {
                    points,
                    shape,
                    radius,
                    filled,
                } => p.points(
                    Points::new(s.name.clone(), PlotPoints::from(points.clone()))
                        .color(c)
                        .shape(marker(*shape))
                        .radius(*radius)
                        .filled(*filled),
                ),
                Item::HBars { bars } => p.bar_chart(
                    BarChart::new(
                        s.name.clone(),
                        bars.iter()
                            .map(|b| {
                                Bar::new(b[1], b[0])
                                    .width(2.0 * crate::figures::BAR_HALF)
                                    .fill(c.gamma_multiply(0.85))
                            })
                            .collect(),
                    )
                    .horizontal()
                    .color(c),
                ),
                Item::Heatmap(h) => heatmap(p, h, &s.name, (fig.id.name(), k)),
            }
        }
        for m in &panel.marks {
            mark(p, m);
        }
        if let Some(x) = cursor_at {
            p.vline(
                VLine::new("playback", x)
                    .color(Color32::from_rgb(200, 0, 120))
                    .width(2.0),
            );
        }
        p.pointer_coordinate()
    });
    let b = response.transform.bounds();
    if view.plots.drawn.len() <= k {
        view.plots.drawn.resize(
            k + 1,
            DrawnPanel {
                frame: egui::Rect::NOTHING,
                x: [0.0; 2],
                y: [0.0; 2],
            },
        );
    }
    view.plots.drawn[k] = DrawnPanel {
        frame: *response.transform.frame(),
        x: [b.min()[0], b.max()[0]],
        y: [b.min()[1], b.max()[1]],
    };
    let r = &response.response;
    if let (Some(pos), Some(pick)) = (response.inner, &panel.pick)
        && r.clicked()
        && let Some(cmd) = picked(pick, panel, pos, &response.transform, r, design)
    {
        out.push(cmd);
    }
    // Dragging along a plot over time (or servo angle) scrubs the playback.
    if let (Some(pos), Some(c), Some(s)) = (response.inner, panel.cursor, snap)
        && (r.dragged() || r.drag_stopped() || (r.clicked() && panel.pick.is_none()))
    {
        let expansion = s.timeline.last().map_or(0.0, |r| r.t_s);
        let t = match c {
            Cursor::TimeS => pos.x,
            Cursor::ServoDeg => time_at_servo(s, pos.x),
        }
        .clamp(0.0, expansion);
        let cycle = 2.0 * expansion;
        let p = &mut view.playback;
        let start = if cycle > 0.0 {
            (p.t_s / cycle).floor() * cycle
        } else {
            0.0
        };
        p.t_s = start + t;
        p.showing = Showing::Crawl;
        p.playing = false;
    }
}

fn categories_of(panel: &Panel) -> bool {
    !panel.categories.is_empty()
}

/// What hovering a point shows: the nearest point's coordinates, or a heat map's cell value.
fn hover_text(
    pos: &egui_plot::HoverPosition<'_>,
    heat: Option<&Heatmap>,
    cats: &[String],
) -> Option<String> {
    use egui_plot::HoverPosition as H;
    let fmt = super::numfield::format_value;
    match pos {
        H::NearDataPoint {
            plot_name,
            position,
            ..
        } if !cats.is_empty() => Some(format!(
            "{plot_name}\n{}: {} %",
            cats.get(position.y.round().max(0.0) as usize)
                .map_or("", |s| s.as_str()),
            fmt(position.x)
        )),
        H::NearDataPoint {
            plot_name,
            position,
            ..
        } if heat.is_none() => Some(format!(
            "{plot_name}\nx = {}, y = {}",
            fmt(position.x),
            fmt(position.y)
        )),
        H::NearDataPoint { position, .. } | H::Elsewhere { position } => {
            let h = heat?;
            let (ix, iy) = h.cell_at(position.x, position.y)?;
            Some(format!(
                "x = {}, y = {}\n{} = {}{}",
                fmt(h.x[ix]),
                fmt(h.y[iy]),
                h.value.label,
                fmt(h.value_at(ix, iy)),
                if h.outlined[iy * h.x.len() + ix] {
                    "\nPareto-optimal"
                } else {
                    ""
                }
            ))
        }
    }
}

/// What a click at `pos` loads.
fn picked(
    pick: &Pick,
    panel: &Panel,
    pos: PlotPoint,
    transform: &egui_plot::PlotTransform,
    r: &egui::Response,
    design: &Design,
) -> Option<Command> {
    let fmt = super::numfield::format_value;
    match pick {
        Pick::Servos => {
            let h = panel.heatmap()?;
            let (ix, iy) = h.cell_at(pos.x, pos.y)?;
            // Near the radius contour's best cycle (within half a cell): its exact angles.
            let (w, hh) = h.cell_size();
            let best = panel.marks.iter().find(|m| {
                m.kind == crate::figures::MarkKind::Stable
                    && (m.at[0] - pos.x).abs() <= w / 2.0
                    && (m.at[1] - pos.y).abs() <= hh / 2.0
            });
            let phi = match best {
                Some(m) => m.at,
                None => [h.x[ix], h.y[iy]],
            };
            Some(Command::LoadDesign {
                params: design.params.clone(),
                phi_deg: phi,
                what: format!(
                    "servo angles φL = {}°, φR = {}° from the turning map",
                    fmt(phi[0]),
                    fmt(phi[1])
                ),
            })
        }
        Pick::Design { x_key, y_key } => {
            let h = panel.heatmap()?;
            let (ix, iy) = h.cell_at(pos.x, pos.y)?;
            let (x, y) = (h.x[ix], h.y[iy]);
            let params = design
                .params
                .with_value(x_key, x)
                .ok()?
                .with_value(y_key, y)
                .ok()?;
            Some(Command::LoadDesign {
                params,
                phi_deg: design.phi_deg,
                what: format!(
                    "{x_key} = {}, {y_key} = {} from the design map",
                    fmt(x),
                    fmt(y)
                ),
            })
        }
        Pick::Sweep {
            key,
            values,
            points,
        } => {
            // The design nearest the click on screen, within a few points.
            let at = r.interact_pointer_pos()?;
            let (i, dist) = points
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let s = transform.position_from_point(&PlotPoint::new(p[0], p[1]));
                    (i, s.distance(at))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))?;
            if dist > 12.0 {
                return None;
            }
            let v = values[i];
            let params = design.params.with_value(key, v).ok()?;
            Some(Command::LoadDesign {
                params,
                phi_deg: design.phi_deg,
                what: format!("{key} = {} from the Pareto plot", fmt(v)),
            })
        }
    }
}

fn marker(s: Shape) -> MarkerShape {
    match s {
        Shape::Circle => MarkerShape::Circle,
        Shape::Square => MarkerShape::Square,
        Shape::Diamond => MarkerShape::Diamond,
        Shape::Cross => MarkerShape::Cross,
        Shape::Triangle => MarkerShape::Up,
    }
}

fn mark(p: &mut egui_plot::PlotUi<'_>, m: &Mark) {
    let c = colour(m.colour());
    if m.vertical {
        p.vline(
            VLine::new(m.label.clone(), m.at[0])
                .color(c)
                .style(LineStyle::dashed_dense())
                .width(1.0),
        );
    } else {
        p.points(
            Points::new(m.label.clone(), PlotPoints::from(vec![m.at]))
                .color(c)
                .shape(marker(m.shape()))
                .radius(if m.kind == crate::figures::MarkKind::Current {
                    7.0
                } else {
                    5.0
                })
                .filled(m.filled()),
        );
    }
}

/// A heat map drawn as one image, a texel per cell, sampled without filtering: two triangles
/// where egui_plot's heat map draws two per cell (a 32 × 32 map is 2048), and the browser's
/// software rasterizer pays for every triangle each frame. The texture is uploaded again only
/// when the colours change.
fn heatmap(p: &mut egui_plot::PlotUi<'_>, h: &Heatmap, name: &str, id: (&str, usize)) {
    let (w, hh) = h.cell_size();
    let (nx, ny) = (h.x.len(), h.y.len());
    if nx == 0 || ny == 0 || h.values.len() != nx * ny {
        return;
    }
    // Image rows run downwards, the map's upwards.
    let pixels = (0..ny)
        .rev()
        .flat_map(|iy| (0..nx).map(move |ix| colour(h.colour(h.value_at(ix, iy)))))
        .collect();
    let texture = p.ctx().load_texture_cached(
        name,
        egui::Id::unique(("heat map", id)),
        egui::ColorImage::new([nx, ny], pixels),
        egui::TextureOptions::NEAREST,
    );
    let centre = PlotPoint::new((h.x[0] + h.x[nx - 1]) / 2.0, (h.y[0] + h.y[ny - 1]) / 2.0);
    let size = egui::vec2((w * nx as f64) as f32, (hh * ny as f64) as f32);
    p.image(PlotImage::new(name, texture.id(), centre, size));
    // The outlined cells (the Pareto-optimal designs).
    for (k, _) in h.outlined.iter().enumerate().filter(|(_, o)| **o) {
        let (x, y) = (h.x[k % h.x.len()], h.y[k / h.x.len()]);
        let (a, b) = (w / 2.0, hh / 2.0);
        p.polygon(
            egui_plot::Polygon::new(
                "Pareto-optimal",
                PlotPoints::from(vec![
                    [x - a, y - b],
                    [x + a, y - b],
                    [x + a, y + b],
                    [x - a, y + b],
                ]),
            )
            .stroke(egui::Stroke::new(2.0, Color32::BLACK))
            .fill_color(Color32::TRANSPARENT),
        );
    }
}

/// The colour bar of a heat map, from the definition's steps, with its range and unit. The
/// steps are the texels of one image, as the map's cells are (see [`heatmap`]).
fn colour_bar(ui: &mut Ui, h: &Heatmap, width: f32, height: f32, id: (&str, usize)) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, height), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let steps = h.colour_bar(48);
    let top = rect.top() + 28.0;
    let bottom = rect.bottom() - 40.0;
    let bar = egui::Rect::from_min_max(
        egui::pos2(rect.left() + 4.0, top),
        egui::pos2(rect.left() + 18.0, bottom.max(top + 10.0)),
    );
    // The high end at the top.
    let pixels = steps.iter().rev().map(|(_, c)| colour(*c)).collect();
    let texture = ui.ctx().load_texture_cached(
        "colour bar",
        egui::Id::unique(("colour bar", id)),
        egui::ColorImage::new([1, steps.len()], pixels),
        egui::TextureOptions::NEAREST,
    );
    let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    painter.image(texture.id(), bar, uv, Color32::WHITE);
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(11.0);
    // About three significant digits: the bar is narrow.
    let fmt = |v: f64| {
        let a = v.abs();
        if a != 0.0 && !(1e-3..1e5).contains(&a) {
            format!("{v:.1e}")
        } else if a >= 100.0 {
            format!("{v:.0}")
        } else if a >= 10.0 {
            format!("{v:.1}")
        } else {
            format!("{v:.2}")
        }
    };
    let labels = [
        (bar.right_top() + egui::vec2(3.0, 0.0), fmt(h.range.1)),
        (bar.right_bottom() + egui::vec2(3.0, 0.0), fmt(h.range.0)),
        (
            rect.left_top() + egui::vec2(2.0, 12.0),
            h.value.unit().to_string(),
        ),
    ];
    for (at, label) in labels {
        painter.text(at, egui::Align2::LEFT_CENTER, label, font.clone(), text);
    }
}
