//! The robot's solid geometry in f64 millimetres: the cells' panels with their crease
//! assignments, the plates, the feet and the bellows. The renderer's frames (`build`) and the
//! exported files (`crate::export`) both take their shapes from here, so what is drawn is what
//! is exported.
//!
//! Every triangle is wound counter-clockwise seen from outside its part (its right-hand normal
//! points outward): away from a cell's axis, out of a plate or foot, away from the bellows'
//! centre line. Nothing here allocates: shapes stream into a [`Sink`].

use super::state::{CellShape, RobotShape};
use crate::model::params::CELLS_PER_TOWER;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// Sizes of the parts the model does not fix, mm.
pub mod dims {
    /// Height of the feet.
    pub const FOOT_H: f64 = 6.0;
    /// Half the feet's footprint across and along the robot.
    pub const FOOT_HALF: [f64; 2] = [4.0, 5.0];
    /// Plate thickness along the towers.
    pub const PLATE_T: f64 = 4.0;
    /// Margin of the plates around the towers.
    pub const PLATE_MARGIN: f64 = 4.0;
    /// Corrugations of the bellows along its length.
    pub const BELLOWS_FOLDS: usize = 12;
    /// Rings along the bellows and vertices around each.
    pub const BELLOWS_RINGS: usize = 48;
    pub const BELLOWS_AROUND: usize = 24;
}

/// Which tower.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// −1 for the left tower, +1 for the right: the towers are mirror images of each other.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// What a triangle belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// Cell `index` (0 = cell 1, at the back) of a tower.
    Cell {
        side: Side,
        index: usize,
    },
    /// The back or the front plate.
    Plate {
        front: bool,
    },
    /// A foot under a plate.
    Foot {
        front: bool,
        side: Side,
    },
    Bellows,
}

impl Part {
    /// A name for files: `left_cell_1`, `front_plate`, `back_foot_right`, `bellows`.
    pub fn name(self) -> String {
        let end = |front: bool| if front { "front" } else { "back" };
        match self {
            Part::Cell { side, index } => format!("{}_cell_{}", side.name(), index + 1),
            Part::Plate { front } => format!("{}_plate", end(front)),
            Part::Foot { front, side } => format!("{}_foot_{}", end(front), side.name()),
            Part::Bellows => "bellows".into(),
        }
    }
}

/// A crease of a cell as the 3D view draws it: the short diagonal a is a mountain fold, the
/// long diagonal b a valley fold (seen from outside), and the polygon edges join the cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Crease {
    Mountain,
    Valley,
    Edge,
}

/// Receives the geometry.
pub trait Sink {
    fn triangle(&mut self, part: Part, p: [DVec3; 3]);
    /// A crease line of a cell; ignored by default.
    fn crease(&mut self, _kind: Crease, _a: DVec3, _b: DVec3) {}
}

/// The model's unit vector u(γ) (docs/model.md §6) in the floor plane.
pub fn u(gamma: f64) -> DVec2 {
    let [x, y] = crate::model::linkage::u(gamma);
    DVec2::new(x, y)
}

/// Robot frame → floor frame of its back plate.
#[derive(Debug, Clone, Copy)]
pub struct Placement {
    rot: DVec2,
    offset: DVec2,
}

impl Placement {
    pub fn new(r: &RobotShape) -> Self {
        let h = r.back.heading_rad;
        Placement {
            rot: DVec2::new(h.cos(), h.sin()),
            offset: DVec2::new(r.back.x_mm, r.back.y_mm),
        }
    }
    pub fn point(&self, p: DVec3) -> DVec3 {
        let xy = self.rot.rotate(p.truncate()) + self.offset;
        xy.extend(p.z)
    }
    pub fn dir(&self, d: DVec3) -> DVec3 {
        self.rot.rotate(d.truncate()).extend(d.z)
    }
}

/// Height of the tower axes above the floor.
pub fn axis_height(r: &RobotShape) -> f64 {
    dims::FOOT_H + r.radius_mm + dims::PLATE_MARGIN
}

