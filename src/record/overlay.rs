//! Text burned into RGBA frames: a caption in the top-left corner on a dark translucent box,
//! so that it reads on any background, and the scale bar's length beside the bar. Pure
//! functions on a pixel buffer (CPU only), for recordings and for a window's screenshots alike.
//!
//! The text is set in Hack (monospaced, so a changing number does not move the rest of the
//! line), with Ubuntu Light for any character Hack lacks: both are the fonts egui ships, so no
//! font file is read at run time.

use crate::scene::SceneData;
use crate::scene::camera::Camera;
use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};
use glam::{Vec2, Vec3};
use std::sync::OnceLock;

/// A rectangle of pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelRect {
    /// Whether pixel (x, y) is inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x && y >= self.y && x - self.x < self.width && y - self.y < self.height
    }

    pub fn is_empty(&self) -> bool {
        self.width == 0 || self.height == 0
    }
}

/// Colour of the text, sRGB.
pub const TEXT_RGB: [u8; 3] = [255, 255, 255];
/// Colour of the box behind it, sRGB, and its opacity.
pub const BOX_RGB: [u8; 3] = [0, 0, 0];
pub const BOX_ALPHA: f32 = 0.6;

struct Fonts {
    main: FontRef<'static>,
    fallback: FontRef<'static>,
}

fn fonts() -> Option<&'static Fonts> {
    static FONTS: OnceLock<Option<Fonts>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            Some(Fonts {
                main: FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR).ok()?,
                fallback: FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).ok()?,
            })
        })
        .as_ref()
}

/// One glyph of a laid-out line: which font, which glyph, where its origin is (x from the
/// line's start).
struct Placed {
    fallback: bool,
    id: GlyphId,
    x: f32,
}

/// A line of text laid out at `px` pixels: its glyphs, width, ascent and descent (negative).
struct Line {
    glyphs: Vec<Placed>,
    width: f32,
    ascent: f32,
    descent: f32,
}

fn layout(f: &Fonts, text: &str, px: f32) -> Line {
    let scale = PxScale::from(px);
    let (main, fallback) = (f.main.as_scaled(scale), f.fallback.as_scaled(scale));
    let mut glyphs = Vec::with_capacity(text.len());
    let mut x = 0.0;
    let mut last: Option<(bool, GlyphId)> = None;
    for c in text.chars().filter(|c| !c.is_control()) {
        let id = main.glyph_id(c);
        let (use_fallback, id) = if id.0 == 0 && fallback.glyph_id(c).0 != 0 {
            (true, fallback.glyph_id(c))
        } else {
            (false, id)
        };
        if let Some((lf, lid)) = last
            && lf == use_fallback
        {
            x += if use_fallback {
                fallback.kern(lid, id)
            } else {
                main.kern(lid, id)
            };
        }
        glyphs.push(Placed {
            fallback: use_fallback,
            id,
            x,
        });
        x += if use_fallback {
            fallback.h_advance(id)
        } else {
            main.h_advance(id)
        };
        last = Some((use_fallback, id));
    }
    Line {
        glyphs,
        width: x,
        ascent: main.ascent(),
        descent: main.descent(),
    }
}

/// Separator of a caption's fields, where a line too wide for the frame is broken.
const FIELD_BREAK: &str = "  ";

/// The lines to set `text` in: its own lines, or, where one line would need a text size
/// under `px` to fit `room` pixels, broken in two at the field break nearest its middle.
fn lines_for(f: &Fonts, text: &str, px: f32, room: f32) -> Vec<String> {
    let own: Vec<&str> = text.lines().collect();
    if own.len() != 1 || layout(f, own[0], px).width <= room {
        return own.iter().map(|l| l.to_string()).collect();
    }
    let line = own[0];
    let mid = line.len() / 2;
    let split = line
        .match_indices(FIELD_BREAK)
        .map(|(i, _)| i)
        .min_by_key(|&i| i.abs_diff(mid));
    match split {
        Some(i) => vec![
            line[..i].trim_end().to_string(),
            line[i..].trim_start().to_string(),
        ],
        None => vec![line.to_string()],
    }
}

/// A caption laid out for a frame: the box, the lines, the text size and each line's
/// baseline origin.
struct Placement {
    rect: PixelRect,
    lines: Vec<Line>,
    px: f32,
    origins: Vec<[f32; 2]>,
}

