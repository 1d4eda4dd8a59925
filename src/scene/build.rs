//! Builds the triangles and lines of one frame from a `SceneState`.

use super::mesh::{Bounds, LineVertex, SceneData, TriangleSink, line};
use super::state::{CellPhase, RobotShape, SceneState};
use crate::model::params::CELLS_PER_TOWER;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Sizes of the parts the model does not fix, mm.
pub mod dims {
    /// Height of the feet.
    pub const FOOT_H: f32 = 6.0;
    /// Plate thickness along the towers.
    pub const PLATE_T: f32 = 4.0;
    /// Margin of the plates around the towers.
    pub const PLATE_MARGIN: f32 = 4.0;
    /// Corrugations of the bellows along its length.
    pub const BELLOWS_FOLDS: usize = 12;
    /// Grid pitch (fine, coarse) and the scale bar's length.
    pub const GRID_MM: f32 = 10.0;
    pub const GRID_COARSE_MM: f32 = 50.0;
    pub const SCALE_BAR_MM: f32 = 50.0;
}

/// Colours (linear RGBA).
pub mod colors {
    pub const FOLDED: [f32; 4] = [0.30, 0.50, 0.85, 1.0];
    pub const ACTIVE: [f32; 4] = [0.95, 0.55, 0.15, 1.0];
    pub const DEPLOYED: [f32; 4] = [0.35, 0.72, 0.40, 1.0];
    pub const MOUNTAIN: [f32; 4] = [0.55, 0.05, 0.05, 1.0];
    pub const VALLEY: [f32; 4] = [0.05, 0.10, 0.45, 1.0];
    pub const EDGE: [f32; 4] = [0.12, 0.12, 0.12, 1.0];
    pub const PLATE: [f32; 4] = [0.62, 0.64, 0.68, 1.0];
    pub const MARKER_BACK: [f32; 4] = [0.05, 0.05, 0.05, 1.0];
    pub const MARKER_FRONT: [f32; 4] = [0.90, 0.10, 0.10, 1.0];
    /// Foot materials: TangoBlack (high friction) and VeroWhite (low friction).
    pub const FOOT_GRIP: [f32; 4] = [0.06, 0.06, 0.06, 1.0];
    pub const FOOT_SLIDE: [f32; 4] = [0.93, 0.93, 0.90, 1.0];
    pub const BELLOWS: [f32; 4] = [0.75, 0.85, 1.00, 0.22];
    pub const GHOST: [f32; 4] = [0.95, 0.95, 1.00, 0.30];
    pub const GRID: [f32; 4] = [0.70, 0.72, 0.75, 1.0];
    pub const GRID_COARSE: [f32; 4] = [0.45, 0.47, 0.50, 1.0];
    pub const SCALE: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
    pub const TRACE: [f32; 4] = [0.85, 0.10, 0.75, 1.0];
    /// Motion marks ahead of a sliding foot.
    pub const SLIDING: [f32; 4] = [0.95, 0.45, 0.0, 1.0];
}

/// The model's unit vector u(γ) (docs/model.md §6) in the floor plane.
fn u(gamma: f32) -> Vec2 {
    let [x, y] = crate::model::linkage::u(gamma as f64);
    Vec2::new(x as f32, y as f32)
}

/// Robot frame → floor frame of its back plate.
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
    dims::FOOT_H + r.radius_mm as f32 + dims::PLATE_MARGIN
}

/// Front ends of the left and right towers in the robot frame, from walking their cells.
pub fn tower_ends(r: &RobotShape) -> [Vec2; 2] {
    let headings = [0.0, r.beta_rad as f32, r.psi_rad as f32];
    let walk = |x0: f32, cells: &[super::state::CellShape; CELLS_PER_TOWER]| {
        let mut p = Vec2::new(x0, 0.0);
        for (k, c) in cells.iter().enumerate() {
            p += u(headings[k / 2]) * c.height_mm as f32;
        }
        p
    };
    let l = r.spacing_mm as f32;
    [walk(-l / 2.0, &r.left), walk(l / 2.0, &r.right)]
}

fn cell_color(phase: CellPhase) -> [f32; 4] {
    match phase {
        CellPhase::Folded => colors::FOLDED,
        CellPhase::Active => colors::ACTIVE,
        CellPhase::Deployed => colors::DEPLOYED,
    }
}