/// Links per tower: r1 = cells 1+2, r2 = cells 3+4, r3 = cells 5+6.
pub const LINKS: usize = 3;

/// Headings of the three links of a tower (docs/model.md §6): 0, β and ψ.
pub fn link_headings(r: &RobotShape) -> [f64; LINKS] {
    [0.0, r.beta_rad, r.psi_rad]
}

/// Where one cell is, in the robot frame: the centre of its bottom polygon, the axes of its
/// cross-section, its height and twist, and the angle of its bottom polygon's corner 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellFrame {
    pub base: DVec3,
    pub axis: DVec3,
    pub e1: DVec3,
    pub e2: DVec3,
    pub height_mm: f64,
    pub twist_rad: f64,
    pub start_rad: f64,
    pub radius_mm: f64,
    pub sides: usize,
    /// The lateral axes the bottom and the top polygon are drawn with (see [`joint_lateral`]):
    /// `e1` where the cell meets a plate or the other cell of its link; at a relief cut, the
    /// axis it shares with the cell across the cut.
    pub bottom_e1: DVec3,
    pub top_e1: DVec3,
}

impl CellFrame {
    /// Corner i of the bottom and of the top polygon (i = n is corner 0 again). The top
    /// polygon of a cell and the bottom one of the next are computed with the same operations
    /// on the same numbers, so they are the same points to the last bit.
    pub fn corners(&self, i: usize) -> (DVec3, DVec3) {
        let k = 2.0 * PI * (i % self.sides) as f64 / self.sides as f64;
        let a = k + self.start_rad;
        // The next cell's start angle is this sum.
        let b = k + (self.start_rad + self.twist_rad);
        let tip = self.base + self.axis * self.height_mm;
        (
            self.base + self.radius_mm * (a.cos() * self.bottom_e1 + a.sin() * self.e2),
            tip + self.radius_mm * (b.cos() * self.top_e1 + b.sin() * self.e2),
        )
    }
}

/// The lateral axis of the polygon where a cell of heading `from` meets one of heading `to`
/// (`sign` mirrors it between the towers).
///
/// Within a link (`from == to`) that is the cells' own lateral axis. At a relief cut the
/// links turn about the vertical hinge through the polygon's centre (docs/model.md §6): the
/// two cells share one polygon there, in the vertical plane that bisects the turn, so the
/// tower stays one connected surface (had each cell kept its own square-cut polygon, the two
/// would cross at the hinge and stand up to 2 R sin(Δ/2) apart elsewhere: a crack in every
/// posed mesh with φL ≠ φR). A corner R (cos a, sin a) on either cell's square-cut
/// polygon, moved along that cell's axis into the bisecting plane, lands at
/// R (cos a · l / cos(Δ/2), sin a · up), with l the bisector's unit lateral axis and Δ the
/// turn: the same point from both sides. The cells' panels near the cut stretch on the
/// outside of the bend and shorten on the inside by up to R tan(Δ/2), as a bent paper tube
/// does.
pub fn joint_lateral(from: f64, to: f64, sign: f64) -> DVec3 {
    let lateral = |g: f64| DVec3::new(g.cos(), g.sin(), 0.0) * sign;
    if from == to {
        return lateral(from);
    }
    let half = 0.5 * (to - from);
    // A turn of more than about 157° is no pose of the robot; past it the stretch is capped
    // rather than growing without bound.
    lateral(0.5 * (from + to)) / half.cos().max(0.2)
}

