//! The print palette's crease pattern laid out on sheets of paper (A4 or Letter) at true
//! scale, one SVG file a sheet.
//!
//! One file a sheet, not one file with several pages: SVG has no page model that printers,
//! browsers and laser-cutter software agree on (SVG 1.2's `pageSet` was never implemented,
//! Inkscape's pages are Inkscape's own), so a several-page SVG prints as one oversized page
//! almost everywhere. A file of the paper's size prints at 100 % from anything.
//!
//! Every sheet has the same frame: a header (which sheet of how many, the legend) at the top,
//! the 10 mm scale bar at the bottom, and 10 mm margins all round. Whole pieces (the single
//! cell, each tower) are packed in reading order, side by side while they fit across and
//! then in rows, on as many sheets as they need. A piece too large for one sheet is cut into
//! parts of the sheet's drawing area, each on a sheet of its own with its frame drawn: trimmed
//! along their frames and taped edge to edge, the parts make the piece again.

use super::pattern::{Assignment, Pattern};
use super::svg::{self, FONT, LEGEND_LINES, MARGIN, num, print_style, text};
use crate::model::kresling::Kresling;
use glam::DVec2;
use std::fmt::Write;

/// Paper sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Paper {
    /// ISO A4, 210 × 297 mm (the default)
    #[default]
    A4,
    /// US Letter, 8.5 × 11 in (215.9 × 279.4 mm)
    Letter,
}

impl Paper {
    /// Width and height, portrait, mm.
    pub fn size_mm(self) -> DVec2 {
        match self {
            Paper::A4 => DVec2::new(210.0, 297.0),
            Paper::Letter => DVec2::new(215.9, 279.4),
        }
    }

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Paper::A4 => "a4",
            Paper::Letter => "letter",
        }
    }
}

/// Size of the row labels, mm (the titles and the header are [`FONT`]).
const LABEL_FONT: f64 = 2.5;
/// Average advance of a character in ems, generous for a sans-serif face: what a text is
/// allowed across.
const EM: f64 = 0.6;
/// Room at the top of a sheet for its header (two lines and the legend) and at the bottom for
/// the scale bar, each with a few mm to the pieces, mm.
const HEADER: f64 = FONT + 4.0 + 5.5 + (LEGEND_LINES - 1) as f64 * 1.6 * FONT + 4.0;
const FOOTER: f64 = 8.0;
/// Space between pieces on a sheet, mm.
const GAP: f64 = 8.0;

/// How far a text reaches across, mm.
fn text_width(s: &str, font: f64) -> f64 {
    EM * font * s.chars().count() as f64
}

/// A text on a sheet: where its baseline starts (mm, y up from the paper's lower left
/// corner), its size and what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    pub at: DVec2,
    pub font: f64,
    pub text: String,
}

impl Text {
    /// Its extent (lower left, upper right), with room for descenders and capitals.
    fn extent(&self) -> (DVec2, DVec2) {
        (
            self.at - DVec2::new(0.0, 0.25 * self.font),
            self.at + DVec2::new(text_width(&self.text, self.font), self.font),
        )
    }
}

/// One sheet: the pattern's lines and texts on it (mm, y up from the paper's lower left
/// corner), and for a part of a piece too large for one sheet, the frame it is trimmed along
/// and what part it is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sheet {
    pub lines: Vec<(DVec2, DVec2, Assignment)>,
    pub texts: Vec<Text>,
    pub part: Option<((DVec2, DVec2), String)>,
}

/// The area of a sheet the pieces go in (lower left, upper right), mm.
fn drawing_area(paper: Paper) -> (DVec2, DVec2) {
    let size = paper.size_mm();
    (
        DVec2::new(MARGIN, MARGIN + FOOTER),
        DVec2::new(size.x - MARGIN, size.y - MARGIN - HEADER),
    )
}

/// A piece's lines and texts (its title above it, its row labels beside it) where it lies in
/// `piece`, and their extent.
fn contents(piece: &Pattern) -> (Sheet, (DVec2, DVec2)) {
    let mut sheet = Sheet::default();
    for e in &piece.edges {
        let [a, b] = e.v.map(|v| piece.vertices[v]);
        sheet.lines.push((a, b, e.assignment));
    }
    for p in &piece.pieces {
        sheet.texts.push(Text {
            at: DVec2::new(p.min.x, p.max.y + 2.0),
            font: FONT,
            text: p.title.clone(),
        });
    }
    for (at, label) in &piece.labels {
        sheet.texts.push(Text {
            at: *at,
            font: LABEL_FONT,
            text: label.clone(),
        });
    }
    let (mut lo, mut hi) = piece.bounds();
    for t in &sheet.texts {
        let (a, b) = t.extent();
        lo = lo.min(a);
        hi = hi.max(b);
    }
    (sheet, (lo, hi))
}

