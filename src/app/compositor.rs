//! The window's compositor: the 3D view and the UI meet on the window's image, and the UI is
//! drawn again only where it changed since the last frame.
//!
//! On a CPU adapter (Mesa's lavapipe / llvmpipe) egui's fragment shader costs about 40 ns a
//! pixel on two cores: drawing the whole 1280×800 UI takes ~40 ms, and showing the 3D view
//! through it as an image another ~20 ms. So the 3D view is not an egui image: the UI leaves
//! its place transparent, and a one-line shader (`shaders/compose.wgsl`) copies the 3D target
//! and then the UI texture over it onto the window. The UI lives in a texture of the window's
//! size; each frame the rectangles whose shapes differ from the last frame's are cleared and
//! drawn again into it. egui-wgpu draws whole frames and egui reports no damage regions, so
//! this is done here.
//!
//! Correctness: a pixel outside every damaged rectangle is covered by the same shapes, in the
//! same order, as in the last frame, so it keeps its colour. Shapes are compared as values;
//! those drawn from a texture whose contents changed count as changed, and any change of a
//! texture egui manages (the font atlas) redraws everything.

use crate::render::headless::DisplayView;
use egui::epaint::{ClippedShape, Shape};
use egui::{Rect, TextureId};

/// The UI texture's format (egui draws into it with its gamma-space shader).
pub const UI_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

pub const COMPOSE_WGSL: &str = include_str!("../../shaders/compose.wgsl");

/// More damaged rectangles than this are merged into their bounding box.
const MAX_RECTS: usize = 24;

/// Where a shape may paint, in points: its visual bounds (with a margin for anti-aliasing
/// feathers) within its clip rectangle. `None` when it paints nothing.
fn extent(c: &ClippedShape) -> Option<Rect> {
    let b = c.shape.visual_bounding_rect();
    if !b.is_finite() || b.min.x > b.max.x || b.min.y > b.max.y {
        return None;
    }
    let b = c.transform_after_tessellation.mul_rect(b).expand(2.0);
    let r = b.intersect(c.clip_rect.expand(1.0));
    (r.width() > 0.0 && r.height() > 0.0).then_some(r)
}

fn uses(shape: &Shape, textures: &[TextureId]) -> bool {
    match shape {
        Shape::Vec(v) => v.iter().any(|s| uses(s, textures)),
        s => textures.contains(&s.texture_id()),
    }
}

/// The rectangles (points) whose pixels may differ between the frame drawn from `old` and the
/// one drawn from `new`, merged where they touch. Shapes drawn from one of `changed` textures
/// count as changed even when equal.
pub fn damage(old: &[ClippedShape], new: &[ClippedShape], changed: &[TextureId]) -> Vec<Rect> {
    let mut rects = Vec::new();
    let mut add = |c: &ClippedShape| {
        if let Some(r) = extent(c) {
            rects.push(r);
        }
    };
    if old.len() == new.len() {
        // The usual case (same widgets, some values changed): shape by shape.
        for (a, b) in old.iter().zip(new) {
            if a != b || uses(&b.shape, changed) {
                add(a);
                add(b);
            }
        }
    } else {
        // Shapes came or went: everything between the common beginning and the common end.
        let prefix = old.iter().zip(new).take_while(|(a, b)| a == b).count();
        let suffix = old[prefix..]
            .iter()
            .rev()
            .zip(new[prefix..].iter().rev())
            .take_while(|(a, b)| a == b)
            .count();
        for c in &old[prefix..old.len() - suffix] {
            add(c);
        }
        for c in &new[prefix..new.len() - suffix] {
            add(c);
        }
        for c in new[..prefix].iter().chain(&new[new.len() - suffix..]) {
            if uses(&c.shape, changed) {
                add(c);
            }
        }
    }
    merge(rects)
}

/// Merges rectangles that overlap or nearly touch, until none do.
fn merge(mut rects: Vec<Rect>) -> Vec<Rect> {
    let mut merged = true;
    while merged {
        merged = false;
        'outer: for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                if rects[i].expand(4.0).intersects(rects[j]) {
                    rects[i] = rects[i].union(rects[j]);
                    rects.swap_remove(j);
                    merged = true;
                    break 'outer;
                }
            }
        }
    }
    if rects.len() > MAX_RECTS {
        let all = rects.iter().fold(Rect::NOTHING, |a, r| a.union(*r));
        rects = vec![all];
    }
    rects
}