/// The frames of a tower's six cells (robot frame), from walking them along its links.
pub fn cell_frames(r: &RobotShape, side: Side) -> [CellFrame; CELLS_PER_TOWER] {
    let s = side.sign();
    let z = axis_height(r);
    let headings = link_headings(r);
    let cells: &[CellShape; CELLS_PER_TOWER] = match side {
        Side::Left => &r.left,
        Side::Right => &r.right,
    };
    let mut p = DVec2::new(s * r.spacing_mm / 2.0, 0.0);
    let mut start = 0.0;
    // Heading of cell k: its link's; the plates stand square to the first and last links.
    let heading = |k: usize| headings[k.min(CELLS_PER_TOWER - 1) / 2];
    std::array::from_fn(|k| {
        let c = cells[k];
        let gamma = heading(k);
        let d = u(gamma);
        let below = if k == 0 { gamma } else { heading(k - 1) };
        let frame = CellFrame {
            base: p.extend(z),
            axis: d.extend(0.0),
            // Lateral axis of the cross-section, mirrored between the towers.
            e1: DVec3::new(gamma.cos(), gamma.sin(), 0.0) * s,
            e2: DVec3::Z,
            height_mm: c.height_mm,
            twist_rad: c.twist_rad,
            start_rad: start,
            radius_mm: r.radius_mm,
            sides: r.sides,
            bottom_e1: joint_lateral(below, gamma, s),
            top_e1: joint_lateral(gamma, heading(k + 1), s),
        };
        start += c.twist_rad;
        p += d * c.height_mm;
        frame
    })
}

/// One tower: its cells as triangulated, twisted n-gon prisms (no end caps), with their creases.
pub fn tower(r: &RobotShape, side: Side, pl: &Placement, sink: &mut impl Sink) {
    // The corners run counter-clockwise around the left tower's axis seen from its front end,
    // clockwise around the mirrored right one: the right tower's triangles are wound the other
    // way so that both face outward.
    let outward = |[a, b, c]: [DVec3; 3]| match side {
        Side::Left => [a, b, c],
        Side::Right => [a, c, b],
    };
    for (index, f) in cell_frames(r, side).iter().enumerate() {
        let part = Part::Cell { side, index };
        for i in 0..r.sides {
            let (bi, ti) = f.corners(i);
            let (bj, tj) = f.corners(i + 1);
            let (bi, ti, bj, tj) = (pl.point(bi), pl.point(ti), pl.point(bj), pl.point(tj));
            // Panels between the short diagonal a = B_i T_i and the long one b = B_i T_{i+1}.
            sink.triangle(part, outward([bi, bj, tj]));
            sink.triangle(part, outward([bi, tj, ti]));
            sink.crease(Crease::Mountain, bi, ti);
            sink.crease(Crease::Valley, bi, tj);
            sink.crease(Crease::Edge, bi, bj);
            sink.crease(Crease::Edge, ti, tj);
        }
    }
}

/// Front ends of the left and right towers in the robot frame.
pub fn tower_ends(r: &RobotShape) -> [DVec2; 2] {
    [Side::Left, Side::Right].map(|side| {
        let f = cell_frames(r, side)[CELLS_PER_TOWER - 1];
        (f.base + f.axis * f.height_mm).truncate()
    })
}

/// The corners of a box with centre `c`, unit axes `ax` and half-extents `h`: bottom face
/// (−z) counter-clockwise seen from above, then the top face.
pub fn cuboid_corners(c: DVec3, ax: [DVec3; 3], h: [f64; 3]) -> [DVec3; 8] {
    let corner = |sx: f64, sy: f64, sz: f64| {
        c + ax[0] * (sx * h[0]) + ax[1] * (sy * h[1]) + ax[2] * (sz * h[2])
    };
    [
        corner(-1.0, -1.0, -1.0),
        corner(1.0, -1.0, -1.0),
        corner(1.0, 1.0, -1.0),
        corner(-1.0, 1.0, -1.0),
        corner(-1.0, -1.0, 1.0),
        corner(1.0, -1.0, 1.0),
        corner(1.0, 1.0, 1.0),
        corner(-1.0, 1.0, 1.0),
    ]
}

/// The six faces of a box as quads of [`cuboid_corners`], counter-clockwise seen from outside
/// when the axes are right-handed.
pub const CUBOID_QUADS: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [1, 2, 6, 5],
    [3, 0, 4, 7],
];

/// A box with centre `c`, unit right-handed axes `ax` and half-extents `h`, as 12 outward
/// triangles.
pub fn cuboid(part: Part, c: DVec3, ax: [DVec3; 3], h: [f64; 3], sink: &mut impl Sink) {
    let v = cuboid_corners(c, ax, h);
    for [a, b, cc, d] in CUBOID_QUADS {
        sink.triangle(part, [v[a], v[b], v[cc]]);
        sink.triangle(part, [v[a], v[cc], v[d]]);
    }
}

