//! The flat Kresling crease pattern (docs/model.md §2, "Building a cell").
//!
//! A cell unrolls into a strip of n parallelogram panels, each split by a diagonal: the row
//! lines are the polygon edges c, the panel sides the short diagonals a0 and the panel
//! diagonals the long diagonals b0, so every triangle has the sides (c, a0, b0) of the cell's
//! stress-free states. With the bottom row at y = 0 and panel i's corners B_i = (i c, 0) and
//! T_i = B_i + (s, h), |T_i − B_i| = a0 and |T_{i+1} − B_i| = b0 give
//!
//! `s = (b0² − a0² − c²) / 2c`, `h = √(a0² − s²)`.
//!
//! A tower is six such rows, each shifted by (s, h). The pattern is seen from the side that
//! ends up outside the tower; its mountain/valley assignment and fold angles are not looked up
//! but measured on the folded 3D cells (`scene::geometry`): a crease is a valley where the
//! faces meeting at it turn towards the viewer. The left and right towers are mirror images.

use crate::model::kresling::Kresling;
use crate::scene::RobotShape;
use crate::scene::geometry::{Side, cell_frames};
use glam::{DVec2, DVec3};

/// How a line of the pattern is folded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Assignment {
    Mountain,
    Valley,
    /// A crease that stays flat in the folded form.
    Flat,
    /// The outline of a piece.
    Border,
}

impl Assignment {
    /// The FOLD letter.
    pub fn letter(self) -> &'static str {
        match self {
            Assignment::Mountain => "M",
            Assignment::Valley => "V",
            Assignment::Flat => "F",
            Assignment::Border => "B",
        }
    }
}

/// What a line of the pattern is, geometrically.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Short diagonal a (a panel's side).
    Short,
    /// Long diagonal b (a panel's diagonal).
    Long,
    /// Polygon edge c (a row line).
    Row,
    /// Where the glue tab is folded under the first panel (in the folded form it is the
    /// short diagonal joining the strip's two ends).
    TabHinge,
    /// The tab's free outline.
    TabOutline,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Short => "short_diagonal",
            Role::Long => "long_diagonal",
            Role::Row => "row",
            Role::TabHinge => "tab_hinge",
            Role::TabOutline => "tab_outline",
        }
    }
}

/// One line of the pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub v: [usize; 2],
    pub role: Role,
    pub assignment: Assignment,
    /// Fold angle in the folded form, degrees: valley positive, mountain negative, 0 for a
    /// border or a flat crease.
    pub fold_deg: f64,
}

/// A connected piece: one cell or one tower.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub title: String,
    /// Its vertices are `first_vertex..end_vertex`.
    pub first_vertex: usize,
    pub end_vertex: usize,
    pub min: DVec2,
    pub max: DVec2,
}

/// A crease pattern: vertices in mm (y up), lines, triangular faces counter-clockwise (seen
/// from the outside of the folded towers), and with every vertex its place in the folded form.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pattern {
    pub vertices: Vec<DVec2>,
    /// The folded position of each vertex, mm, in the robot frame (the glue tabs' free corners
    /// have none: the tabs are fabrication aids).
    pub folded: Vec<Option<DVec3>>,
    pub edges: Vec<Edge>,
    pub faces: Vec<[usize; 3]>,
    pub pieces: Vec<Piece>,
    /// Text beside the pattern (pattern coordinates of its left end, the text): which cell a
    /// row of a tower is and when it snaps.
    pub labels: Vec<(DVec2, String)>,
}

/// The strip's panel offset (s, h): top corner T_i relative to B_i, mm.
pub fn panel_offset(cell: &Kresling) -> DVec2 {
    let (a, b, c) = (cell.a0_mm, cell.b0_mm, cell.edge_mm());
    let s = (b * b - a * a - c * c) / (2.0 * c);
    DVec2::new(s, (a * a - s * s).max(0.0).sqrt())
}

/// Share of a panel the glue tab reaches across, and how far in its free edge starts from the
/// row lines.
const TAB_WIDTH: f64 = 0.35;
const TAB_TAPER: f64 = 0.2;

/// What a strip is cut from.
pub struct StripSpec<'a> {
    pub title: String,
    pub side: Side,
    /// Cells 1..=rows of the tower (1 for a single cell).
    pub rows: usize,
    pub tab: bool,
    /// Lower left corner of the piece's bounding box, mm.
    pub at: DVec2,
    pub shape: &'a RobotShape,
    pub cell: &'a Kresling,
}

/// Signed fold angle at the edge p–q shared by the triangles (p, q, r) and (q, p, t), both
/// counter-clockwise seen from the same side (the outside): valley (the faces turning towards
/// that side) positive, degrees.
fn fold_angle(p: DVec3, q: DVec3, r: DVec3, t: DVec3) -> f64 {
    let n1 = (q - p).cross(r - p).normalize_or_zero();
    let n2 = (p - q).cross(t - q).normalize_or_zero();
    let magnitude = n1.dot(n2).clamp(-1.0, 1.0).acos().to_degrees();
    if n1.dot(t - p) >= 0.0 {
        magnitude
    } else {
        -magnitude
    }
}