/// `r` grown to whole pixels and kept inside the screen, in points.
fn to_pixels(r: Rect, ppp: f32, screen: Rect) -> Rect {
    let px = |v: f32, up: bool| if up { (v * ppp).ceil() } else { (v * ppp).floor() } / ppp;
    Rect::from_min_max(
        egui::pos2(px(r.min.x, false), px(r.min.y, false)),
        egui::pos2(px(r.max.x, true), px(r.max.y, true)),
    )
    .intersect(screen)
}

/// The shapes that redraw `rects` (after they are cleared): every shape that reaches into
/// one, clipped to it.
fn redraw_shapes(shapes: &[ClippedShape], rects: &[Rect]) -> Vec<ClippedShape> {
    let mut out = Vec::new();
    for &r in rects {
        for c in shapes {
            if extent(c).is_some_and(|e| e.intersects(r)) {
                let mut c = c.clone();
                c.clip_rect = c.clip_rect.intersect(r);
                out.push(c);
            }
        }
    }
    out
}

/// A pixel rectangle: x, y, width, height.
pub type PixelRect = [u32; 4];

fn pixel_rect(r: Rect, ppp: f32) -> PixelRect {
    let (x, y) = ((r.min.x * ppp).round(), (r.min.y * ppp).round());
    let (x1, y1) = ((r.max.x * ppp).round(), (r.max.y * ppp).round());
    [x as u32, y as u32, (x1 - x) as u32, (y1 - y) as u32]
}

/// The UI's texture, the last frame's shapes, and the compositing pipelines.
pub struct Compositor {
    target: Option<Target>,
    previous: Vec<ClippedShape>,
    previous_ppp: f32,
    layout: wgpu::BindGroupLayout,
    /// Copies into the window's image: opaque (the 3D view) and premultiplied over (the UI).
    copy: wgpu::RenderPipeline,
    /// The opaque copy of a 3D view sampled through an sRGB view, which decodes it: encodes
    /// it again, so that the window gets the target's own bytes (GL, where the target cannot
    /// be viewed as plain RGBA8).
    copy_encoded: wgpu::RenderPipeline,
    over: wgpu::RenderPipeline,
    /// Clears rectangles of the UI texture to transparent.
    clear: wgpu::RenderPipeline,
}

struct Target {
    size: [u32; 2],
    view: wgpu::TextureView,
    bind: wgpu::BindGroup,
}

/// What to draw into the UI texture this frame.
pub struct Frame {
    /// Shapes to tessellate and draw into [`Compositor::view`].
    pub shapes: Vec<ClippedShape>,
    /// The texture is drawn from scratch (clear it first) rather than patched.
    pub full: bool,
    /// Rectangles to clear before the shapes are drawn (when not `full`).
    pub clear: Vec<PixelRect>,
    /// Share of the window drawn again, 0..=1.
    pub share: f64,
}

impl Compositor {
    /// `window` is the format the window's image is viewed as (without sRGB encoding: bytes
    /// are copied as they are).
    pub fn new(device: &wgpu::Device, window: wgpu::TextureFormat) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("compose"),
            source: wgpu::ShaderSource::Wgsl(COMPOSE_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("compose"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compose"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let empty = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compose clear"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        let make = |layout: &wgpu::PipelineLayout,
                    entry: &str,
                    format: wgpu::TextureFormat,
                    blend: Option<wgpu::BlendState>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
        };
        Compositor {
            target: None,
            previous: Vec::new(),
            previous_ppp: 0.0,
            copy: make(&pipeline_layout, "fs_copy", window, None),
            copy_encoded: make(&pipeline_layout, "fs_copy_srgb", window, None),
            over: make(
                &pipeline_layout,
                "fs_copy",
                window,
                Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
            ),
            clear: make(&empty, "fs_clear", UI_FORMAT, None),
            layout,
        }
    }

