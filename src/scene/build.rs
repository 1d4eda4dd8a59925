//! Builds the triangles and lines of one frame from a `SceneState`.

use super::geometry::{self, Crease, LINKS, Part, PlateFrame, Side};
use super::mesh::{Bounds, LineVertex, SceneData, TriangleSink, line};
use super::state::{CellPhase, RobotShape, SceneState};
use crate::colors;
use glam::{DVec3, Vec2, Vec3};

/// Sizes of what the scene draws besides the robot's body (its sizes: `geometry::dims`), mm.
pub mod dims {
    /// Grid pitch (fine, coarse) and the scale bar's length.
    pub const GRID_MM: f32 = 10.0;
    pub const GRID_COARSE_MM: f32 = 50.0;
    pub const SCALE_BAR_MM: f32 = 50.0;
}

/// What a frame draws besides the robot's cells and plates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SceneOptions {
    /// Mountain and valley creases and polygon edges on the cells.
    pub creases: bool,
    /// The translucent bellows between the plates.
    pub bellows: bool,
    /// The vector loop the model solves (docs/model.md §6), drawn over the towers: its links,
    /// joints and the angles β and ψ.
    pub links: bool,
}

impl Default for SceneOptions {
    /// Creases and bellows, no link chain.
    fn default() -> Self {
        SceneOptions {
            creases: true,
            bellows: true,
            links: false,
        }
    }
}

/// The model's unit vector u(γ) (docs/model.md §6) in the floor plane.
fn u(gamma: f32) -> Vec2 {
    geometry::u(gamma as f64).as_vec2()
}

/// Robot frame → floor frame of its back plate (f32, for what only the renderer draws).
struct Placement {
    rot: Vec2,
    offset: Vec2,
}

impl Placement {
    fn new(r: &RobotShape) -> Self {
        let h = r.back.heading_rad as f32;
        Placement {
            rot: Vec2::new(h.cos(), h.sin()),
            offset: Vec2::new(r.back.x_mm as f32, r.back.y_mm as f32),
        }
    }
    fn point(&self, p: Vec3) -> Vec3 {
        let xy = self.rot.rotate(p.truncate()) + self.offset;
        xy.extend(p.z)
    }
    fn dir(&self, d: Vec3) -> Vec3 {
        self.rot.rotate(d.truncate()).extend(d.z)
    }
}

/// Height of the tower axes above the floor.
pub fn axis_height(r: &RobotShape) -> f32 {
    geometry::axis_height(r) as f32
}

/// Headings of the three links of a tower (docs/model.md §6): 0, β and ψ.
fn link_headings(r: &RobotShape) -> [f32; LINKS] {
    geometry::link_headings(r).map(|h| h as f32)
}

/// Joints of the left and right towers in the robot frame: the base, the two relief cuts and
/// the front end (the links run between consecutive joints).
pub fn tower_joints(r: &RobotShape) -> [[Vec2; LINKS + 1]; 2] {
    [Side::Left, Side::Right].map(|side| {
        let frames = geometry::cell_frames(r, side);
        std::array::from_fn(|j| {
            let p = if j == 0 {
                frames[0].base
            } else {
                let f = frames[2 * j - 1];
                f.base + f.axis * f.height_mm
            };
            p.truncate().as_vec2()
        })
    })
}

/// Front ends of the left and right towers in the robot frame, from walking their cells.
pub fn tower_ends(r: &RobotShape) -> [Vec2; 2] {
    geometry::tower_ends(r).map(|p| p.as_vec2())
}

fn cell_color(phase: CellPhase) -> [f32; 4] {
    match phase {
        CellPhase::Folded => colors::FOLDED,
        CellPhase::Active => colors::ACTIVE,
        CellPhase::Deployed => colors::DEPLOYED,
    }
}

/// Draws the body's geometry: one colour per part (all ghostly for a ghost) and, if asked,
/// the cells' creases.
struct Draw<'a, 'b> {
    r: &'a RobotShape,
    ghost: bool,
    creases: bool,
    tri: &'a mut TriangleSink<'b>,
    lines: &'a mut Vec<LineVertex>,
}