/// Assignment of a crease from its fold angle (within 1e-9° of 0: flat).
fn assign(fold_deg: f64) -> Assignment {
    if fold_deg > 1e-9 {
        Assignment::Valley
    } else if fold_deg < -1e-9 {
        Assignment::Mountain
    } else {
        Assignment::Flat
    }
}

impl Pattern {
    /// Appends one strip: `rows` cells of tower `side` as posed in `shape`.
    pub fn add_strip(&mut self, spec: &StripSpec) {
        let StripSpec {
            side,
            rows,
            tab,
            at,
            shape,
            cell,
            ..
        } = *spec;
        let n = cell.sides;
        let c = cell.edge_mm();
        let off = panel_offset(cell);
        // The right tower is the mirror image of the left one: its strip is mirrored in x,
        // and its faces are listed in the other order so that they stay counter-clockwise.
        let mirror = side == Side::Right;
        let flat = |k: usize, i: f64| -> DVec2 {
            let p = DVec2::new(i * c, 0.0) + off * k as f64;
            if mirror { DVec2::new(-p.x, p.y) } else { p }
        };
        // Folded rings: the bottom polygon of the first cell, then the top polygon of each
        // (which is the next cell's bottom one, at a relief cut too: the polygon the two
        // share there, as the meshes draw it).
        let frames = cell_frames(shape, side);
        let ring = |k: usize, i: usize| -> DVec3 {
            if k == 0 {
                frames[0].corners(i).0
            } else {
                frames[k - 1].corners(i).1
            }
        };
        // Place the piece: its lowest, leftmost corner at `at`.
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        let tab_corner = |k: usize, up: bool| {
            let along = if up { 1.0 - TAB_TAPER } else { TAB_TAPER };
            let p = DVec2::new((n as f64 + TAB_WIDTH) * c, 0.0) + off * (k as f64 + along);
            if mirror { DVec2::new(-p.x, p.y) } else { p }
        };
        for k in 0..=rows {
            for i in [0.0, n as f64] {
                lo = lo.min(flat(k, i));
                hi = hi.max(flat(k, i));
            }
        }
        if tab {
            for k in 0..rows {
                for up in [false, true] {
                    lo = lo.min(tab_corner(k, up));
                    hi = hi.max(tab_corner(k, up));
                }
            }
        }
        let shift = at - lo;
        let base = self.vertices.len();
        let id = |k: usize, i: usize| base + k * (n + 1) + i;
        for k in 0..=rows {
            for i in 0..=n {
                self.vertices.push(flat(k, i as f64) + shift);
                self.folded.push(Some(ring(k, i)));
            }
        }
        // Faces of panel i of row k, counter-clockwise seen from outside:
        // (B_i, B_{i+1}, T_{i+1}) and (B_i, T_{i+1}, T_i).
        let face = |[a, b, cc]: [usize; 3]| if mirror { [a, cc, b] } else { [a, b, cc] };
        for k in 0..rows {
            for i in 0..n {
                self.faces
                    .push(face([id(k, i), id(k, i + 1), id(k + 1, i + 1)]));
                self.faces
                    .push(face([id(k, i), id(k + 1, i + 1), id(k + 1, i)]));
            }
        }
        let pos = |k: usize, i: usize| ring(k, i % n);
        // Fold angles measured on the folded rings, with the faces as listed above (for the
        // mirrored right tower, the listed order of each face is reversed: so is the edge).
        let oriented = |p: DVec3, q: DVec3, r: DVec3, t: DVec3| {
            if mirror {
                fold_angle(q, p, r, t)
            } else {
                fold_angle(p, q, r, t)
            }
        };
        let mut push = |v: [usize; 2], role: Role, fold: Option<f64>| {
            let (assignment, fold_deg) = match fold {
                Some(f) => (assign(f), f),
                None => (Assignment::Border, 0.0),
            };
            self.edges.push(Edge {
                v,
                role,
                assignment,
                fold_deg,
            });
        };
        for k in 0..rows {
            for i in 0..n {
                // Long diagonal B_i T_{i+1}: between the panel's two triangles.
                let f = oriented(pos(k, i), pos(k + 1, i + 1), pos(k + 1, i), pos(k, i + 1));
                push([id(k, i), id(k + 1, i + 1)], Role::Long, Some(f));
            }
            for i in 0..=n {
                // Short diagonal B_i T_i: between panel i−1 and panel i (across the seam at
                // the strip's ends, where only the tab hinge is a crease).
                let f = oriented(
                    pos(k + 1, i),
                    pos(k, i),
                    pos(k + 1, i + 1),
                    pos(k, i + n - 1),
                );
                let v = [id(k, i), id(k + 1, i)];
                if i == 0 {
                    push(v, Role::Short, None);
                } else if i == n && tab {
                    push(v, Role::TabHinge, Some(f));
                } else if i == n {
                    push(v, Role::Short, None);
                } else {
                    push(v, Role::Short, Some(f));
                }
            }
        }
        for k in 0..=rows {
            for i in 0..n {
                // Row line B_i B_{i+1}: between the cells below and above it.
                let v = [id(k, i), id(k, i + 1)];
                if k == 0 || k == rows {
                    push(v, Role::Row, None);
                } else {
                    let f = oriented(pos(k, i), pos(k, i + 1), pos(k + 1, i + 1), pos(k - 1, i));
                    push(v, Role::Row, Some(f));
                }
            }
        }
        if tab {
            for k in 0..rows {
                let (b, t) = (self.vertices.len(), self.vertices.len() + 1);
                self.vertices.push(tab_corner(k, false) + shift);
                self.vertices.push(tab_corner(k, true) + shift);
                self.folded.extend([None, None]);
                for v in [[id(k, n), b], [b, t], [t, id(k + 1, n)]] {
                    self.edges.push(Edge {
                        v,
                        role: Role::TabOutline,
                        assignment: Assignment::Border,
                        fold_deg: 0.0,
                    });
                }
            }
        }
        self.pieces.push(Piece {
            title: spec.title.clone(),
            first_vertex: base,
            end_vertex: self.vertices.len(),
            min: at,
            max: at + (hi - lo),
        });
    }