/// One tower: its cells as triangulated, twisted n-gon prisms with their creases.
/// `side` is −1 (left) or +1 (right): the towers are mirror images of each other.
fn tower(
    r: &RobotShape,
    side: f32,
    pl: &Placement,
    ghost: bool,
    tri: &mut TriangleSink,
    lines: &mut Vec<LineVertex>,
) {
    let n = r.sides;
    let radius = r.radius_mm as f32;
    let z = axis_height(r);
    let headings = [0.0, r.beta_rad as f32, r.psi_rad as f32];
    let cells = if side < 0.0 { &r.left } else { &r.right };
    let mut p = Vec2::new(side * r.spacing_mm as f32 / 2.0, 0.0);
    let mut acc = 0.0f32;
    for (k, c) in cells.iter().enumerate() {
        let gamma = headings[k / 2];
        let d = u(gamma);
        // Lateral axis of the cell's cross-section, mirrored between the towers.
        let e1 = Vec3::new(gamma.cos(), gamma.sin(), 0.0) * side;
        let e2 = Vec3::Z;
        let h = c.height_mm as f32;
        let theta = c.twist_rad as f32;
        let base = p.extend(z);
        let tip = (p + d * h).extend(z);
        // Corner i of the bottom and top polygons, computed where it is needed (no buffer, so
        // any number of sides draws without allocating).
        let corners = |i: usize| {
            let a = 2.0 * PI * i as f32 / n as f32 + acc;
            (
                pl.point(base + radius * (a.cos() * e1 + a.sin() * e2)),
                pl.point(tip + radius * ((a + theta).cos() * e1 + (a + theta).sin() * e2)),
            )
        };
        let color = if ghost {
            colors::GHOST
        } else {
            cell_color(c.phase)
        };
        let first = corners(0);
        let mut this = first;
        for i in 0..n {
            let next = if i + 1 == n { first } else { corners(i + 1) };
            let ((bottom_i, top_i), (bottom_j, top_j)) = (this, next);
            // Panels between the short diagonal a = B_i T_i and the long one b = B_i T_{i+1}.
            tri.triangle(bottom_i, bottom_j, top_j, color);
            tri.triangle(bottom_i, top_j, top_i, color);
            if !ghost {
                line(lines, bottom_i, top_i, colors::MOUNTAIN);
                line(lines, bottom_i, top_j, colors::VALLEY);
                line(lines, bottom_i, bottom_j, colors::EDGE);
                line(lines, top_i, top_j, colors::EDGE);
            }
            this = next;
        }
        acc += theta;
        p += d * h;
    }
}

/// Where a plate is: the midpoint of the tower ends it carries, its heading, and which it is.
struct PlateAt {
    center: Vec2,
    heading: f32,
    front: bool,
}

/// A plate: slab across both towers with two marker dots on top and two feet below.
fn plate(
    r: &RobotShape,
    at: PlateAt,
    pl: &Placement,
    ghost: bool,
    tri: &mut TriangleSink,
    lines: &mut Vec<LineVertex>,
) {
    let PlateAt {
        center,
        heading,
        front,
    } = at;
    let l = r.spacing_mm as f32;
    let radius = r.radius_mm as f32;
    let z = axis_height(r);
    let half_h = radius + dims::PLATE_MARGIN;
    let half_w = l / 2.0 + radius + dims::PLATE_MARGIN;
    let normal = u(heading);
    let lateral = Vec2::new(heading.cos(), heading.sin());
    // The slab lies behind the back tower ends and ahead of the front ones.
    let offset = if front { 0.5 } else { -0.5 } * dims::PLATE_T;
    let c = (center + normal * offset).extend(z);
    let axes = [
        pl.dir(lateral.extend(0.0)),
        pl.dir(normal.extend(0.0)),
        Vec3::Z,
    ];
    let color = if ghost { colors::GHOST } else { colors::PLATE };
    tri.cuboid(
        pl.point(c),
        axes,
        [half_w, dims::PLATE_T / 2.0, half_h],
        color,
    );
    if ghost {
        return;
    }
    let marker = if front {
        colors::MARKER_FRONT
    } else {
        colors::MARKER_BACK
    };
    let grips = front != r.expanding;
    let foot = if grips {
        colors::FOOT_GRIP
    } else {
        colors::FOOT_SLIDE
    };
    for (i, s) in [-1.0f32, 1.0].into_iter().enumerate() {
        let at = center + normal * offset + lateral * (s * l / 2.0);
        tri.cuboid(
            pl.point(at.extend(z + half_h + 0.4)),
            axes,
            [1.6, 1.6, 0.4],
            marker,
        );
        tri.cuboid(
            pl.point(at.extend(dims::FOOT_H / 2.0)),
            axes,
            [4.0, 5.0, dims::FOOT_H / 2.0],
            foot,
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
                    line(lines, a, b, colors::SLIDING);
                }
            }
        }
    }
}