impl geometry::Sink for Draw<'_, '_> {
    fn triangle(&mut self, part: Part, p: [DVec3; 3]) {
        let r = self.r;
        let color = match part {
            _ if self.ghost => colors::GHOST,
            Part::Cell { side, index } => cell_color(match side {
                Side::Left => r.left[index].phase,
                Side::Right => r.right[index].phase,
            }),
            Part::Plate { .. } => colors::PLATE,
            // The plate that stands still grips (TangoBlack), the moving one slides.
            Part::Foot { front, .. } if front != r.expanding => colors::FOOT_GRIP,
            Part::Foot { .. } => colors::FOOT_SLIDE,
            Part::Bellows => colors::BELLOWS,
        };
        let [a, b, c] = p.map(|v| v.as_vec3());
        self.tri.triangle(a, b, c, color);
    }

    fn crease(&mut self, kind: Crease, a: DVec3, b: DVec3) {
        if self.creases {
            let color = match kind {
                Crease::Mountain => colors::MOUNTAIN,
                Crease::Valley => colors::VALLEY,
                Crease::Edge => colors::EDGE,
            };
            line(self.lines, a.as_vec3(), b.as_vec3(), color);
        }
    }
}

/// Soft contact shadows on the floor: height, opacity at the centre, and width of the fade.
mod shadow {
    pub const Z: f32 = 0.08;
    pub const PLATE_ALPHA: f32 = 0.20;
    pub const PLATE_FADE: f32 = 9.0;
    pub const FOOT_ALPHA: f32 = 0.45;
    pub const FOOT_FADE: f32 = 3.5;
}

/// A soft shadow on the floor: a rectangle (robot frame: centre, unit axes, half extents)
/// darkened by `alpha`, fading to nothing over `fade` mm around it (vertex alpha, ten
/// triangles).
fn soft_shadow(
    c: Vec2,
    axes: [Vec2; 2],
    half: [f32; 2],
    fade: f32,
    alpha: f32,
    pl: &Placement,
    tri: &mut TriangleSink,
) {
    let dark = [0.0, 0.0, 0.0, alpha];
    let clear = [0.0; 4];
    let corner = |sx: f32, sy: f32, grow: f32| {
        let p = c + axes[0] * (sx * (half[0] + grow)) + axes[1] * (sy * (half[1] + grow));
        pl.point(p.extend(shadow::Z))
    };
    let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let inner = signs.map(|(sx, sy)| corner(sx, sy, 0.0));
    let outer = signs.map(|(sx, sy)| corner(sx, sy, fade));
    tri.shaded_triangle([inner[0], inner[1], inner[2]], [dark; 3]);
    tri.shaded_triangle([inner[0], inner[2], inner[3]], [dark; 3]);
    for a in 0..4 {
        let b = (a + 1) % 4;
        tri.shaded_triangle([inner[a], outer[a], outer[b]], [dark, clear, clear]);
        tri.shaded_triangle([inner[a], outer[b], inner[b]], [dark, clear, dark]);
    }
}

/// A plate: the slab across both towers and its two feet (the body's geometry), with two
/// marker dots on top and (unless a ghost) soft shadows under the plate and its feet into
/// `shade`, and chevrons ahead of the moving plate's sliding feet.
fn plate(
    frame: &PlateFrame,
    pl: &(Placement, geometry::Placement),
    draw: &mut Draw,
    shade: &mut TriangleSink,
) {
    let (pl, gpl) = pl;
    let r = draw.r;
    let front = frame.front;
    frame.slab(gpl, draw);
    if draw.ghost {
        return;
    }
    let [lateral, normal] = [frame.lateral, frame.normal].map(|v| v.as_vec2());
    let slab = frame.slab_center.as_vec3();
    let half = frame.half.map(|h| h as f32);
    let floor_axes = [lateral, normal];
    soft_shadow(
        slab.truncate(),
        floor_axes,
        [half[0], half[1]],
        shadow::PLATE_FADE,
        shadow::PLATE_ALPHA,
        pl,
        shade,
    );
    let marker = if front {
        colors::MARKER_FRONT
    } else {
        colors::MARKER_BACK
    };
    let axes = frame.axes(gpl).map(|a| a.as_vec3());
    for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let at = frame.under(r, side).as_vec2();
        draw.tri.cuboid(
            pl.point(at.extend(slab.z + half[2] + 0.4)),
            axes,
            [1.6, 1.6, 0.4],
            marker,
        );
        frame.foot(r, side, gpl, draw);
        soft_shadow(
            at,
            floor_axes,
            geometry::dims::FOOT_HALF.map(|h| h as f32),
            shadow::FOOT_FADE,
            shadow::FOOT_ALPHA,
            pl,
            shade,
        );
        // The moving plate's sliding halves get chevrons on the floor ahead of their feet.
        let moving = front == r.expanding;
        if moving && r.sliding[i] {
            let dir = if front { normal } else { -normal };
            for k in 0..2 {
                let tip = at + dir * (8.0 + 3.0 * k as f32);
                for side in [-1.0f32, 1.0] {
                    let tail = tip - dir * 2.5 + lateral * (2.5 * side);
                    let (a, b) = (pl.point(tip.extend(0.3)), pl.point(tail.extend(0.3)));
                    line(draw.lines, a, b, colors::SLIDING);
                }
            }
        }
    }
}