/// Text size 1/30 of the frame's height (36 px at 1080), 12..=72 px; a line too wide for the
/// frame is broken in two, and the text made smaller if it still does not fit.
fn place(f: &Fonts, text: &str, width: u32, height: u32) -> Placement {
    let base = (height as f32 / 30.0).clamp(12.0, 72.0);
    // Padding and margin are each half the text size: 2 × text size beside the text.
    let room = (width as f32 - 2.0 * base).max(1.0);
    let texts = lines_for(f, text, base, room);
    let widest = texts
        .iter()
        .map(|t| layout(f, t, base).width / base)
        .fold(0.0, f32::max);
    let px = base.min(width as f32 / (widest + 2.0)).max(4.0);
    let lines: Vec<Line> = texts.iter().map(|t| layout(f, t, px)).collect();
    let (pad, margin) = ((0.5 * px).round(), (0.5 * px).round());
    let line_h = lines.first().map_or(px, |l| (l.ascent - l.descent) * 1.1);
    let text_w = lines.iter().map(|l| l.width).fold(0.0, f32::max);
    let box_w = (text_w + 2.0 * pad).ceil();
    let box_h = (line_h * lines.len() as f32 + 2.0 * pad).ceil();
    let clip = |v: f32, max: u32| (v.max(0.0) as u32).min(max);
    let x = clip(margin, width);
    let y = clip(margin, height);
    let rect = PixelRect {
        x,
        y,
        width: clip(box_w, width - x),
        height: clip(box_h, height - y),
    };
    let origins = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            [
                x as f32 + pad,
                y as f32 + pad + l.ascent + i as f32 * line_h,
            ]
        })
        .collect();
    Placement {
        rect,
        lines,
        px,
        origins,
    }
}

/// Where `caption` would put its box on a `width` × `height` frame (nothing drawn).
pub fn caption_rect(text: &str, width: u32, height: u32) -> PixelRect {
    match fonts() {
        Some(f) if !text.is_empty() && width > 0 && height > 0 => {
            place(f, text, width, height).rect
        }
        _ => PixelRect::default(),
    }
}

fn blend(dst: &mut [u8], rgb: [u8; 3], a: f32) {
    for (d, s) in dst.iter_mut().zip(rgb) {
        *d = (*d as f32 + (s as f32 - *d as f32) * a).round() as u8;
    }
}

/// Burns a caption into the top-left corner of an RGBA8 frame (rows top to bottom, `width` ×
/// `height` × 4 bytes): a dark translucent box, then the text alpha-blended on it. The text
/// is one line or several (`\n`); a line too wide for the frame is broken in two where its
/// fields are separated by two spaces.
/// Only pixels inside the returned box change (their alpha is left as it was). A buffer of
/// the wrong size, an empty text or an empty frame is left alone (an empty box is returned).
pub fn caption(rgba: &mut [u8], width: u32, height: u32, text: &str) -> PixelRect {
    let w = width as usize;
    if text.is_empty() || w == 0 || height == 0 || rgba.len() != w * height as usize * 4 {
        return PixelRect::default();
    }
    let Some(f) = fonts() else {
        return PixelRect::default();
    };
    let Placement {
        rect,
        lines,
        px,
        origins,
    } = place(f, text, width, height);
    if rect.is_empty() {
        return rect;
    }
    for y in rect.y..rect.y + rect.height {
        let row = y as usize * w * 4;
        let span = &mut rgba[row + rect.x as usize * 4..row + (rect.x + rect.width) as usize * 4];
        for p in span.chunks_exact_mut(4) {
            blend(&mut p[..3], BOX_RGB, BOX_ALPHA);
        }
    }
    for (line, origin) in lines.iter().zip(&origins) {
        draw_line(rgba, width, f, line, px, *origin, rect, TEXT_RGB);
    }
    rect
}

/// Alpha-blends the glyphs of `line` (laid out at `px`) in `rgb` into an RGBA8 frame
/// `width` pixels wide, its baseline starting at `origin`; only pixels inside `clip` change.
#[allow(clippy::too_many_arguments)]
fn draw_line(
    rgba: &mut [u8],
    width: u32,
    f: &Fonts,
    line: &Line,
    px: f32,
    origin: [f32; 2],
    clip: PixelRect,
    rgb: [u8; 3],
) {
    let w = width as usize;
    let scale = PxScale::from(px);
    for g in &line.glyphs {
        let font = if g.fallback { &f.fallback } else { &f.main };
        let glyph =
            g.id.with_scale_and_position(scale, point(origin[0] + g.x, origin[1]));
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let (x, y) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
            let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) else {
                return;
            };
            if !clip.contains(x, y) {
                return;
            }
            let i = (y as usize * w + x as usize) * 4;
            blend(&mut rgba[i..i + 3], rgb, coverage.clamp(0.0, 1.0));
        });
    }
}

/// Colour of the scale bar's label, sRGB: the bar's black.
pub const LABEL_RGB: [u8; 3] = [0, 0, 0];

/// The label's text height as a share of the bar's length seen face-on at its distance ("50
/// mm" is then about half as long as the bar), and the text heights it is drawn at: below the
/// smallest it could not be read and is left out.
const LABEL_PX_PER_BAR: f32 = 1.0 / 6.0;
const LABEL_MIN_PX: f32 = 9.0;
const LABEL_MAX_PX: f32 = 256.0;

