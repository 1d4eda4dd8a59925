//! Text burned into RGBA frames: a caption in the top-left corner on a dark translucent box,
//! so that it reads on any background. Pure functions on a pixel buffer (CPU only), for
//! recordings and for a window's screenshots alike.
//!
//! The text is set in Hack (monospaced, so a changing number does not move the rest of the
//! line), with Ubuntu Light for any character Hack lacks: both are the fonts egui ships, so no
//! font file is read at run time.

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};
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
    let scale = PxScale::from(px);
    let glyphs = lines
        .iter()
        .zip(&origins)
        .flat_map(|(l, o)| l.glyphs.iter().map(move |g| (g, o)));
    for (g, origin) in glyphs {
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
            if !rect.contains(x, y) {
                return;
            }
            let i = (y as usize * w + x as usize) * 4;
            blend(&mut rgba[i..i + 3], TEXT_RGB, coverage.clamp(0.0, 1.0));
        });
    }
    rect
}

/// Whether every character of `text` has a glyph in the caption fonts.
pub fn can_show(text: &str) -> bool {
    fonts().is_some_and(|f| {
        text.chars()
            .filter(|c| !c.is_whitespace() && !c.is_control())
            .all(|c| f.main.glyph_id(c).0 != 0 || f.fallback.glyph_id(c).0 != 0)
    })
}
