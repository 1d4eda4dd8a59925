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
use super::playback::Showing;
use super::state::{Design, ViewState};
use crate::figures::build::COARSE_MAP;
use crate::figures::{
    Corner, Cursor, Figure, FigureId, Heatmap, Item, Mark, Panel, Pick, Rgb, Shape, Stroke,
};
use crate::model::params::{PARAMS, ParamSpec};
use crate::sim::{FigureProgress, FigureSnapshot, Snapshot};
use egui::{Color32, Ui};
use egui_plot::{
    Bar, BarChart, Legend, Line, LineStyle, MarkerShape, Plot, PlotImage, PlotPoint, PlotPoints,
    Points, VLine,
};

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
    out: &mut Vec<Command>,
) {
    contents(ui, view, design, snap, (figure, progress), out);
    let rest = ui.available_size();
    if rest.y > 0.0 {
        ui.allocate_space(egui::vec2(0.0, rest.y));
    }
}

fn contents(
    ui: &mut Ui,
    view: &mut ViewState,
    design: &Design,
    snap: Option<&Snapshot>,
    (figure, progress): (Option<&FigureSnapshot>, Option<FigureProgress>),
    out: &mut Vec<Command>,
) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 2.0;
        for id in FigureId::ALL {
            ui.selectable_value(&mut view.plots.tab, id, id.short())
                .on_hover_text(format!("{} (file name {})", id.short(), id.name()));
        }
    });
    let tab = view.plots.tab;
    ui.horizontal(|ui| {
        save_buttons(ui, tab, &mut view.plots.save_dir, out);
        ui.separator();
        settings(ui, view, design);
    });
    let shown = figure.filter(|f| f.id == tab);
    // The designs the pass under way has evaluated (a sweep, a map): it is redrawn as they
    // come in.
    let designs = progress
        .filter(|p| p.id == tab && p.total > 0 && shown.is_none_or(|f| f.version <= p.version))
        .map(|p| {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
            (p.done, p.total)
        });
    let Some(f) = shown else {
        match designs {
            Some((done, total)) => {
                ui.add(
                    egui::ProgressBar::new(done as f32 / total as f32)
                        .desired_width(240.0)
                        .text(format!("computing… {done} of {total} designs")),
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
        let done = designs.map_or(String::new(), |(d, t)| format!(" ({d} of {t} designs)"));
        caption = format!(
            "coarse first pass ({COARSE_MAP} per axis or fewer designs), refining{done}… {caption}"
        );
    }
    ui.add(egui::Label::new(egui::RichText::new(caption).small()).truncate())
        .on_hover_text(&fig.caption);
    draw(ui, fig, view, design, snap, out);
}

/// The sweep or map axes of the figure shown, chosen from the parameter table.
fn settings(ui: &mut Ui, view: &mut ViewState, design: &Design) {
    let tab = view.plots.tab;
    let p = &mut view.plots;
    let pick = |ui: &mut Ui, id: &str, key: &mut String, range: &mut (f64, f64)| {
        let before = key.clone();
        egui::ComboBox::from_id_salt(id)
            .selected_text(ParamSpec::find(key).map_or(key.clone(), |s| s.label()))
            .show_ui(ui, |ui| {
                for s in PARAMS.iter().filter(|s| s.is_numeric()) {
                    ui.selectable_value(key, s.name(), s.label())
                        .on_hover_text(s.name());
                }
            });
        if *key != before
            && let Some((lo, hi)) = ParamSpec::find(key).and_then(|s| s.bounds(&design.params))
        {
            // A new axis spans the parameter's whole allowed range.
            *range = (lo, hi);
        }
        ui.label(format!(
            "{}…{}",
            super::numfield::format_value(range.0),
            super::numfield::format_value(range.1)
        ));
    };
    match tab {
        FigureId::ParetoBellows | FigureId::ParetoFriction => {
            let (id, sweep) = if tab == FigureId::ParetoBellows {
                ("sweep b", &mut p.bellows_sweep)
            } else {
                ("sweep f", &mut p.friction_sweep)
            };
            ui.label("sweep");
            pick(ui, id, &mut sweep.key, &mut sweep.range);
        }
        FigureId::DesignMap => {
            ui.label("x");
            pick(ui, "map x", &mut p.map.x_key, &mut p.map.x_range);
            ui.label("y");
            pick(ui, "map y", &mut p.map.y_key, &mut p.map.y_range);
        }
        _ => {}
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
    ui.label("in");
    ui.add(egui::TextEdit::singleline(dir).desired_width(80.0))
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
    let width = ui.available_width();
    let height = ui.available_height().max(80.0);
    ui.horizontal_top(|ui| {
        let each = (width - 8.0 * (n as f32 - 1.0)) / n as f32;
        for (k, panel) in fig.panels.iter().enumerate() {
            let bar = if panel.heatmap().is_some() { 56.0 } else { 0.0 };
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
                        colour_bar(ui, h, bar, height, (fig.id.name(), k));
                    }
                });
            });
        }
    });
}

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
    let (bx, by) = panel.bounds();
    let corner = match panel.legend {
        Corner::UpperLeft => egui_plot::Corner::LeftTop,
        Corner::UpperRight => egui_plot::Corner::RightTop,
        Corner::LowerLeft => egui_plot::Corner::LeftBottom,
        Corner::LowerRight => egui_plot::Corner::RightBottom,
    };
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
    let mut plot = Plot::new(("figure", fig.id.name(), k))
        .width(width)
        .height(height)
        .x_axis_label(panel.x.label.clone())
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(bx[0])
        .include_x(bx[1])
        .include_y(by[0])
        .include_y(by[1])
        .label_formatter(move |pos| hover_text(pos, heat.as_ref(), &categories));
    if categories_of(panel) {
        let cats = panel.categories.clone();
        plot = plot.y_axis_formatter(move |mark, _| {
            let i = mark.value.round();
            if (mark.value - i).abs() < 1e-9 && i >= 0.0 {
                cats.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        });
    } else {
        plot = plot.y_axis_label(y_label);
    }
    if panel.equal_aspect {
        plot = plot.data_aspect(1.0);
    }
    // A map's cells are what one clicks: no legend over them (the caption names the dots and
    // the cross, the colour bar the values).
    if panel.heatmap().is_none() {
        plot = plot.legend(Legend::default().position(corner).background_alpha(0.8));
    } else {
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
        view.plots
            .drawn
            .resize(k + 1, (egui::Rect::NOTHING, [0.0; 2], [0.0; 2]));
    }
    view.plots.drawn[k] = (
        *response.transform.frame(),
        [b.min()[0], b.max()[0]],
        [b.min()[1], b.max()[1]],
    );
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
            let phi = [h.x[ix], h.y[iy]];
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