/// Sizes of the link-chain overlay, mm.
mod chain {
    /// Half the thickness of a link rod.
    pub const ROD: f32 = 0.8;
    /// Half the size of a joint marker.
    pub const JOINT: f32 = 1.7;
    /// How far an angle's arc lies beyond the end of the link it measures, and its reference
    /// ray beyond the arc.
    pub const ARC_BEYOND: f32 = 5.0;
    pub const RAY_BEYOND: f32 = 4.0;
    /// Dashes of the reference rays: length and pitch.
    pub const DASH: f32 = 2.0;
    pub const DASH_PITCH: f32 = 3.5;
    /// Segments of an arc, and the pitch of its ticks (5°).
    pub const ARC_SEGMENTS: usize = 12;
    pub const TICK_RAD: f32 = 5.0 * std::f32::consts::PI / 180.0;
    /// Ticks drawn at most on one arc (a half turn).
    pub const MAX_TICKS: usize = 36;
    /// Opacity of the filled sector between the reference ray and the link.
    pub const SECTOR_ALPHA: f32 = 0.5;
}

/// The mark of a link's heading `angle` at the joint `at` it starts from, in the plane of the
/// loop: a dashed reference ray along heading 0 (the back-plate normal), a translucent sector
/// from heading 0 to `angle` reaching just beyond the link's other end (`length` away), its
/// edges and arc, a tick on the arc every 5° and longer ones at its ends. Small angles read
/// as the gap between the ray and the link along the link's whole length.
fn angle_mark(
    at: Vec3,
    angle: f32,
    length: f32,
    color: [f32; 4],
    pl: &Placement,
    tri: &mut TriangleSink,
    lines: &mut Vec<LineVertex>,
) {
    use chain::*;
    let radius = length + ARC_BEYOND;
    let ray = radius + RAY_BEYOND;
    let on = |gamma: f32, r: f32| pl.point(at + (u(gamma) * r).extend(0.0));
    let mut d = 0.0;
    while d < ray {
        let end = (d + DASH).min(ray);
        line(lines, on(0.0, d), on(0.0, end), colors::LINK_REFERENCE);
        d += DASH_PITCH;
    }
    let fill = [color[0], color[1], color[2], SECTOR_ALPHA];
    let center = pl.point(at);
    line(lines, center, on(angle, radius), color);
    let mut prev = on(0.0, radius);
    for i in 1..=ARC_SEGMENTS {
        let next = on(angle * i as f32 / ARC_SEGMENTS as f32, radius);
        line(lines, prev, next, color);
        // Counter-clockwise seen from above, so that the sector faces up.
        let (a, b) = if angle >= 0.0 {
            (prev, next)
        } else {
            (next, prev)
        };
        tri.triangle(center, a, b, fill);
        prev = next;
    }
    let ticks = ((angle.abs() / TICK_RAD).floor() as usize).min(MAX_TICKS);
    for k in 1..=ticks {
        let gamma = angle.signum() * k as f32 * TICK_RAD;
        line(lines, on(gamma, radius), on(gamma, radius + 1.5), color);
    }
    for gamma in [0.0, angle] {
        line(
            lines,
            on(gamma, radius - 2.0),
            on(gamma, radius + 2.5),
            color,
        );
    }
}