    /// Decides what to draw this frame from egui's `shapes`. `force` redraws everything (a
    /// texture egui manages changed); `changed` are textures whose contents changed.
    pub fn frame(
        &mut self,
        device: &wgpu::Device,
        shapes: Vec<ClippedShape>,
        ppp: f32,
        size: [u32; 2],
        force: bool,
        changed: &[TextureId],
    ) -> Frame {
        let mut full = force || ppp != self.previous_ppp;
        if self.target.as_ref().is_none_or(|t| t.size != size) {
            self.resize(device, size);
            full = true;
        }
        let screen = Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(size[0] as f32 / ppp, size[1] as f32 / ppp),
        );
        let frame = if full {
            Frame {
                shapes: shapes.clone(),
                full,
                clear: Vec::new(),
                share: 1.0,
            }
        } else {
            let rects: Vec<Rect> = damage(&self.previous, &shapes, changed)
                .into_iter()
                .map(|r| to_pixels(r, ppp, screen))
                .filter(|r| r.width() > 0.0 && r.height() > 0.0)
                .collect();
            let area: f32 = rects.iter().map(|r| r.area()).sum();
            Frame {
                shapes: redraw_shapes(&shapes, &rects),
                full,
                clear: rects.iter().map(|r| pixel_rect(*r, ppp)).collect(),
                share: (area / screen.area()).min(1.0) as f64,
            }
        };
        self.previous = shapes;
        self.previous_ppp = ppp;
        frame
    }

    fn resize(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ui"),
            size: wgpu::Extent3d {
                width: size[0].max(1),
                height: size[1].max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: UI_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let bind = self.bind(device, &view);
        self.target = Some(Target { size, view, bind });
    }

    fn bind(&self, device: &wgpu::Device, view: &wgpu::TextureView) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compose"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        })
    }

    /// The UI texture, to draw [`Frame::shapes`] into.
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|t| &t.view)
    }

    /// Clears the frame's damaged rectangles in a pass on the UI texture (before egui draws).
    pub fn clear_damage(&self, pass: &mut wgpu::RenderPass<'_>, frame: &Frame) {
        let Some(t) = &self.target else { return };
        pass.set_pipeline(&self.clear);
        for &[x, y, w, h] in &frame.clear {
            let (x, y) = (x.min(t.size[0]), y.min(t.size[1]));
            let (w, h) = (w.min(t.size[0] - x), h.min(t.size[1] - y));
            if w > 0 && h > 0 {
                pass.set_scissor_rect(x, y, w, h);
                pass.draw(0..3, 0..1);
            }
        }
        pass.set_scissor_rect(0, 0, t.size[0], t.size[1]);
    }

    /// Records the pass that puts the 3D view (`scene`: its target and where it goes) and the
    /// UI over it onto the window's image.
    pub fn compose(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        window: &wgpu::TextureView,
        scene: Option<(&DisplayView, PixelRect)>,
    ) {
        let Some(t) = &self.target else { return };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("compose"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: window,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        });
        let [sw, sh] = t.size;
        if let Some((view, [x, y, w, h])) = scene
            && x < sw
            && y < sh
            && w > 0
            && h > 0
        {
            let bind = self.bind(device, &view.view);
            // The window's image is viewed without sRGB encoding: bytes in, bytes out.
            pass.set_pipeline(if view.decodes_srgb {
                &self.copy_encoded
            } else {
                &self.copy
            });
            pass.set_bind_group(0, &bind, &[]);
            // The viewport is the 3D target's own size, so texels map 1:1; the scissor keeps
            // it inside the window.
            pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, w.min(sw - x), h.min(sh - y));
            pass.draw(0..3, 0..1);
            pass.set_viewport(0.0, 0.0, sw as f32, sh as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, sw, sh);
        }
        pass.set_pipeline(&self.over);
        pass.set_bind_group(0, &t.bind, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::Color32;

    fn rect_shape(x: f32, y: f32, c: Color32) -> ClippedShape {
        ClippedShape::new(
            Rect::EVERYTHING,
            Shape::rect_filled(
                Rect::from_min_size(egui::pos2(x, y), egui::vec2(10.0, 10.0)),
                0.0,
                c,
            ),
        )
    }

    #[test]
    fn equal_frames_damage_nothing() {
        let a = vec![
            rect_shape(0.0, 0.0, Color32::RED),
            rect_shape(50.0, 0.0, Color32::RED),
        ];
        assert!(damage(&a, &a.clone(), &[]).is_empty());
    }

    #[test]
    fn a_changed_shape_damages_its_old_and_new_place_only() {
        let a = vec![
            rect_shape(0.0, 0.0, Color32::RED),
            rect_shape(100.0, 0.0, Color32::RED),
        ];
        let mut b = a.clone();
        b[1] = rect_shape(100.0, 50.0, Color32::RED);
        let d = damage(&a, &b, &[]);
        assert_eq!(d.len(), 2, "{d:?}");
        let covers = |x: f32, y: f32| {
            let r = Rect::from_min_size(egui::pos2(x, y), egui::vec2(10.0, 10.0));
            d.iter().any(|d| d.contains_rect(r))
        };
        assert!(covers(100.0, 0.0) && covers(100.0, 50.0));
        let unchanged = Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(10.0, 10.0));
        assert!(d.iter().all(|d| !d.intersects(unchanged)));
    }

    #[test]
    fn an_inserted_shape_damages_from_the_first_difference_to_the_last() {
        let a = vec![
            rect_shape(0.0, 0.0, Color32::RED),
            rect_shape(200.0, 0.0, Color32::RED),
            rect_shape(400.0, 0.0, Color32::RED),
        ];
        let mut b = a.clone();
        b.insert(1, rect_shape(100.0, 0.0, Color32::BLUE));
        let d = damage(&a, &b, &[]);
        let all = d.iter().fold(Rect::NOTHING, |u, r| u.union(*r));
        assert!(all.contains_rect(Rect::from_min_size(
            egui::pos2(100.0, 0.0),
            egui::vec2(10.0, 10.0)
        )));
        // The common beginning and end are not damaged.
        assert!(!all.intersects(Rect::from_min_size(
            egui::pos2(0.0, 0.0),
            egui::vec2(10.0, 10.0)
        )));
        assert!(!all.intersects(Rect::from_min_size(
            egui::pos2(400.0, 0.0),
            egui::vec2(10.0, 10.0)
        )));
    }

    #[test]
    fn a_shape_from_a_changed_texture_is_damaged_though_equal() {
        let tex = TextureId::User(7);
        let a = vec![ClippedShape::new(
            Rect::EVERYTHING,
            Shape::image(
                tex,
                Rect::from_min_size(egui::pos2(20.0, 20.0), egui::vec2(100.0, 80.0)),
                Rect::from_min_max(egui::Pos2::ZERO, egui::pos2(1.0, 1.0)),
                Color32::WHITE,
            ),
        )];
        assert!(damage(&a, &a, &[]).is_empty());
        let d = damage(&a, &a, &[tex]);
        assert_eq!(d.len(), 1);
        assert!(d[0].contains_rect(Rect::from_min_size(
            egui::pos2(20.0, 20.0),
            egui::vec2(100.0, 80.0)
        )));
    }

    #[test]
    fn damage_is_clipped_and_grown_to_whole_pixels() {
        let mut s = rect_shape(10.3, 10.3, Color32::RED);
        s.clip_rect = Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(15.0, 15.0));
        let d = damage(&[], &[s], &[]);
        assert_eq!(d.len(), 1);
        assert!(d[0].max.x <= 16.0 && d[0].max.y <= 16.0, "{:?}", d[0]);
        let screen = Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(100.0, 100.0));
        let p = to_pixels(
            Rect::from_min_max(egui::pos2(1.2, 1.2), egui::pos2(3.3, 3.3)),
            1.5,
            screen,
        );
        for v in [p.min.x, p.min.y, p.max.x, p.max.y] {
            assert!(((v * 1.5) - (v * 1.5).round()).abs() < 1e-4, "{p:?}");
        }
        assert!(p.contains_rect(Rect::from_min_max(
            egui::pos2(1.2, 1.2),
            egui::pos2(3.3, 3.3)
        )));
    }

    #[test]
    fn redrawn_shapes_are_those_reaching_in_clipped_to_the_rectangle() {
        let shapes = vec![
            rect_shape(0.0, 0.0, Color32::RED),
            rect_shape(100.0, 0.0, Color32::RED),
        ];
        let r = Rect::from_min_size(egui::pos2(95.0, 0.0), egui::vec2(20.0, 20.0));
        let out = redraw_shapes(&shapes, &[r]);
        assert_eq!(out.len(), 1, "the one shape that reaches in");
        assert_eq!(out[0].shape, shapes[1].shape);
        assert!(out.iter().all(|c| r.contains_rect(c.clip_rect)));
    }
}
