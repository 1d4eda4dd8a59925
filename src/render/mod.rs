//! wgpu rendering: one code path for the window and for offscreen frames.

pub mod compose;
pub mod context;
pub mod headless;
pub mod renderer;

pub use context::GpuContext;
pub use headless::Headless;
pub use renderer::Renderer;

/// The full-viewport copy shaders: the window's compositor, and the gamma copy of a target for
/// a UI on a device that cannot view it without sRGB decoding ([`Headless::gamma_view`]).
pub const COMPOSE_WGSL: &str = include_str!("../../shaders/compose.wgsl");

/// A rendering failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    #[error("{0}")]
    NoAdapter(String),
    #[error("graphics device error: {0}")]
    Device(String),
    #[error("{0}")]
    Backend(String),
    #[error("bad image size {0}")]
    Size(String),
}