/// The vector loop over the towers (docs/model.md §6): per tower its three links as rods along
/// u(0), u(β), u(ψ) with centre lines, its four joints, and the angles β (at the first relief
/// cut, middle link against the back-plate normal) and ψ (at the second, last link against it).
fn link_chain(r: &RobotShape, pl: &Placement, out: &mut SceneData) {
    use chain::*;
    let z = axis_height(r);
    let headings = link_headings(r);
    let mut bounds = Bounds::EMPTY;
    let mut tri = TriangleSink {
        out: &mut out.overlay,
        bounds: &mut bounds,
    };
    let joints = tower_joints(r);
    // Sectors first, so that the rods and joints are drawn over them.
    for tower in &joints {
        for (k, color) in [(1, colors::ANGLE_BETA), (2, colors::ANGLE_PSI)] {
            let (at, length) = (tower[k].extend(z), (tower[k + 1] - tower[k]).length());
            let lines = &mut out.overlay_lines;
            angle_mark(at, headings[k], length, color, pl, &mut tri, lines);
        }
    }
    for tower in &joints {
        for (k, &gamma) in headings.iter().enumerate() {
            let (a, b) = (tower[k].extend(z), tower[k + 1].extend(z));
            let axes = [
                pl.dir(Vec3::new(gamma.cos(), gamma.sin(), 0.0)),
                pl.dir(u(gamma).extend(0.0)),
                Vec3::Z,
            ];
            let half = 0.5 * (b - a).length();
            tri.cuboid(
                pl.point(0.5 * (a + b)),
                axes,
                [ROD, half, ROD],
                colors::LINK,
            );
            line(
                &mut out.overlay_lines,
                pl.point(a),
                pl.point(b),
                colors::LINK,
            );
        }
    }
    let axes = [pl.dir(Vec3::X), pl.dir(Vec3::Y), Vec3::Z];
    for tower in &joints {
        for j in tower {
            tri.cuboid(pl.point(j.extend(z)), axes, [JOINT; 3], colors::JOINT);
        }
    }
}

/// Appends one robot. A ghost is drawn translucent, without creases, back plate, feet or
/// bellows.
fn robot(
    r: &RobotShape,
    ghost: bool,
    options: &SceneOptions,
    out: &mut SceneData,
    bounds: &mut Bounds,
) {
    let pl = (Placement::new(r), geometry::Placement::new(r));
    {
        // The ghost is translucent throughout and casts no shadows; the robot's shadows go
        // with the translucent triangles, before its bellows, and stay out of its bounds.
        let (target, shadows) = if ghost {
            (&mut out.translucent, &mut out.opaque)
        } else {
            (&mut out.opaque, &mut out.translucent)
        };
        let mut tri = TriangleSink {
            out: target,
            bounds,
        };
        let mut floor = Bounds::EMPTY;
        let mut shade = TriangleSink {
            out: shadows,
            bounds: &mut floor,
        };
        let mut draw = Draw {
            r,
            ghost,
            creases: options.creases && !ghost,
            tri: &mut tri,
            lines: &mut out.lines,
        };
        geometry::tower(r, Side::Left, &pl.1, &mut draw);
        geometry::tower(r, Side::Right, &pl.1, &mut draw);
        for front in [false, true] {
            if front || !ghost {
                plate(&PlateFrame::new(r, front), &pl, &mut draw, &mut shade);
            }
        }
    }
    if !ghost && options.links {
        link_chain(r, &pl.0, out);
    }
    if !ghost && options.bellows {
        let mut glass = Bounds::EMPTY;
        let mut tri = TriangleSink {
            out: &mut out.translucent,
            bounds: &mut glass,
        };
        let mut draw = Draw {
            r,
            ghost,
            creases: false,
            tri: &mut tri,
            lines: &mut out.lines,
        };
        geometry::bellows(r, &pl.1, &mut draw);
    }
}

