//! Plain vertex data the renderer uploads as is (`#[repr(C)]`, mirrored by the WGSL structs).

use glam::Vec3;

/// A lit triangle vertex.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub color: [f32; 4],
}

/// An unlit line vertex (line lists: two vertices a segment).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    pub position: [f32; 3],
    pub color: [f32; 4],
}

/// Axis-aligned bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    pub const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn add(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, o: &Bounds) -> Bounds {
        Bounds {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    pub fn radius(&self) -> f32 {
        0.5 * (self.max - self.min).length()
    }
}

/// Triangles (three vertices each, flat-shaded) and lines of one frame. Buffers are cleared
/// and refilled, so a steady animation allocates nothing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneData {
    /// Opaque triangles.
    pub opaque: Vec<MeshVertex>,
    /// Alpha-blended triangles (bellows, ghost), drawn after the opaque ones.
    pub translucent: Vec<MeshVertex>,
    /// Line segments (creases, grid, trace).
    pub lines: Vec<LineVertex>,
    /// Opaque triangles on the floor that are not part of the robot (not in its bounds): the
    /// scale bar and its end ticks.
    pub marks: Vec<MeshVertex>,
    /// Triangles drawn last, over everything else (no depth test, back faces culled, alpha
    /// blended): the link chain's rods and joints.
    pub overlay: Vec<MeshVertex>,
    /// Line segments drawn over everything else: the link chain's centre lines and angle marks.
    pub overlay_lines: Vec<LineVertex>,
    /// Bounds of the robot (and its ghost), for framing the camera.
    pub robot_bounds: Option<Bounds>,
    /// The scale bar's four corners on the floor (without its end ticks), the first two along
    /// its outer edge, away from the robot.
    pub scale_bar: Option<[Vec3; 4]>,
    /// The scale bar's length as text ("50 mm") and where to write it: a point on the floor
    /// beside the middle of the bar, just beyond the outer ends of its ticks (a label reads
    /// best on the side of this point away from the bar). Drawn by whoever shows the frame:
    /// the 3D pipeline draws no text. (`clear` empties the text in place.)
    pub scale_label: Option<(Vec3, String)>,
}

impl SceneData {
    /// What a camera should frame: the robot (and its ghost) and the path on the floor.
    pub fn view_bounds(&self, state: &super::SceneState) -> Bounds {
        let mut b = self.robot_bounds.unwrap_or(Bounds::EMPTY);
        for p in &state.trace_mm {
            b.add(Vec3::new(p[0] as f32, p[1] as f32, 0.0));
        }
        b
    }

    pub fn clear(&mut self) {
        self.opaque.clear();
        self.translucent.clear();
        self.lines.clear();
        self.overlay.clear();
        self.overlay_lines.clear();
        self.marks.clear();
        self.robot_bounds = None;
        self.scale_bar = None;
        // The label's text is kept, so that the next frame writes it into the same buffer.
        if let Some((_, text)) = &mut self.scale_label {
            text.clear();
        }
    }

    /// Sets the scale bar's label: `length_mm` written "N mm", at `anchor`. Rewrites the text
    /// in place, so that a steady animation allocates nothing.
    pub fn set_scale_label(&mut self, anchor: Vec3, length_mm: f32) {
        use std::fmt::Write;
        let (at, text) = self
            .scale_label
            .get_or_insert_with(|| (anchor, String::new()));
        *at = anchor;
        text.clear();
        // Writing into a String cannot fail.
        let _ = write!(text, "{length_mm} mm");
    }
}

/// Appends flat-shaded triangles to a vertex list.
pub struct TriangleSink<'a> {
    pub out: &'a mut Vec<MeshVertex>,
    pub bounds: &'a mut Bounds,
}

impl TriangleSink<'_> {
    /// One triangle with its face normal.
    pub fn triangle(&mut self, a: Vec3, b: Vec3, c: Vec3, color: [f32; 4]) {
        self.shaded_triangle([a, b, c], [color; 3]);
    }

    /// One triangle with its face normal and a colour at each corner (interpolated between).
    pub fn shaded_triangle(&mut self, p: [Vec3; 3], colors: [[f32; 4]; 3]) {
        let [a, b, c] = p;
        let n = (b - a).cross(c - a).normalize_or_zero();
        for (p, color) in p.into_iter().zip(colors) {
            self.bounds.add(p);
            self.out.push(MeshVertex {
                position: p.to_array(),
                normal: n.to_array(),
                color,
            });
        }
    }

    /// A planar quad a-b-c-d (counter-clockwise seen from its front).
    pub fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, color: [f32; 4]) {
        self.triangle(a, b, c, color);
        self.triangle(a, c, d, color);
    }

    /// A box with centre `c`, unit axes `ax` and half-extents `h`.
    pub fn cuboid(&mut self, c: Vec3, ax: [Vec3; 3], h: [f32; 3], color: [f32; 4]) {
        use super::geometry::{CUBOID_QUADS, cuboid_corners};
        let v = cuboid_corners(c.as_dvec3(), ax.map(|a| a.as_dvec3()), h.map(f64::from))
            .map(|p| p.as_vec3());
        for [a, b, cc, d] in CUBOID_QUADS {
            self.quad(v[a], v[b], v[cc], v[d], color);
        }
    }
}

/// Appends a line segment.
pub fn line(out: &mut Vec<LineVertex>, a: Vec3, b: Vec3, color: [f32; 4]) {
    out.push(LineVertex {
        position: a.to_array(),
        color,
    });
    out.push(LineVertex {
        position: b.to_array(),
        color,
    });
}
