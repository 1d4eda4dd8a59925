//! The crease pattern as an SVG sheet at true scale (1 user unit = 1 mm), in one of two
//! palettes. Written as plain text: a handful of element kinds, with exact control over what
//! Origami Simulator reads (lines only as creases; no groups, symbols or clip paths in its
//! palette), which an SVG library would not give.

use super::pattern::{Assignment, Pattern};
use crate::model::kresling::Kresling;
use glam::DVec2;
use std::fmt::Write;

/// Line colours and styles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Palette {
    /// Origami Simulator's convention: mountain #ff0000, valley #0000ff, border #000000,
    /// flat crease #ffff00, fold angle as stroke opacity (1 = 180°), every crease a <line>, no
    /// groups; one sheet at true size, to import. Its 10 mm scale bar is an <ellipse> and a
    /// <text>, which Origami Simulator's importer ignores (it reads lines, paths, rectangles,
    /// polygons and polylines)
    OrigamiSimulator,
    /// For printing or a laser cutter: dash-dot mountains, dashed valleys, solid cuts, cut and
    /// score lines on separate layers, a legend and labels, laid out on sheets of --paper
    Print,
}

/// Origami Simulator's stroke colours (it reads these exactly).
pub mod strokes {
    pub const MOUNTAIN: &str = "#ff0000";
    pub const VALLEY: &str = "#0000ff";
    pub const BORDER: &str = "#000000";
    pub const CUT: &str = "#00ff00";
    pub const FACET: &str = "#ffff00";
    pub const HINGE: &str = "#ff00ff";
    /// Every stroke the Origami Simulator palette may use.
    pub const ALL: [&str; 6] = [MOUNTAIN, VALLEY, BORDER, CUT, FACET, HINGE];
}

/// Margin around the drawing, and the scale bar's length, mm.
pub(super) const MARGIN: f64 = 10.0;
pub(super) const SCALE_MM: f64 = 10.0;
/// Text size, mm.
pub(super) const FONT: f64 = 3.0;

/// Origami Simulator's default vertex merge tolerance, in SVG user units: on import it merges
/// every two line ends closer than this.
pub const SIMULATOR_MERGE: f64 = 3.0;