/// The bellows: a corrugated tube from the back plate to the front plate, following a smooth
/// curve leaving the back plate at heading 0 and meeting the front plate at heading ψ.
fn bellows(r: &RobotShape, front: Vec2, pl: &Placement, tri: &mut TriangleSink) {
    const RINGS: usize = 48;
    const AROUND: usize = 24;
    let psi = r.psi_rad as f32;
    let z = axis_height(r);
    let p0 = Vec2::ZERO;
    let len = front.length().max(1.0);
    let (t0, t1) = (u(0.0) * len, u(psi) * len);
    let hermite = |s: f32| {
        let (s2, s3) = (s * s, s * s * s);
        p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + t0 * (s3 - 2.0 * s2 + s)
            + front * (-2.0 * s3 + 3.0 * s2)
            + t1 * (s3 - s2)
    };
    let tangent = |s: f32| {
        let s2 = s * s;
        (p0 * (6.0 * s2 - 6.0 * s)
            + t0 * (3.0 * s2 - 4.0 * s + 1.0)
            + front * (-6.0 * s2 + 6.0 * s)
            + t1 * (3.0 * s2 - 2.0 * s))
            .normalize_or_zero()
    };
    let base_r = r.spacing_mm as f32 / 2.0 + r.radius_mm as f32 + 0.5 * dims::PLATE_MARGIN;
    let ring = |i: usize| -> [Vec3; AROUND] {
        let s = i as f32 / RINGS as f32;
        let c = hermite(s);
        let t = tangent(s);
        let e1 = Vec3::new(t.y, -t.x, 0.0);
        let rad = base_r * (1.0 + 0.05 * (2.0 * PI * dims::BELLOWS_FOLDS as f32 * s).cos());
        std::array::from_fn(|k| {
            let a = 2.0 * PI * k as f32 / AROUND as f32;
            pl.point(c.extend(z) + rad * (a.cos() * e1 + a.sin() * Vec3::Z))
        })
    };
    let mut prev = ring(0);
    for i in 1..=RINGS {
        let next = ring(i);
        for k in 0..AROUND {
            let k1 = (k + 1) % AROUND;
            tri.quad(prev[k], next[k], next[k1], prev[k1], colors::BELLOWS);
        }
        prev = next;
    }
}

/// Appends one robot. A ghost is drawn translucent, without creases, feet or bellows.
fn robot(r: &RobotShape, ghost: bool, out: &mut SceneData, bounds: &mut Bounds) {
    let pl = Placement::new(r);
    let [pl_end, pr_end] = tower_ends(r);
    let front = 0.5 * (pl_end + pr_end);
    {
        let target = if ghost {
            &mut out.translucent
        } else {
            &mut out.opaque
        };
        let mut tri = TriangleSink {
            out: target,
            bounds,
        };
        tower(r, -1.0, &pl, ghost, &mut tri, &mut out.lines);
        tower(r, 1.0, &pl, ghost, &mut tri, &mut out.lines);
        if !ghost {
            let back = PlateAt {
                center: Vec2::ZERO,
                heading: 0.0,
                front: false,
            };
            plate(r, back, &pl, ghost, &mut tri, &mut out.lines);
        }
        let at = PlateAt {
            center: front,
            heading: r.psi_rad as f32,
            front: true,
        };
        plate(r, at, &pl, ghost, &mut tri, &mut out.lines);
    }
    if !ghost {
        let mut glass = Bounds::EMPTY;
        bellows(
            r,
            front,
            &pl,
            &mut TriangleSink {
                out: &mut out.translucent,
                bounds: &mut glass,
            },
        );
    }
}

/// A floor grid (10 mm, darker every 50 mm) under `area`, with a 50 mm scale bar.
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
    // Scale bar along the front edge of the grid, drawn as a few parallel strokes with ticks.
    let (bx, by, z) = (x0 + 5.0, y0 + 5.0, 0.2);
    for k in 0..4 {
        let dy = k as f32 * 0.4;
        line(
            lines,
            Vec3::new(bx, by + dy, z),
            Vec3::new(bx + dims::SCALE_BAR_MM, by + dy, z),
            colors::SCALE,
        );
    }
    for x in [bx, bx + dims::SCALE_BAR_MM] {
        line(
            lines,
            Vec3::new(x, by - 2.0, z),
            Vec3::new(x, by + 3.5, z),
            colors::SCALE,
        );
    }
}

/// Fills `out` with the frame for `state`. Buffers are reused and nothing else is allocated,
/// so rebuilding a scene of the same shape into the same `out` allocates nothing.
pub fn build(state: &SceneState, out: &mut SceneData) {
    out.clear();
    let mut bounds = Bounds::EMPTY;
    robot(&state.robot, false, out, &mut bounds);
    if let Some(g) = &state.ghost {
        robot(g, true, out, &mut bounds);
    }
    let mut area = bounds;
    for p in &state.trace_mm {
        area.add(Vec3::new(p[0] as f32, p[1] as f32, 0.0));
    }
    grid(&area, &mut out.lines);
    for w in state.trace_mm.windows(2) {
        let a = Vec3::new(w[0][0] as f32, w[0][1] as f32, 0.3);
        let b = Vec3::new(w[1][0] as f32, w[1][1] as f32, 0.3);
        line(&mut out.lines, a, b, colors::TRACE);
    }
    out.robot_bounds = Some(bounds);
}