/// A floor grid (10 mm, darker every 50 mm) under `area`.
fn grid(area: &Bounds, lines: &mut Vec<LineVertex>) {
    let g = dims::GRID_COARSE_MM;
    let x0 = ((area.min.x - 20.0) / g).floor() * g;
    let x1 = ((area.max.x + 20.0) / g).ceil() * g;
    let y0 = ((area.min.y - 20.0) / g).floor() * g;
    let y1 = ((area.max.y + 20.0) / g).ceil() * g;
    // Lines across x (at each x), then across y; every fifth one darker.
    for (lo, hi, across) in [(x0, x1, true), (y0, y1, false)] {
        let steps = ((hi - lo) / dims::GRID_MM).round() as i32;
        for i in 0..=steps {
            let v = lo + i as f32 * dims::GRID_MM;
            let c = if i % 5 == 0 {
                colors::GRID_COARSE
            } else {
                colors::GRID
            };
            let (a, b) = if across {
                (Vec3::new(v, y0, 0.0), Vec3::new(v, y1, 0.0))
            } else {
                (Vec3::new(x0, v, 0.0), Vec3::new(x1, v, 0.0))
            };
            line(lines, a, b, c);
        }
    }
}

/// Height of the scale bar above the floor, mm.
const SCALE_Z: f32 = 0.2;

/// Sizes of the scale bar, mm: the bar's width, the width of the ticks across its ends, how far
/// they reach beyond its outer edge and its inner edge, and the gap between the ticks' outer
/// ends and the label's anchor.
mod scale {
    pub const WIDTH: f32 = 1.2;
    pub const TICK_WIDTH: f32 = 0.6;
    pub const TICK_OUT: f32 = 2.0;
    pub const TICK_IN: f32 = 2.3;
    pub const LABEL_GAP: f32 = 1.0;
}

/// The scale bar on the floor: `SCALE_BAR_MM` long from `o` along `along`, `scale::WIDTH` wide
/// from `o` towards `across` (the framed area's side), with a tick across each end.
#[derive(Debug, Clone, Copy)]
struct ScaleBar {
    o: Vec2,
    along: Vec2,
    across: Vec2,
}

impl ScaleBar {
    /// A rectangle from `start` to `end` along the bar, `from` to `to` across it: corners
    /// counter-clockwise seen from above when `along` × `across` points up.
    fn rect(&self, start: f32, end: f32, from: f32, to: f32) -> [Vec2; 4] {
        let at = |x: f32, y: f32| self.o + self.along * x + self.across * y;
        [at(start, from), at(end, from), at(end, to), at(start, to)]
    }

    /// The bar itself; its first two corners are its outer edge (away from the framed area).
    fn bar(&self) -> [Vec2; 4] {
        self.rect(0.0, dims::SCALE_BAR_MM, 0.0, scale::WIDTH)
    }

    /// The bar and its two ticks: the rectangles of the one filled shape.
    fn parts(&self) -> [[Vec2; 4]; 3] {
        let l = dims::SCALE_BAR_MM;
        let t = scale::TICK_WIDTH;
        let (out, inn) = (-scale::TICK_OUT, scale::WIDTH + scale::TICK_IN);
        [
            self.bar(),
            self.rect(0.0, t, out, inn),
            self.rect(l - t, l, out, inn),
        ]
    }

    /// Where the label goes: beside the middle of the bar, beyond the ticks' outer ends.
    fn label_anchor(&self) -> Vec2 {
        self.o + self.along * (0.5 * dims::SCALE_BAR_MM)
            - self.across * (scale::TICK_OUT + scale::LABEL_GAP)
    }
}

/// Where a scale bar starts along a side of the framed area: as near `lo` as it can, ending
/// within `m` of the centre `c` (on a 10 mm grid line where that fits too); None if it is
/// longer than the room there.
fn along_side(lo: f32, c: f32, m: f32) -> Option<f32> {
    let l = dims::SCALE_BAR_MM;
    let start = lo.max(c - m);
    if m.is_nan() || start + l > c + m {
        return None;
    }
    let snapped = (start / dims::GRID_MM).ceil() * dims::GRID_MM;
    Some(if snapped + l <= c + m { snapped } else { start })
}