/// A number for the file: 4 decimals (0.1 µm), no trailing zeros.
pub(super) fn num(v: f64) -> String {
    let s = format!("{:.4}", v + 0.0);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Escapes text for XML.
pub(super) fn text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Where a sheet fitted to a pattern puts it: the pattern point at the sheet's left edge
/// (x0) and top (y1), and the sheet's size, mm.
struct Canvas {
    x0: f64,
    y1: f64,
    w: f64,
    h: f64,
}

impl Canvas {
    fn new(pattern: &Pattern, print: bool) -> Canvas {
        let (lo, hi) = pattern.bounds();
        let legend_lines = if print { 5.0 } else { 0.0 };
        let label_room = if print { 6.0 } else { 0.0 };
        let x0 = lo.x - MARGIN;
        let label_width = if print { 24.0 } else { 0.0 };
        let x1 = (hi.x + label_width + MARGIN).max(x0 + 130.0);
        let y0 = lo.y - MARGIN - 6.0;
        let y1 = hi.y + label_room + legend_lines * FONT * 1.6 + MARGIN;
        Canvas {
            x0,
            y1,
            w: x1 - x0,
            h: y1 - y0,
        }
    }

    /// A pattern point (y up) as the sheet writes it (y down).
    fn at(&self, p: DVec2) -> (String, String) {
        (num(p.x - self.x0), num(self.y1 - p.y))
    }
}

/// Where the sheet of [`write`] in Origami Simulator's palette has two distinct line ends
/// closer than [`SIMULATOR_MERGE`] (as written, in user units): its importer would merge them,
/// and the glue tab or panel there would be lost. In words: how close, where, on which piece,
/// and how many such pairs there are; `None` if there are none.
pub fn merge_warning(pattern: &Pattern) -> Option<String> {
    let canvas = Canvas::new(pattern, false);
    // The points as written, rounded as the file rounds them.
    let written: Vec<(DVec2, (String, String))> = pattern
        .vertices
        .iter()
        .map(|&p| {
            let (x, y) = canvas.at(p);
            let v = DVec2::new(x.parse().unwrap_or(f64::NAN), y.parse().unwrap_or(f64::NAN));
            (v, (x, y))
        })
        .collect();
    let mut closest: Option<(f64, usize, usize)> = None;
    let mut pairs = 0;
    for (i, (p, _)) in written.iter().enumerate() {
        for (j, (q, _)) in written.iter().enumerate().skip(i + 1) {
            let d = p.distance(*q);
            // The same point written twice is one vertex to any reader.
            if d > 0.0 && d < SIMULATOR_MERGE {
                pairs += 1;
                if closest.is_none_or(|(best, _, _)| d < best) {
                    closest = Some((d, i, j));
                }
            }
        }
    }
    let (d, i, j) = closest?;
    let piece = |v: usize| {
        pattern
            .pieces
            .iter()
            .find(|p| (p.first_vertex..p.end_vertex).contains(&v))
            .map_or("the pattern", |p| p.title.as_str())
    };
    let (a, b) = (&written[i].1, &written[j].1);
    let others = match pairs {
        1 => String::new(),
        n => format!(" (the closest of {n} such pairs)"),
    };
    Some(format!(
        "two line ends are {d:.3} units apart, at ({}, {}) and ({}, {}) in SVG units (1 = 1 mm, \
         y down from the top left), on {}{others}: Origami Simulator merges vertices closer \
         than {} units on import (its default vertex tolerance), which loses the glue tab or \
         panel there",
        a.0,
        a.1,
        b.0,
        b.1,
        piece(i),
        SIMULATOR_MERGE
    ))
}

/// The sheet as SVG text, sized to the pattern. `description` goes into the file's title
/// (what design and pose).
pub fn write(pattern: &Pattern, cell: &Kresling, palette: Palette, description: &str) -> String {
    let print = palette == Palette::Print;
    let (lo, _) = pattern.bounds();
    let canvas = Canvas::new(pattern, print);
    let (w, h, y1) = (canvas.w, canvas.h, canvas.y1);
    // Pattern (y up) → sheet (y down).
    let at = |p: DVec2| canvas.at(p);
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg"{} width="{}mm" height="{}mm" viewBox="0 0 {} {}">"#,
        if print {
            r#" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape""#
        } else {
            ""
        },
        num(w),
        num(h),
        num(w),
        num(h)
    );
    let _ = writeln!(
        s,
        "<title>Kresling crease pattern: {}</title>",
        text(description)
    );
    let _ = writeln!(
        s,
        "<!-- Peri Studio crease pattern, 1 unit = 1 mm. Short diagonal a0 = {} mm, long \
         diagonal b0 = {} mm, polygon edge c = {} mm. Seen from the side that ends up outside \
         the tower. -->",
        num(cell.a0_mm),
        num(cell.b0_mm),
        num(cell.edge_mm())
    );
    let line = |s: &mut String, e: &super::pattern::Edge, attrs: &str| {
        let (ax, ay) = at(pattern.vertices[e.v[0]]);
        let (bx, by) = at(pattern.vertices[e.v[1]]);
        let _ = writeln!(
            s,
            r#"<line x1="{ax}" y1="{ay}" x2="{bx}" y2="{by}" {attrs}/>"#
        );
    };
    if print {
        let layer = |s: &mut String, id: &str| {
            let _ = writeln!(
                s,
                r#"<g id="{id}" inkscape:groupmode="layer" inkscape:label="{id}">"#
            );
        };
        layer(&mut s, "cut");
        for e in pattern
            .edges
            .iter()
            .filter(|e| e.assignment == Assignment::Border)
        {
            line(&mut s, e, &print_style(Assignment::Border));
        }
        let _ = writeln!(s, "</g>");
        layer(&mut s, "score");
        for e in pattern
            .edges
            .iter()
            .filter(|e| e.assignment != Assignment::Border)
        {
            line(&mut s, e, &print_style(e.assignment));
        }
        let _ = writeln!(s, "</g>");
        layer(&mut s, "notes");
        for piece in &pattern.pieces {
            let (x, y) = at(DVec2::new(piece.min.x, piece.max.y + 2.0));
            let _ = writeln!(
                s,
                r#"<text x="{x}" y="{y}" font-family="sans-serif" font-size="{}">{}</text>"#,
                num(FONT),
                text(&piece.title)
            );
        }
        for (p, label) in &pattern.labels {
            let (x, y) = at(*p);
            let _ = writeln!(
                s,
                r#"<text x="{x}" y="{y}" font-family="sans-serif" font-size="2.5">{}</text>"#,
                text(label)
            );
        }
        legend(&mut s, cell, DVec2::new(lo.x, y1 - MARGIN), &at);
        scale_bar(&mut s, DVec2::new(lo.x, lo.y - 8.0), print, &at);
        let _ = writeln!(s, "</g>");
    } else {
        for e in &pattern.edges {
            let (stroke, opacity) = match e.assignment {
                Assignment::Mountain => (strokes::MOUNTAIN, e.fold_deg.abs() / 180.0),
                Assignment::Valley => (strokes::VALLEY, e.fold_deg.abs() / 180.0),
                Assignment::Flat => (strokes::FACET, 1.0),
                Assignment::Border => (strokes::BORDER, 1.0),
            };
            let attrs = format!(
                r#"stroke="{stroke}" stroke-opacity="{}" stroke-width="0.2" fill="none""#,
                num(opacity)
            );
            line(&mut s, e, &attrs);
        }
        scale_bar(&mut s, DVec2::new(lo.x, lo.y - 8.0), print, &at);
    }
    let _ = writeln!(s, "</svg>");
    s
}