/// Where a plate is, in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateFrame {
    /// Midpoint of the tower ends the plate carries, on the floor plane.
    pub center: DVec2,
    /// Across the robot and along its normal (forward), in the floor plane.
    pub lateral: DVec2,
    pub normal: DVec2,
    /// Centre of the slab (behind the back tower ends, ahead of the front ones), with the
    /// axes' height.
    pub slab_center: DVec3,
    /// Half extents of the slab along lateral, normal and up.
    pub half: [f64; 3],
    pub front: bool,
}

impl PlateFrame {
    pub fn new(r: &RobotShape, front: bool) -> Self {
        let (center, heading) = if front {
            let [l, rr] = tower_ends(r);
            (0.5 * (l + rr), r.psi_rad)
        } else {
            (DVec2::ZERO, 0.0)
        };
        let normal = u(heading);
        let lateral = DVec2::new(heading.cos(), heading.sin());
        let offset = if front { 0.5 } else { -0.5 } * dims::PLATE_T;
        let half_h = r.radius_mm + dims::PLATE_MARGIN;
        let half_w = r.spacing_mm / 2.0 + r.radius_mm + dims::PLATE_MARGIN;
        PlateFrame {
            center,
            lateral,
            normal,
            slab_center: (center + normal * offset).extend(axis_height(r)),
            half: [half_w, dims::PLATE_T / 2.0, half_h],
            front,
        }
    }

    /// The slab's axes (lateral, normal, up) in the floor frame of `pl`.
    pub fn axes(&self, pl: &Placement) -> [DVec3; 3] {
        [
            pl.dir(self.lateral.extend(0.0)),
            pl.dir(self.normal.extend(0.0)),
            DVec3::Z,
        ]
    }

    /// The point on the slab's centre line under tower `side`, on the floor plane.
    pub fn under(&self, r: &RobotShape, side: Side) -> DVec2 {
        self.slab_center.truncate() + self.lateral * (side.sign() * r.spacing_mm / 2.0)
    }

    /// The slab.
    pub fn slab(&self, pl: &Placement, sink: &mut impl Sink) {
        let part = Part::Plate { front: self.front };
        cuboid(
            part,
            pl.point(self.slab_center),
            self.axes(pl),
            self.half,
            sink,
        );
    }

    /// The foot under tower `side`.
    pub fn foot(&self, r: &RobotShape, side: Side, pl: &Placement, sink: &mut impl Sink) {
        let part = Part::Foot {
            front: self.front,
            side,
        };
        let at = self.under(r, side).extend(dims::FOOT_H / 2.0);
        let [hx, hy] = dims::FOOT_HALF;
        cuboid(
            part,
            pl.point(at),
            self.axes(pl),
            [hx, hy, dims::FOOT_H / 2.0],
            sink,
        );
    }
}