/// A 50 mm scale bar placed where every camera framing `area` (`Camera::frame`: its bounding
/// sphere fits the view with a margin) shows it whole: on the floor inside that sphere, just
/// behind the area (else left of it, else further in). Where the area is too small for that,
/// the bar goes behind it and is added to `frame`, the bounds the camera frames.
///
/// The bar and its end ticks are filled triangles (black, so the same under any light), solid
/// at any image size; its corners and label go into `out` for whoever writes the length on it.
fn scale_bar(area: &Bounds, frame: &mut Bounds, out: &mut SceneData) {
    // Inside this share of the sphere's radius, a point projects at most ~0.92 of the way
    // from the centre of the view to its edge (`Camera::frame` adds 8% to the distance).
    const INSIDE: f32 = 0.98;
    let c = area.center();
    let reach = INSIDE * area.radius();
    let fits = |bar: &ScaleBar| {
        bar.parts()
            .iter()
            .flatten()
            .all(|p| (p.extend(SCALE_Z) - c).length() <= reach)
    };
    // Room along a line `d` from the centre across the floor (NaN where there is none).
    let room = |d: f32| (reach * reach - (SCALE_Z - c.z).powi(2) - d * d).sqrt();
    // A line 10 n + 5 mm (between grid lines), else at least 4.5 mm, outside an edge at `lo`.
    let outside = |lo: f32| {
        let edge = lo - 4.5;
        [
            ((edge - 5.0) / dims::GRID_MM).floor() * dims::GRID_MM + 5.0,
            edge,
        ]
    };
    let bar = |o: Vec2, along: Vec2, across: Vec2| ScaleBar { o, along, across };
    let mut candidates = [None; 5];
    for (i, by) in outside(area.min.y).into_iter().enumerate() {
        // Behind the area, along x; its far side (the ticks' ends) is 2 mm further out.
        candidates[i] = along_side(area.min.x, c.x, room(c.y - (by - scale::TICK_OUT)))
            .map(|bx| bar(Vec2::new(bx, by), Vec2::X, Vec2::Y));
    }
    for (i, bx) in outside(area.min.x).into_iter().enumerate() {
        // Left of the area, along y.
        candidates[2 + i] = along_side(area.min.y, c.y, room(c.x - (bx - scale::TICK_OUT)))
            .map(|by| bar(Vec2::new(bx, by), Vec2::Y, Vec2::X));
    }
    // Further in, behind the centre, as far back as the sphere allows.
    let half = 0.5 * dims::SCALE_BAR_MM;
    let back = c.y + scale::TICK_OUT - 0.999 * room(half);
    if back.is_finite() {
        let o = Vec2::new(c.x - half, back);
        candidates[4] = Some(bar(o, Vec2::X, Vec2::Y));
    }
    let chosen = candidates
        .into_iter()
        .flatten()
        .find(fits)
        .unwrap_or_else(|| {
            let o = Vec2::new(c.x - half, area.min.y - 8.0);
            let b = bar(o, Vec2::X, Vec2::Y);
            for p in b.parts().iter().flatten() {
                frame.add(p.extend(SCALE_Z));
            }
            b
        });
    let on_floor = |p: Vec2| p.extend(SCALE_Z);
    let mut unbounded = Bounds::EMPTY;
    let mut tri = TriangleSink {
        out: &mut out.marks,
        bounds: &mut unbounded,
    };
    for [a, b, c, d] in chosen.parts() {
        tri.quad(
            on_floor(a),
            on_floor(b),
            on_floor(c),
            on_floor(d),
            colors::SCALE,
        );
    }
    out.scale_bar = Some(chosen.bar().map(on_floor));
    out.set_scale_label(on_floor(chosen.label_anchor()), dims::SCALE_BAR_MM);
}

/// Fills `out` with the frame for `state` as `SceneOptions::default()` draws it.
pub fn build(state: &SceneState, out: &mut SceneData) {
    build_with(state, &SceneOptions::default(), out);
}

/// Fills `out` with the frame for `state`, drawing what `options` ask for. Buffers are reused
/// and nothing else is allocated, so rebuilding a scene of the same shape with the same options
/// into the same `out` allocates nothing.
pub fn build_with(state: &SceneState, options: &SceneOptions, out: &mut SceneData) {
    out.clear();
    let mut bounds = Bounds::EMPTY;
    robot(&state.robot, false, options, out, &mut bounds);
    if let Some(g) = &state.ghost {
        robot(g, true, options, out, &mut bounds);
    }
    let mut area = bounds;
    for p in &state.trace_mm {
        area.add(Vec3::new(p[0] as f32, p[1] as f32, 0.0));
    }
    grid(&area, &mut out.lines);
    scale_bar(&area, &mut bounds, out);
    for w in state.trace_mm.windows(2) {
        let a = Vec3::new(w[0][0] as f32, w[0][1] as f32, 0.3);
        let b = Vec3::new(w[1][0] as f32, w[1][1] as f32, 0.3);
        line(&mut out.lines, a, b, colors::TRACE);
    }
    out.robot_bounds = Some(bounds);
}

