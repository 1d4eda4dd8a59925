//! The file backend: a [`Figure`] drawn by plotters as SVG or PNG. It only translates — series
//! to paths and markers, heat maps to rectangles, the colour bar from
//! [`Heatmap::colour_bar`] — and uses egui's embedded font, so it needs no system fonts.

use super::{BAR_HALF, Corner, Figure, Heatmap, Item, Mark, Panel, Rgb, Shape, Stroke};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::sync::Once;

/// The font family the figures use (egui's embedded Ubuntu Light, registered once).
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is a valid TrueType file; should it ever fail to load, text
        // drawing reports the error instead of panicking.
        // In a browser (wasm32) plotters measures text with the page's fonts and cannot
        // rasterise it: there is nothing to register, and PNG figures with text are refused.
        #[cfg(not(target_arch = "wasm32"))]
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Smallest and largest image size, px per side.
pub const MIN_SIZE: u32 = 200;
pub const MAX_SIZE: u32 = crate::render::headless::MAX_SIDE;

/// The default size of a figure: 620 px per panel side by side, 500 px high.
pub fn default_size(fig: &Figure) -> (u32, u32) {
    (620 * fig.panels.len().max(1) as u32, 500)
}

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// plotters refused to draw (its error, as text: its type depends on the backend).
    #[error("{0}")]
    Plot(String),
    #[error("PNG figures are drawn by the desktop build; in the browser save SVG")]
    PngInBrowser,
    #[error("{0}")]
    Encode(#[from] image::ImageError),
}

/// The figure as an SVG document.
pub fn svg(fig: &Figure, size: (u32, u32)) -> Result<String, DrawError> {
    register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        draw(&root, fig)?;
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The figure as a PNG image.
pub fn png(fig: &Figure, size: (u32, u32)) -> Result<Vec<u8>, DrawError> {
    // plotters' text on wasm32 can only be measured, not drawn: it would panic.
    if cfg!(target_arch = "wasm32") {
        return Err(DrawError::PngInBrowser);
    }
    register_font();
    let (w, h) = size;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root, fig)?;
        root.present().map_err(err)?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png).write_image(
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(png)
}

use image::ImageEncoder;

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn err<E: std::fmt::Display>(e: E) -> DrawError {
    DrawError::Plot(e.to_string())
}