impl Sheet {
    /// Adds `other` moved by `by`, keeping only what lies in `window` (lines cut at its edges,
    /// texts that fit in it whole).
    fn add(&mut self, other: &Sheet, by: DVec2, window: (DVec2, DVec2)) {
        for &(a, b, kind) in &other.lines {
            if let Some((a, b)) = clip(a + by, b + by, window) {
                self.lines.push((a, b, kind));
            }
        }
        for t in &other.texts {
            let t = Text {
                at: t.at + by,
                ..t.clone()
            };
            let (a, b) = t.extent();
            if a.cmpge(window.0).all() && b.cmple(window.1).all() {
                self.texts.push(t);
            }
        }
    }
}

/// The part of the segment a–b inside the rectangle `window` (Liang–Barsky), if any of it
/// is.
fn clip(a: DVec2, b: DVec2, (lo, hi): (DVec2, DVec2)) -> Option<(DVec2, DVec2)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    // A sliver shorter than 1 µm along the edge of a part is no line to cut or score.
    (t0 < t1 && (t1 - t0) * d.length() > 1e-3).then_some((a + d * t0, a + d * t1))
}

/// The pieces (each as [`super::pattern::pieces`] makes it) laid out on sheets of `paper`.
pub fn layout(pieces: &[Pattern], paper: Paper) -> Vec<Sheet> {
    let (lo, hi) = drawing_area(paper);
    let room = hi - lo;
    let everything = (DVec2::splat(f64::NEG_INFINITY), DVec2::splat(f64::INFINITY));
    let mut sheets: Vec<Sheet> = Vec::new();
    let mut current = Sheet::default();
    // The packing cursor: the next piece's left edge and the top of its row, and the row's
    // height so far.
    let (mut x, mut top, mut row) = (lo.x, hi.y, 0.0f64);
    for piece in pieces {
        let (content, (blo, bhi)) = contents(piece);
        let size = bhi - blo;
        if size.x > room.x + 1e-9 || size.y > room.y + 1e-9 {
            if !current.lines.is_empty() {
                sheets.push(std::mem::take(&mut current));
                (x, top, row) = (lo.x, hi.y, 0.0);
            }
            sheets.extend(parts(&content, (blo, bhi), (lo, hi), &piece_name(piece)));
            continue;
        }
        if x > lo.x && x + size.x > hi.x + 1e-9 {
            (x, top, row) = (lo.x, top - row - GAP, 0.0);
        }
        if top - size.y < lo.y - 1e-9 {
            sheets.push(std::mem::take(&mut current));
            (x, top, row) = (lo.x, hi.y, 0.0);
        }
        let by = DVec2::new(x, top - size.y) - blo;
        current.add(&content, by, everything);
        x += size.x + GAP;
        row = row.max(size.y);
    }
    if !current.lines.is_empty() || sheets.is_empty() {
        sheets.push(current);
    }
    sheets
}

/// What a piece is called in the header of its parts: its title up to the colon.
fn piece_name(piece: &Pattern) -> String {
    piece.pieces.first().map_or_else(
        || "the pattern".to_string(),
        |p| p.title.split(':').next().unwrap_or(&p.title).to_string(),
    )
}

/// A piece of extent `(blo, bhi)` too large for the drawing area `(lo, hi)`, cut into parts
/// of the area's size, left to right and top to bottom; parts with nothing to cut or score
/// are left out.
fn parts(
    content: &Sheet,
    (blo, bhi): (DVec2, DVec2),
    (lo, hi): (DVec2, DVec2),
    name: &str,
) -> Vec<Sheet> {
    let room = hi - lo;
    let size = bhi - blo;
    let columns = ((size.x / room.x).ceil() as usize).max(1);
    let rows = ((size.y / room.y).ceil() as usize).max(1);
    let mut out = Vec::new();
    let mut at = Vec::new();
    for r in 0..rows {
        for c in 0..columns {
            // The part's window in the piece: column c from the left, row r from the top.
            let corner = DVec2::new(blo.x + c as f64 * room.x, bhi.y - (r + 1) as f64 * room.y);
            let mut sheet = Sheet::default();
            sheet.add(content, lo - corner, (lo, hi));
            if !sheet.lines.is_empty() {
                out.push(sheet);
                at.push((r, c));
            }
        }
    }
    let count = out.len();
    for (i, (sheet, (r, c))) in out.iter_mut().zip(at).enumerate() {
        sheet.part = Some((
            (lo, hi),
            format!(
                "{name}, part {} of {count}: row {} of {rows}, column {} of {columns}; trim \
                 along the frame and tape the parts edge to edge",
                i + 1,
                r + 1,
                c + 1
            ),
        ));
    }
    out
}

