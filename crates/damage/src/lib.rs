//! Which parts of a screen changed since the last frame egui painted (damage rectangles), for
//! Peri Studio's two painters that keep their last frame: the desktop window's compositor and
//! the page's web painter (a patched eframe, `vendor/eframe`). One implementation with one set
//! of settings for both.
//!
//! On a software rasterizer every pixel egui draws costs CPU time, and most of a frame is the
//! same as the one before. [`DamageTracker`] compares each frame's shapes with the last frame's
//! and collects the bounds of every shape that differs (where the old one was and where the new
//! one is). A painter that keeps its last frame only draws again inside those rectangles:
//! outside them every pixel is what it was.
//!
//! - Same number of shapes (the usual case: the same widgets, some values changed): shape by
//!   shape, in paint order.
//! - Shapes came or went: everything between the common beginning and the common end.
//! - Shapes drawing a texture whose pixels changed are damage though equal: the textures the
//!   painter names each frame, and with [`DamageTracker::user_textures_change`] every user
//!   texture (an application that draws into its own texture every frame, like the page's 3D
//!   view).
//! - A frame with a paint callback, and one after the scale or the screen changed, is drawn
//!   whole; so is one the painter asks to be (egui's own textures set or freed).
//!
//! Bounds are widened by [`MARGIN`] for anti-aliasing feathers, kept within the shape's clip
//! rectangle, snapped out to whole pixels and merged: overlapping ones always, then the pair
//! whose union adds least area until at most [`MAX_RECTS`] are left.

use egui::epaint::{ClippedPrimitive, ClippedShape, Primitive};
use egui::{Color32, Mesh, Rect, Shape, TextureId};

/// Bounds are widened by this much, points, for anti-aliasing feathering and rounding.
pub const MARGIN: f32 = 3.0;

/// At most this many rectangles: more are merged, the pair whose union adds least area first.
pub const MAX_RECTS: usize = 6;

/// What has to be drawn again.
#[derive(Clone, Debug, PartialEq)]
pub enum Damage {
    /// Everything.
    Full,
    /// Only these rectangles (points, snapped to whole pixels, within the screen; empty:
    /// nothing changed).
    Rects(Vec<Rect>),
}

/// Compares frames' shapes and collects the damage until a painter takes it.
#[derive(Debug)]
pub struct DamageTracker {
    last: Vec<ClippedShape>,
    pixels_per_point: f32,
    screen: Rect,
    pending: Damage,
    user_textures_change: bool,
}

impl Default for DamageTracker {
    fn default() -> Self {
        Self {
            last: Vec::new(),
            pixels_per_point: 0.0,
            screen: Rect::NOTHING,
            pending: Damage::Full,
            user_textures_change: false,
        }
    }
}

impl DamageTracker {
    /// A tracker for which shapes drawing any user texture are damage in every frame.
    pub fn user_textures_change() -> Self {
        Self {
            user_textures_change: true,
            ..Self::default()
        }
    }

    /// Adds what changed from the last frame's shapes to `shapes`, drawn at `pixels_per_point`
    /// on `screen` (points). `changed`: textures whose pixels changed since the last frame.
    /// `whole`: draw this frame whole whatever changed.
    pub fn frame(
        &mut self,
        shapes: &[ClippedShape],
        pixels_per_point: f32,
        screen: Rect,
        changed: &[TextureId],
        whole: bool,
    ) {
        let rescaled = pixels_per_point != self.pixels_per_point || screen != self.screen;
        if whole || rescaled || shapes.iter().any(|s| has_callback(&s.shape)) {
            self.pending = Damage::Full;
        }
        self.pixels_per_point = pixels_per_point;
        self.screen = screen;
        if let Damage::Rects(rects) = &mut self.pending {
            let volatile = |id: TextureId| {
                changed.contains(&id)
                    || (self.user_textures_change && matches!(id, TextureId::User(_)))
            };
            let mut add = |c: &ClippedShape, only_volatile: bool| {
                let mut r = Rect::NOTHING;
                if only_volatile {
                    volatile_bounds(&c.shape, &volatile, &mut r);
                } else {
                    r = c.shape.visual_bounding_rect();
                }
                if let Some(r) = extent(c, r) {
                    let r = snap(r, pixels_per_point).intersect(screen);
                    if r.is_positive() {
                        insert(rects, r);
                    }
                }
            };
            let (old, new) = (&self.last[..], shapes);
            if old.len() == new.len() {
                for (a, b) in old.iter().zip(new) {
                    if a != b {
                        add(a, false);
                        add(b, false);
                    } else {
                        add(b, true);
                    }
                }
            } else {
                let prefix = old.iter().zip(new).take_while(|(a, b)| a == b).count();
                let suffix = old[prefix..]
                    .iter()
                    .rev()
                    .zip(new[prefix..].iter().rev())
                    .take_while(|(a, b)| a == b)
                    .count();
                for c in old[prefix..old.len() - suffix]
                    .iter()
                    .chain(&new[prefix..new.len() - suffix])
                {
                    add(c, false);
                }
                for c in new[..prefix].iter().chain(&new[new.len() - suffix..]) {
                    add(c, true);
                }
            }
        }
        self.last.clear();
        self.last.extend_from_slice(shapes);
    }

    /// The damage since the last call, for the painter (the next is empty until shapes change).
    pub fn take(&mut self) -> Damage {
        std::mem::replace(&mut self.pending, Damage::Rects(Vec::new()))
    }
}

