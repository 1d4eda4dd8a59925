//! Peri Studio's window: winit owns the event loop, egui draws the panels, the headless
//! renderer draws the 3D view into a texture the UI shows, and the simulation thread
//! (`crate::sim`) computes what is shown.

pub mod compositor;
pub mod controls;
pub mod diag;
pub mod playback;
pub mod readouts;
pub mod recorder;
pub mod studio;
pub mod view;
pub mod window;

pub use studio::Studio;
pub use window::WindowError;

use crate::model::params::Params;

/// Opens the window on `params` and runs until it is closed.
pub fn run(params: Params) -> Result<(), WindowError> {
    window::run(move |proxy| Studio::new(params, window::waker(proxy)))
}