/// Splits text into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split(' ') {
        let last = lines.last_mut().expect("never empty");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), DrawError> {
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let title = TextStyle::from((FONT, 20).into_font()).color(&BLACK);
    root.draw_text(&fig.title, &title, (12, 8)).map_err(err)?;
    let lines = wrap(&fig.caption, (w as usize / 8).max(20));
    let caption_h = 18 * lines.len() as u32 + 8;
    let (_, below_title) = root.split_vertically(36);
    let (body, foot) =
        below_title.split_vertically(below_title.dim_in_pixel().1.saturating_sub(caption_h));
    let small = TextStyle::from((FONT, 14).into_font()).color(&RGBColor(60, 60, 60));
    for (i, line) in lines.iter().enumerate() {
        foot.draw_text(line, &small, (12, 4 + 18 * i as i32))
            .map_err(err)?;
    }
    let areas = body.split_evenly((1, fig.panels.len().max(1)));
    for (panel, area) in fig.panels.iter().zip(&areas) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

/// Widens one of the ranges so that a unit spans the same number of pixels along x and y.
fn equalise(x: &mut [f64; 2], y: &mut [f64; 2], px: (f64, f64)) {
    let (sx, sy) = ((x[1] - x[0]) / px.0, (y[1] - y[0]) / px.1);
    if sx > sy {
        let grow = (sx * px.1 - (y[1] - y[0])) / 2.0;
        *y = [y[0] - grow, y[1] + grow];
    } else {
        let grow = (sy * px.0 - (x[1] - x[0])) / 2.0;
        *x = [x[0] - grow, x[1] + grow];
    }
}

fn pad(r: [f64; 2], fixed: bool) -> [f64; 2] {
    if fixed {
        return r;
    }
    let m = (r[1] - r[0]) * 0.04;
    [r[0] - m, r[1] + m]
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawError> {
    let heat = panel.heatmap();
    let (plot_area, bar_area) = match heat {
        Some(_) => {
            let (w, _) = area.dim_in_pixel();
            let (a, b) = area.split_horizontally(w.saturating_sub(90));
            (a, Some(b))
        }
        None => (area.clone(), None),
    };
    let (bx, by) = panel.bounds();
    let mut x = pad(bx, panel.x.range.is_some() || heat.is_some());
    let mut y = pad(by, panel.y.range.is_some() || heat.is_some());
    let cats = !panel.categories.is_empty();
    let y_label_w = if cats { 190 } else { 70 };
    let (pw, ph) = plot_area.dim_in_pixel();
    if panel.equal_aspect {
        equalise(
            &mut x,
            &mut y,
            (
                (pw as f64 - y_label_w as f64 - 20.0).max(10.0),
                (ph as f64 - 80.0).max(10.0),
            ),
        );
    }
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(&panel.title, (FONT, 16))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(y_label_w)
        .build_cartesian_2d(x[0]..x[1], y[0]..y[1])
        .map_err(err)?;
    let no_labels = |_: &f64| String::new();
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&panel.x.label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235));
    if cats {
        mesh.y_label_formatter(&no_labels).disable_y_mesh();
    } else {
        mesh.y_desc(&panel.y.label);
    }
    mesh.draw().map_err(err)?;
    if cats {
        let style = TextStyle::from((FONT, 13).into_font()).color(&BLACK).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Right,
                plotters::style::text_anchor::VPos::Center,
            ),
        );
        for (i, name) in panel.categories.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(x[0], i as f64));
            let (ax, ay) = plot_area.get_base_pixel();
            plot_area
                .draw_text(name, &style, (px - ax - 6, py - ay))
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, y[0]), (0.0, y[1])],
                BLACK.stroke_width(1),
            )))
            .map_err(err)?;
    }
    let mut labelled = false;
    for s in &panel.series {
        let colour = rgb(s.colour);
        match &s.item {
            Item::Heatmap(h) => draw_heatmap(&mut chart, h)?,
            Item::Line {
                points,
                stroke,
                width,
            } => {
                let style = colour.stroke_width(*width as u32);
                let pts: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
                let anno = match stroke {
                    Stroke::Solid => chart
                        .draw_series(std::iter::once(PathElement::new(pts, style)))
                        .map_err(err)?,
                    Stroke::Dashed => chart
                        .draw_series(std::iter::once(DashedPathElement::new(pts, 7, 5, style)))
                        .map_err(err)?,
                };
                let dashed = *stroke == Stroke::Dashed;
                anno.label(&s.name).legend(move |(x, y)| {
                    if dashed {
                        PathElement::new(vec![(x, y), (x + 7, y)], colour.stroke_width(2))
                    } else {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    }
                });
                labelled = true;
            }
            Item::Points {
                points,
                shape,
                radius,
                filled,
            } => {
                draw_markers(
                    &mut chart,
                    points,
                    *shape,
                    *radius,
                    colour,
                    *filled,
                    Some(&s.name),
                )?;
                labelled = true;
            }
            Item::HBars { bars } => {
                let anno = chart
                    .draw_series(bars.iter().map(|b| {
                        Rectangle::new(
                            [(0.0, b[1] - BAR_HALF), (b[0], b[1] + BAR_HALF)],
                            colour.mix(0.8).filled(),
                        )
                    }))
                    .map_err(err)?;
                anno.label(&s.name).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                });
                labelled = true;
            }
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for m in &panel.marks {
        let first = !seen.contains(&m.label.as_str());
        if first {
            seen.push(&m.label);
        }
        draw_mark(&mut chart, m, y, first)?;
        labelled |= first;
    }
    if labelled {
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .position(match panel.legend {
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .draw()
            .map_err(err)?;
    }
    if let (Some(h), Some(bar)) = (heat, bar_area) {
        draw_colour_bar(&bar, h)?;
    }
    Ok(())
}

type Chart<'a, 'b, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_heatmap<DB: DrawingBackend>(
    chart: &mut Chart<'_, '_, DB>,
    h: &Heatmap,
) -> Result<(), DrawError> {
    let (w, hh) = h.cell_size();
    let cells =
        h.y.iter()
            .enumerate()
            .flat_map(|(iy, &y)| h.x.iter().enumerate().map(move |(ix, &x)| (ix, iy, x, y)));
    chart
        .draw_series(cells.clone().map(|(ix, iy, x, y)| {
            Rectangle::new(
                [(x - w / 2.0, y - hh / 2.0), (x + w / 2.0, y + hh / 2.0)],
                rgb(h.colour(h.value_at(ix, iy))).filled(),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(
            cells
                .filter(|&(ix, iy, _, _)| h.outlined[iy * h.x.len() + ix])
                .map(|(_, _, x, y)| {
                    Rectangle::new(
                        [(x - w / 2.0, y - hh / 2.0), (x + w / 2.0, y + hh / 2.0)],
                        BLACK.stroke_width(2),
                    )
                }),
        )
        .map_err(err)?;
    Ok(())
}

fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Heatmap,
) -> Result<(), DrawError> {
    let (lo, hi) = h.range;
    let steps = h.colour_bar(64);
    let dv = (hi - lo) / steps.len() as f64;
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(55)
        .margin_right(4)
        .y_label_area_size(0)
        .right_y_label_area_size(52)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?
        .set_secondary_coord(0.0..1.0, lo..hi);
    chart
        .draw_series(steps.iter().map(|&(v, c)| {
            Rectangle::new([(0.0, v - dv / 2.0), (1.0, v + dv / 2.0)], rgb(c).filled())
        }))
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .label_style((FONT, 12))
        .y_labels(6)
        .draw()
        .map_err(err)?;
    let style = TextStyle::from((FONT, 12).into_font()).color(&BLACK);
    // Only the unit fits above the bar; the panel's title names the quantity.
    area.draw_text(h.value.unit(), &style, (4, 22))
        .map_err(err)?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, '_, DB>,
    points: &[[f64; 2]],
    shape: Shape,
    radius: f32,
    colour: RGBColor,
    filled: bool,
    label: Option<&str>,
) -> Result<(), DrawError> {
    let r = radius.round().max(1.0) as i32;
    let style = if filled {
        colour.filled()
    } else {
        colour.stroke_width(2)
    };
    let at = points.iter().map(|p| (p[0], p[1]));
    // Corners of the polygon shapes, in pixels around the point.
    let corners: Vec<(i32, i32)> = match shape {
        Shape::Square => vec![(-r, -r), (r, -r), (r, r), (-r, r)],
        Shape::Diamond => vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)],
        Shape::Triangle => vec![(0, -r - 1), (r + 1, r), (-r - 1, r)],
        Shape::Circle | Shape::Cross => Vec::new(),
    };
    let anno = match shape {
        Shape::Circle => chart
            .draw_series(at.map(|p| EmptyElement::at(p) + Circle::new((0, 0), r, style)))
            .map_err(err)?,
        Shape::Cross => {
            let s = colour.stroke_width(2);
            let d = r + 1;
            chart
                .draw_series(at.map(|p| {
                    EmptyElement::at(p)
                        + PathElement::new(vec![(-d, -d), (d, d)], s)
                        + PathElement::new(vec![(-d, d), (d, -d)], s)
                }))
                .map_err(err)?
        }
        _ if filled => chart
            .draw_series(at.map(|p| EmptyElement::at(p) + Polygon::new(corners.clone(), style)))
            .map_err(err)?,
        _ => {
            let mut closed = corners.clone();
            closed.push(corners[0]);
            chart
                .draw_series(
                    at.map(|p| EmptyElement::at(p) + PathElement::new(closed.clone(), style)),
                )
                .map_err(err)?
        }
    };
    if let Some(name) = label {
        let d = r.min(5);
        anno.label(name).legend(move |(x, y)| {
            let (x, y) = (x + 9, y);
            let path = match shape {
                Shape::Cross => vec![
                    (x - d, y - d),
                    (x + d, y + d),
                    (x, y),
                    (x - d, y + d),
                    (x + d, y - d),
                ],
                Shape::Square => vec![
                    (x - d, y - d),
                    (x + d, y - d),
                    (x + d, y + d),
                    (x - d, y + d),
                    (x - d, y - d),
                ],
                Shape::Diamond => vec![(x, y - d), (x + d, y), (x, y + d), (x - d, y), (x, y - d)],
                Shape::Triangle => vec![(x, y - d), (x + d, y + d), (x - d, y + d), (x, y - d)],
                Shape::Circle => (0..=12)
                    .map(|i| {
                        let a = i as f64 * std::f64::consts::TAU / 12.0;
                        (
                            x + (d as f64 * a.cos()).round() as i32,
                            y + (d as f64 * a.sin()).round() as i32,
                        )
                    })
                    .collect(),
            };
            PathElement::new(
                path,
                ShapeStyle {
                    color: colour.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                },
            )
        });
    }
    Ok(())
}

fn draw_mark<DB: DrawingBackend>(
    chart: &mut Chart<'_, '_, DB>,
    m: &Mark,
    y: [f64; 2],
    legend: bool,
) -> Result<(), DrawError> {
    let colour = rgb(m.colour());
    if m.vertical {
        let anno = chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(m.at[0], y[0]), (m.at[0], y[1])],
                4,
                4,
                colour.stroke_width(1),
            )))
            .map_err(err)?;
        if legend {
            anno.label(&m.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(1))
            });
        }
        return Ok(());
    }
    let radius = if m.kind == super::MarkKind::Current {
        6.0
    } else {
        5.0
    };
    draw_markers(
        chart,
        &[m.at],
        m.shape(),
        radius,
        colour,
        m.filled(),
        legend.then_some(m.label.as_str()),
    )
}