/// Where `bounds` (a shape's, in its own space) may paint, in points: moved by the shape's
/// transform, widened by [`MARGIN`], within its clip rectangle (half a pixel beyond it at
/// most, where a painter rounds the rectangle to pixels). `None`: nowhere.
fn extent(c: &ClippedShape, bounds: Rect) -> Option<Rect> {
    if !bounds.is_finite() || bounds.min.x > bounds.max.x || bounds.min.y > bounds.max.y {
        return None;
    }
    let r = c
        .transform_after_tessellation
        .mul_rect(bounds)
        .expand(MARGIN)
        .intersect(c.clip_rect.expand(1.0));
    r.is_positive().then_some(r)
}

/// Whether `shape` is or holds a paint callback.
fn has_callback(shape: &Shape) -> bool {
    match shape {
        Shape::Vec(shapes) => shapes.iter().any(has_callback),
        Shape::Callback(_) => true,
        _ => false,
    }
}

/// Adds to `r` the bounds of the parts of `shape` that draw a texture `volatile` names.
fn volatile_bounds(shape: &Shape, volatile: &dyn Fn(TextureId) -> bool, r: &mut Rect) {
    match shape {
        Shape::Vec(shapes) => {
            for shape in shapes {
                volatile_bounds(shape, volatile, r);
            }
        }
        other => {
            if volatile(other.texture_id()) {
                *r |= other.visual_bounding_rect();
            }
        }
    }
}

/// The smallest rectangle of whole pixels around `r`.
fn snap(r: Rect, pixels_per_point: f32) -> Rect {
    let p = pixels_per_point;
    Rect::from_min_max(
        egui::pos2((r.min.x * p).floor() / p, (r.min.y * p).floor() / p),
        egui::pos2((r.max.x * p).ceil() / p, (r.max.y * p).ceil() / p),
    )
}

/// Adds `r` to `rects`, merging rectangles that overlap and keeping at most [`MAX_RECTS`].
fn insert(rects: &mut Vec<Rect>, r: Rect) {
    rects.push(r);
    loop {
        let mut merge = None;
        'pairs: for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                if rects[i].intersects(rects[j]) {
                    merge = Some((i, j));
                    break 'pairs;
                }
            }
        }
        if merge.is_none() && rects.len() > MAX_RECTS {
            let mut best = (f32::INFINITY, 0, 1);
            for i in 0..rects.len() {
                for j in i + 1..rects.len() {
                    let added = rects[i].union(rects[j]).area() - rects[i].area() - rects[j].area();
                    if added < best.0 {
                        best = (added, i, j);
                    }
                }
            }
            merge = Some((best.1, best.2));
        }
        let Some((i, j)) = merge else {
            return;
        };
        let other = rects.swap_remove(j);
        rects[i] = rects[i].union(other);
    }
}

/// The shapes that draw the damaged `rects` again (after a painter cleared them): every shape
/// that reaches into one, clipped to it. For a painter that tessellates after choosing.
pub fn redraw_shapes(shapes: &[ClippedShape], rects: &[Rect]) -> Vec<ClippedShape> {
    let mut out = Vec::new();
    for &r in rects {
        for c in shapes {
            if extent(c, c.shape.visual_bounding_rect()).is_some_and(|e| e.intersects(r)) {
                let mut c = c.clone();
                c.clip_rect = c.clip_rect.intersect(r);
                out.push(c);
            }
        }
    }
    out
}

/// The primitives that draw the damaged `rects` again over the last frame, for a painter that
/// has tessellated already: for each rectangle one filling it with `clear`, then every
/// primitive's triangles that touch it, clipped to it.
pub fn redraw_primitives(
    primitives: &[ClippedPrimitive],
    rects: &[Rect],
    clear: Color32,
) -> Vec<ClippedPrimitive> {
    let mut out = Vec::new();
    for &d in rects {
        let mut fill = Mesh::default();
        fill.add_colored_rect(d, clear);
        out.push(ClippedPrimitive {
            clip_rect: d,
            primitive: Primitive::Mesh(fill),
        });
        for p in primitives {
            let clip = p.clip_rect.intersect(d);
            if !clip.is_positive() {
                continue;
            }
            match &p.primitive {
                Primitive::Mesh(mesh) => {
                    let mesh = triangles_in(mesh, clip);
                    if !mesh.indices.is_empty() {
                        out.push(ClippedPrimitive {
                            clip_rect: clip,
                            primitive: Primitive::Mesh(mesh),
                        });
                    }
                }
                Primitive::Callback(callback) => out.push(ClippedPrimitive {
                    clip_rect: clip,
                    primitive: Primitive::Callback(callback.clone()),
                }),
            }
        }
    }
    out
}

/// The triangles of `mesh` whose bounds meet `clip`, with only the vertices they use.
fn triangles_in(mesh: &Mesh, clip: Rect) -> Mesh {
    let mut out = Mesh::with_texture(mesh.texture_id);
    let mut index = vec![u32::MAX; mesh.vertices.len()];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.vertices[i as usize].pos);
        let bounds = Rect::from_min_max(a.min(b).min(c), a.max(b).max(c));
        if !bounds.intersects(clip) {
            continue;
        }
        for &i in t {
            let slot = &mut index[i as usize];
            if *slot == u32::MAX {
                *slot = out.vertices.len() as u32;
                out.vertices.push(mesh.vertices[i as usize]);
            }
            out.indices.push(*slot);
        }
    }
    out
}

/// A rectangle of whole pixels, points → pixels: x, y, width, height.
pub fn pixel_rect(r: Rect, pixels_per_point: f32) -> [u32; 4] {
    let p = pixels_per_point;
    let (x, y) = ((r.min.x * p).round(), (r.min.y * p).round());
    let (x1, y1) = ((r.max.x * p).round(), (r.max.y * p).round());
    [x as u32, y as u32, (x1 - x) as u32, (y1 - y) as u32]
}