/// Sheet `k` of `n` (from 1) as SVG text, the paper's size, in the print palette.
/// `description` goes into its title (what design and pose).
pub fn write(
    sheet: &Sheet,
    (k, n): (usize, usize),
    cell: &Kresling,
    paper: Paper,
    description: &str,
) -> String {
    let size = paper.size_mm();
    // Sheet (y up from the lower left) → SVG (y down from the top left).
    let at = |p: DVec2| (num(p.x), num(size.y - p.y));
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" width="{w}mm" height="{h}mm" viewBox="0 0 {w} {h}">"#,
        w = num(size.x),
        h = num(size.y)
    );
    let _ = writeln!(
        s,
        "<title>Kresling crease pattern, sheet {k} of {n}: {}</title>",
        text(description)
    );
    let _ = writeln!(
        s,
        "<!-- Peri Studio crease pattern on {} paper, 1 unit = 1 mm. Short diagonal a0 = {} mm, \
         long diagonal b0 = {} mm, polygon edge c = {} mm. Seen from the side that ends up \
         outside the tower. -->",
        paper.name(),
        num(cell.a0_mm),
        num(cell.b0_mm),
        num(cell.edge_mm())
    );
    let line = |s: &mut String, a: DVec2, b: DVec2, style: &str| {
        let ((ax, ay), (bx, by)) = (at(a), at(b));
        let _ = writeln!(
            s,
            r#"<line x1="{ax}" y1="{ay}" x2="{bx}" y2="{by}" {style}/>"#
        );
    };
    let layer = |s: &mut String, id: &str| {
        let _ = writeln!(
            s,
            r#"<g id="{id}" inkscape:groupmode="layer" inkscape:label="{id}">"#
        );
    };
    layer(&mut s, "cut");
    for &(a, b, kind) in sheet.lines.iter().filter(|l| l.2 == Assignment::Border) {
        line(&mut s, a, b, &print_style(kind));
    }
    let _ = writeln!(s, "</g>");
    layer(&mut s, "score");
    for &(a, b, kind) in sheet.lines.iter().filter(|l| l.2 != Assignment::Border) {
        line(&mut s, a, b, &print_style(kind));
    }
    let _ = writeln!(s, "</g>");
    layer(&mut s, "notes");
    let write_text = |s: &mut String, t: &Text| {
        let (x, y) = at(t.at);
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{y}" font-family="sans-serif" font-size="{}">{}</text>"#,
            num(t.font),
            text(&t.text)
        );
    };
    let mut header = vec![Text {
        at: DVec2::new(MARGIN, size.y - MARGIN - FONT),
        font: FONT,
        text: format!(
            "Kresling crease pattern, sheet {k} of {n}: print at actual size (100 %), \
             the bar below is 10 mm"
        ),
    }];
    if let Some(((lo, hi), words)) = &sheet.part {
        header.push(Text {
            at: DVec2::new(MARGIN, size.y - MARGIN - FONT - 4.0),
            font: LABEL_FONT,
            text: words.clone(),
        });
        let (x, y) = at(DVec2::new(lo.x, hi.y));
        let _ = writeln!(
            s,
            r##"<rect x="{x}" y="{y}" width="{}" height="{}" fill="none" stroke="#808080" stroke-width="0.2" stroke-dasharray="1 1"/>"##,
            num(hi.x - lo.x),
            num(hi.y - lo.y)
        );
    }
    for t in header.iter().chain(&sheet.texts) {
        write_text(&mut s, t);
    }
    svg::legend(
        &mut s,
        cell,
        DVec2::new(MARGIN, size.y - MARGIN - FONT - 4.0 - 5.5),
        &at,
    );
    svg::scale_bar(&mut s, DVec2::new(MARGIN, MARGIN + 1.5), true, &at);
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, "</svg>");
    s
}
