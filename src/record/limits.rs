//! What a recording allows, defined once: the recorder checks a spec with these functions,
//! and the window's recording form and `peri record` offer the same ranges, so neither refuses
//! what the other accepts. Each refusal is the part of a message after the field's name
//! (` = 0: allowed 1..=120`), so that each caller names the field its own way.

use crate::render::headless::MAX_SIDE;
use std::ops::RangeInclusive;

/// Frames per second of a recording (a GIF allows fewer: `encode::GIF_FPS`).
pub const FPS: RangeInclusive<u32> = 1..=120;

/// Each side of a recording's images, pixels.
pub const SIDE_PX: RangeInclusive<u32> = 1..=MAX_SIDE;

/// The most times slower than real time a recording plays; any slowdown above 0 up to it is
/// allowed.
pub const MAX_SLOWDOWN: f64 = 1000.0;

/// A value outside a recording's limits. Its text is the part of a message after the field's
/// name (` = 0: allowed 1..=120`).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error(" = {0}: allowed {lo}..={hi}", lo = FPS.start(), hi = FPS.end())]
    Fps(u32),
    #[error(" = {0}x{1}: each side must be {lo}..={hi} pixels", lo = SIDE_PX.start(), hi = SIDE_PX.end())]
    Size(u32, u32),
    #[error(" = {0}: expected a finite number")]
    NotFinite(f64),
    #[error(" = {0}: allowed (0, {MAX_SLOWDOWN}]")]
    Slowdown(f64),
}

/// Checks the frame rate.
pub fn fps(fps: u32) -> Result<u32, LimitError> {
    if FPS.contains(&fps) {
        Ok(fps)
    } else {
        Err(LimitError::Fps(fps))
    }
}

/// Checks the image size.
pub fn size(width: u32, height: u32) -> Result<(u32, u32), LimitError> {
    if SIDE_PX.contains(&width) && SIDE_PX.contains(&height) {
        Ok((width, height))
    } else {
        Err(LimitError::Size(width, height))
    }
}

/// Checks the slowdown.
pub fn slowdown(slowdown: f64) -> Result<f64, LimitError> {
    if !slowdown.is_finite() {
        Err(LimitError::NotFinite(slowdown))
    } else if slowdown > 0.0 && slowdown <= MAX_SLOWDOWN {
        Ok(slowdown)
    } else {
        Err(LimitError::Slowdown(slowdown))
    }
}