/// The scale bar's label laid out for a frame: the box, the line, its text size and baseline
/// origin.
struct LabelPlacement {
    rect: PixelRect,
    line: Line,
    px: f32,
    origin: [f32; 2],
}

/// Lays out the scale bar's label (`SceneData::scale_label`) for a `width` × `height` frame
/// drawn with `camera`, its nearest edge at the anchor and the rest beyond it, away from the
/// bar: perpendicular to the bar on screen where the bar is longer there than the label, else
/// (a bar seen end-on) the way the floor leads away from the robot. Its size follows the bar's
/// distance from the camera, not its angle, so that a foreshortened bar is still labelled
/// legibly. `None` where the scene has no label, the bar is not in front of the camera, or it
/// is too far away for a readable label.
fn place_label(
    f: &Fonts,
    data: &SceneData,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Option<LabelPlacement> {
    let (anchor, text) = data.scale_label.as_ref()?;
    let corners = data.scale_bar?;
    if text.is_empty() || width == 0 || height == 0 {
        return None;
    }
    let size = (width, height);
    let project = |p: Vec3| camera.to_pixels(p, size);
    let bar_mm = (corners[1] - corners[0]).length();
    let outer = 0.5 * (corners[0] + corners[1]);
    let distance = (outer - camera.eye()).length();
    let px_per_mm = 0.5 * height as f32 / (0.5 * camera.fov_y).tan() / distance;
    let px = px_per_mm * bar_mm * LABEL_PX_PER_BAR;
    if px.is_nan() || px < LABEL_MIN_PX {
        return None;
    }
    let px = px.min(LABEL_MAX_PX);
    let line = layout(f, text, px);
    let a = project(*anchor)?;
    let along = project(corners[1])? - project(corners[0])?;
    // Away from the robot across the floor, as seen: the bar's outer edge faces that way.
    let across = (corners[3] - corners[0]).normalize_or_zero();
    let away = (project(outer - across * bar_mm)? - project(outer)?).normalize_or(Vec2::Y);
    let direction = if along.length() >= line.width {
        let normal = along.perp().normalize();
        if normal.dot(away) < 0.0 {
            -normal
        } else {
            normal
        }
    } else {
        away
    };
    let (half_w, half_h) = (0.5 * line.width, 0.5 * (line.ascent - line.descent));
    // The box's nearest point to the bar lies a little beyond the anchor.
    let reach = direction.x.abs() * half_w + direction.y.abs() * half_h + 0.15 * px;
    let centre = a + direction * reach;
    let (x0, y0) = (centre.x - half_w, centre.y - half_h);
    let (x1, y1) = (centre.x + half_w, centre.y + half_h);
    let clip = |v: f32, max: u32| v.clamp(0.0, max as f32) as u32;
    let (rx0, ry0) = (clip(x0.floor(), width), clip(y0.floor(), height));
    let (rx1, ry1) = (clip(x1.ceil(), width), clip(y1.ceil(), height));
    let origin = [x0, y0 + line.ascent];
    Some(LabelPlacement {
        rect: PixelRect {
            x: rx0,
            y: ry0,
            width: rx1 - rx0,
            height: ry1 - ry0,
        },
        line,
        px,
        origin,
    })
}

/// Where `scale_label` would write the scale bar's label on a `width` × `height` frame drawn
/// with `camera` (nothing drawn); empty where it writes none.
pub fn scale_label_rect(data: &SceneData, camera: &Camera, width: u32, height: u32) -> PixelRect {
    fonts()
        .and_then(|f| place_label(f, data, camera, width, height))
        .map_or(PixelRect::default(), |p| p.rect)
}

/// Writes the scale bar's length (`SceneData::scale_label`) beside the bar into an RGBA8
/// frame of `data` drawn with `camera` (rows top to bottom, `width` × `height` × 4 bytes), in
/// the bar's black. Only pixels inside the returned box change; it is empty (nothing drawn)
/// where the scene has no label, the bar is too small on screen to label, or the buffer has
/// the wrong size.
pub fn scale_label(
    rgba: &mut [u8],
    width: u32,
    height: u32,
    data: &SceneData,
    camera: &Camera,
) -> PixelRect {
    if rgba.len() != width as usize * height as usize * 4 {
        return PixelRect::default();
    }
    let Some(f) = fonts() else {
        return PixelRect::default();
    };
    let Some(p) = place_label(f, data, camera, width, height) else {
        return PixelRect::default();
    };
    if !p.rect.is_empty() {
        draw_line(rgba, width, f, &p.line, p.px, p.origin, p.rect, LABEL_RGB);
    }
    p.rect
}

/// Whether every character of `text` has a glyph in the caption fonts.
pub fn can_show(text: &str) -> bool {
    fonts().is_some_and(|f| {
        text.chars()
            .filter(|c| !c.is_whitespace() && !c.is_control())
            .all(|c| f.main.glyph_id(c).0 != 0 || f.fallback.glyph_id(c).0 != 0)
    })
}