/// Height of an obstacle drawn on the floor, mm (the planner treats obstacles as walls of any
/// height).
pub const OBSTACLE_HEIGHT_MM: f32 = 30.0;

/// Adds the drive's floor items to a built scene: each obstacle as a grey prism
/// `OBSTACLE_HEIGHT_MM` tall, and the goal as a green ring (its position tolerance) with an
/// arrow along its heading (degrees, anticlockwise from +Y). Not part of the robot's bounds;
/// `bounds` (if given) takes them, for framing a fixed camera.
pub fn floor_items(
    obstacles: &[crate::model::plan::Obstacle],
    goal: Option<([f64; 2], f64, f64)>,
    out: &mut SceneData,
    bounds: Option<&mut Bounds>,
) {
    let mut unbounded = Bounds::EMPTY;
    let mut tri = TriangleSink {
        out: &mut out.marks,
        bounds: &mut unbounded,
    };
    let grey = [0.62, 0.62, 0.64, 1.0];
    let side = [0.5, 0.5, 0.53, 1.0];
    let h = OBSTACLE_HEIGHT_MM;
    for o in obstacles {
        let pts: Vec<Vec3> = o
            .outline(32)
            .iter()
            .map(|p| Vec3::new(p[0] as f32, p[1] as f32, 0.0))
            .collect();
        let n = pts.len();
        let up = Vec3::Z * h;
        for i in 1..n.saturating_sub(1) {
            tri.triangle(pts[0] + up, pts[i] + up, pts[i + 1] + up, grey);
        }
        for i in 0..n {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            tri.quad(a, b, b + up, a + up, side);
        }
    }
    if let Some((at, heading_deg, tol_mm)) = goal {
        let green = [0.1, 0.55, 0.25, 1.0];
        let c = Vec3::new(at[0] as f32, at[1] as f32, 0.4);
        let (r0, r1) = ((tol_mm as f32 - 1.5).max(0.5), tol_mm as f32 + 1.5);
        let k = 48;
        for i in 0..k {
            let a = std::f32::consts::TAU * i as f32 / k as f32;
            let b = std::f32::consts::TAU * (i + 1) as f32 / k as f32;
            let (ua, ub) = (
                Vec3::new(a.cos(), a.sin(), 0.0),
                Vec3::new(b.cos(), b.sin(), 0.0),
            );
            tri.quad(c + ua * r0, c + ub * r0, c + ub * r1, c + ua * r1, green);
        }
        let hd = (heading_deg as f32).to_radians();
        let fwd = Vec3::new(-hd.sin(), hd.cos(), 0.0);
        let across = Vec3::new(fwd.y, -fwd.x, 0.0);
        let len = r1 + 25.0;
        tri.quad(
            c - across * 1.5,
            c + across * 1.5,
            c + across * 1.5 + fwd * (len - 8.0),
            c - across * 1.5 + fwd * (len - 8.0),
            green,
        );
        let base = c + fwd * (len - 8.0);
        tri.triangle(
            base + across * 5.0,
            base + fwd * 8.0,
            base - across * 5.0,
            green,
        );
        tri.triangle(
            base - across * 5.0,
            base + fwd * 8.0,
            base + across * 5.0,
            green,
        );
    }
    if let Some(b) = bounds {
        if let Some((at, _, tol_mm)) = goal {
            let r = tol_mm as f32 + 30.0;
            let c = Vec3::new(at[0] as f32, at[1] as f32, 0.0);
            b.add(c + Vec3::new(r, r, 0.0));
            b.add(c - Vec3::new(r, r, 0.0));
        }
        for o in obstacles {
            for p in o.outline(16) {
                b.add(Vec3::new(p[0] as f32, p[1] as f32, 0.0));
                b.add(Vec3::new(p[0] as f32, p[1] as f32, h));
            }
        }
    }
}