/// The print palette's style of a line.
pub(super) fn print_style(a: Assignment) -> String {
    let (stroke, dash) = match a {
        Assignment::Border => ("#000000", None),
        Assignment::Mountain => ("#c00000", Some("3 1 0.6 1")),
        Assignment::Valley => ("#0040c0", Some("2 1")),
        Assignment::Flat => ("#808080", Some("0.5 1")),
    };
    let dash = dash.map_or(String::new(), |d| format!(r#" stroke-dasharray="{d}""#));
    format!(r#"stroke="{stroke}" stroke-width="0.25" fill="none"{dash}"#)
}

/// Lines of the legend (print palette), each `FONT * 1.6` below the one before.
pub(super) const LEGEND_LINES: usize = 5;

/// The legend (print palette), its first line at `top` (pattern coordinates).
pub(super) fn legend(
    s: &mut String,
    cell: &Kresling,
    top: DVec2,
    at: &impl Fn(DVec2) -> (String, String),
) {
    let rows = [
        (
            Some(Assignment::Mountain),
            format!("mountain fold: short diagonal a0 = {} mm", num(cell.a0_mm)),
        ),
        (
            Some(Assignment::Valley),
            format!("valley fold: long diagonal b0 = {} mm", num(cell.b0_mm)),
        ),
        (
            Some(Assignment::Border),
            format!(
                "cut: outline and glue tabs (polygon edge c = {} mm)",
                num(cell.edge_mm())
            ),
        ),
        (
            None,
            "printed side outward; glue each tab under the first panel of its row".to_string(),
        ),
        (
            None,
            "row lines between cells: mountain or valley as drawn".to_string(),
        ),
    ];
    for (k, (style, label)) in rows.iter().enumerate() {
        let y = top.y - k as f64 * FONT * 1.6;
        if let Some(a) = style {
            let (ax, ay) = at(DVec2::new(top.x, y + 0.3 * FONT));
            let (bx, _) = at(DVec2::new(top.x + 12.0, y));
            let _ = writeln!(
                s,
                r#"<line x1="{ax}" y1="{ay}" x2="{bx}" y2="{ay}" {}/>"#,
                print_style(*a)
            );
        }
        let (tx, ty) = at(DVec2::new(top.x + 15.0, y));
        let _ = writeln!(
            s,
            r#"<text x="{tx}" y="{ty}" font-family="sans-serif" font-size="{}">{}</text>"#,
            num(FONT),
            text(label)
        );
    }
}

/// A 10 mm scale bar starting at `o` (pattern coordinates). In the Origami Simulator palette it
/// is a filled ellipse exactly 10 mm long, an element that tool does not read as a line.
pub(super) fn scale_bar(
    s: &mut String,
    o: DVec2,
    print: bool,
    at: &impl Fn(DVec2) -> (String, String),
) {
    let (tx, ty) = at(o + DVec2::new(SCALE_MM + 2.0, -0.5));
    if print {
        let (x, y) = at(o + DVec2::new(0.0, 0.5));
        let _ = writeln!(
            s,
            r##"<rect x="{x}" y="{y}" width="{}" height="1" fill="#000000" stroke="none"/>"##,
            num(SCALE_MM)
        );
        for dx in [0.0, SCALE_MM - 0.3] {
            let (x, y) = at(o + DVec2::new(dx, 1.5));
            let _ = writeln!(
                s,
                r##"<rect x="{x}" y="{y}" width="0.3" height="3" fill="#000000" stroke="none"/>"##
            );
        }
    } else {
        let (cx, cy) = at(o + DVec2::new(0.5 * SCALE_MM, 0.0));
        let _ = writeln!(
            s,
            r##"<ellipse cx="{cx}" cy="{cy}" rx="{}" ry="0.5" fill="#000000"/>"##,
            num(0.5 * SCALE_MM)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{tx}" y="{ty}" font-family="sans-serif" font-size="{}">{} mm</text>"#,
        num(FONT),
        num(SCALE_MM)
    );
}