/// The bellows: a corrugated tube (open at both ends) around both towers from the back plate
/// to the front plate, following a smooth curve leaving the back plate at heading 0 and
/// meeting the front plate at heading ψ.
pub fn bellows(r: &RobotShape, pl: &Placement, sink: &mut impl Sink) {
    use dims::{BELLOWS_AROUND as AROUND, BELLOWS_RINGS as RINGS};
    let [l_end, r_end] = tower_ends(r);
    let front = 0.5 * (l_end + r_end);
    let z = axis_height(r);
    let p0 = DVec2::ZERO;
    let len = front.length().max(1.0);
    let (t0, t1) = (u(0.0) * len, u(r.psi_rad) * len);
    let hermite = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + t0 * (s3 - 2.0 * s2 + s)
            + front * (-2.0 * s3 + 3.0 * s2)
            + t1 * (s3 - s2)
    };
    let tangent = |s: f64| {
        let s2 = s * s;
        (p0 * (6.0 * s2 - 6.0 * s)
            + t0 * (3.0 * s2 - 4.0 * s + 1.0)
            + front * (-6.0 * s2 + 6.0 * s)
            + t1 * (3.0 * s2 - 2.0 * s))
            .normalize_or_zero()
    };
    // The cross-section is sized to the plates: a stadium around both towers (half-circles
    // about the two tower axes joined by straight top and bottom sides), whose corrugations
    // reach the plates' outline at their crests and stand half a plate margin off the towers
    // in their troughs. Its lowest point is then the plates' underside, on top of the feet,
    // for every design. (A circle around both towers would reach far below the floor: 15.75
    // mm at the defaults.)
    let half_span = r.spacing_mm / 2.0;
    let half = AROUND / 2;
    let ring = |i: usize| -> [DVec3; AROUND] {
        let s = i as f64 / RINGS as f64;
        let c = hermite(s);
        let t = tangent(s);
        let e1 = DVec3::new(t.y, -t.x, 0.0);
        let fold = (2.0 * PI * dims::BELLOWS_FOLDS as f64 * s).cos();
        let rad = r.radius_mm + dims::PLATE_MARGIN * (0.75 + 0.25 * fold);
        // Counter-clockwise seen from the front: up the right half-circle from its bottom,
        // then down the left one from its top.
        std::array::from_fn(|k| {
            let (centre, a) = if k < half {
                (half_span, -0.5 * PI + PI * k as f64 / (half - 1) as f64)
            } else {
                (
                    -half_span,
                    0.5 * PI + PI * (k - half) as f64 / (half - 1) as f64,
                )
            };
            let across = centre + rad * a.cos();
            pl.point(c.extend(z) + across * e1 + rad * a.sin() * DVec3::Z)
        })
    };
    let mut prev = ring(0);
    for i in 1..=RINGS {
        let next = ring(i);
        for k in 0..AROUND {
            let k1 = (k + 1) % AROUND;
            sink.triangle(Part::Bellows, [prev[k], next[k], next[k1]]);
            sink.triangle(Part::Bellows, [prev[k], next[k1], prev[k1]]);
        }
        prev = next;
    }
}

/// The whole robot body in the order the renderer draws it: both towers, the back plate and
/// its feet, the front plate and its feet, the bellows.
pub fn body(r: &RobotShape, sink: &mut impl Sink) {
    let pl = Placement::new(r);
    tower(r, Side::Left, &pl, sink);
    tower(r, Side::Right, &pl, sink);
    for front in [false, true] {
        let plate = PlateFrame::new(r, front);
        plate.slab(&pl, sink);
        for side in [Side::Left, Side::Right] {
            plate.foot(r, side, &pl, sink);
        }
    }
    bellows(r, &pl, sink);
}

/// Triangles and their parts, with shared vertices, as the exports write them: corners within
/// a nanometre of each other are one vertex, so that the cells of a tower, which share their
/// polygons (see [`CellFrame::corners`]), form one connected surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solid {
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// The part of each triangle.
    pub parts: Vec<Part>,
    index: std::collections::HashMap<[i64; 3], u32>,
}

impl Solid {
    /// The robot's body (see [`body`]).
    pub fn of(r: &RobotShape) -> Solid {
        let mut s = Solid::default();
        body(r, &mut s);
        s
    }

    fn vertex(&mut self, p: DVec3) -> u32 {
        let key = (p * 1e6).round().to_array().map(|c| c as i64);
        let next = self.vertices.len() as u32;
        let id = *self.index.entry(key).or_insert(next);
        if id == next {
            self.vertices.push(p);
        }
        id
    }

    /// Axis-aligned bounds (min, max).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.vertices.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// The right-hand (outward) unit normal of triangle `t`.
    pub fn normal(&self, t: usize) -> DVec3 {
        let [a, b, c] = self.triangles[t].map(|i| self.vertices[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }
}

impl Sink for Solid {
    fn triangle(&mut self, part: Part, p: [DVec3; 3]) {
        let t = p.map(|v| self.vertex(v));
        self.triangles.push(t);
        self.parts.push(part);
    }
}