    /// Length of an edge in the flat pattern, mm.
    pub fn length(&self, e: &Edge) -> f64 {
        self.vertices[e.v[0]].distance(self.vertices[e.v[1]])
    }

    /// Bounds of all pieces (min, max), mm.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        self.pieces.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p.min), hi.max(p.max)),
        )
    }
}

/// Gap between pieces, mm.
pub const GAP_MM: f64 = 12.0;

/// The pieces of a pattern sheet in reading order (title, tower, cells): one cell, the left
/// tower, the right tower.
const PIECES: [(&str, Side, usize); 3] = [
    ("one cell (left-tower hand)", Side::Left, 1),
    ("left tower: cells 1 (back) to 6 (front)", Side::Left, 6),
    ("right tower (mirror image): cells 1 to 6", Side::Right, 6),
];

impl Pattern {
    /// Appends one piece of [`PIECES`] with a glue tab per cell, the lower left corner of its
    /// bounding box at `at`, and for a tower a label beside each row: which cell it is and when
    /// it snaps.
    fn add_piece(
        &mut self,
        (title, side, rows): (&str, Side, usize),
        at: DVec2,
        shape: &RobotShape,
        cell: &Kresling,
        snap_order: &[usize],
    ) {
        self.add_strip(&StripSpec {
            title: title.into(),
            side,
            rows,
            tab: true,
            at,
            shape,
            cell,
        });
        let Some(piece) = self.pieces.last().cloned() else {
            return;
        };
        if rows > 1 {
            let h = panel_offset(cell).y;
            for k in 0..rows {
                let when = snap_order.iter().position(|&c| c == k).map_or(0, |i| i + 1);
                let at = DVec2::new(piece.max.x + 2.0, piece.min.y + (k as f64 + 0.4) * h);
                self.labels
                    .push((at, format!("cell {}, snaps {}", k + 1, ordinal(when))));
            }
        }
    }
}

/// The sheet `peri export --format pattern-svg` writes in Origami Simulator's palette: one
/// cell at the top, the left tower and the right tower below it (each with a glue tab per
/// cell), as the robot stands in `shape` (the fold angles are those of that pose).
pub fn sheet(shape: &RobotShape, cell: &Kresling, snap_order: &[usize]) -> Pattern {
    let mut p = Pattern::default();
    let mut y = 0.0;
    // Built from the bottom of the sheet up.
    for piece in PIECES.into_iter().rev() {
        p.add_piece(piece, DVec2::new(0.0, y), shape, cell, snap_order);
        y = p.pieces.last().map_or(y, |piece| piece.max.y) + GAP_MM;
    }
    p
}

/// The pieces of [`sheet`] each on its own, the lower left corner of its bounding box at the
/// origin, in reading order (for laying them out on paper).
pub fn pieces(shape: &RobotShape, cell: &Kresling, snap_order: &[usize]) -> Vec<Pattern> {
    PIECES
        .into_iter()
        .map(|piece| {
            let mut p = Pattern::default();
            p.add_piece(piece, DVec2::ZERO, shape, cell, snap_order);
            p
        })
        .collect()
}

/// 1st, 2nd, 3rd, 4th, …
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The crease pattern of both towers side by side without tabs (the FOLD export's frame 0).
pub fn towers(shape: &RobotShape, cell: &Kresling) -> Pattern {
    let mut p = Pattern::default();
    let mut x = 0.0;
    for (title, side) in [("left tower", Side::Left), ("right tower", Side::Right)] {
        p.add_strip(&StripSpec {
            title: title.into(),
            side,
            rows: 6,
            tab: false,
            at: DVec2::new(x, 0.0),
            shape,
            cell,
        });
        x = p.pieces.last().map_or(x, |piece| piece.max.x) + GAP_MM;
    }
    p
}
