//! Peri Studio's window: winit owns the event loop, egui draws the panels over the 3D view
//! (the headless renderer's target on the window's device, composited under the UI), the
//! simulation thread (`crate::sim`) computes what is shown, and the platform
//! ([`platform::Platform`]) does what can block: files, dialogs, recordings.

pub mod command;
pub mod compositor;
pub mod controls;
pub mod diag;
pub mod host;
pub mod numfield;
pub mod platform;
pub mod playback;
pub mod plots;
pub mod readouts;
pub mod recorder;
pub mod state;
pub mod studio;
pub mod view;
#[cfg(not(target_arch = "wasm32"))]
pub mod window;

pub use studio::Studio;
#[cfg(not(target_arch = "wasm32"))]
pub use window::WindowError;

#[cfg(not(target_arch = "wasm32"))]
use crate::model::params::Params;
#[cfg(not(target_arch = "wasm32"))]
use std::sync::Arc;

/// Opens the window on `params` (showing the servo angles, gait and camera of `link`, if
/// given) and runs until it is closed. `PERI_LINK_BASE` sets the site address "Copy link"
/// puts before the design.
#[cfg(not(target_arch = "wasm32"))]
pub fn run(params: Params, link: Option<crate::link::Link>) -> Result<(), WindowError> {
    window::run(move |proxy| {
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(window::waker(proxy));
        let platform = Box::new(platform::Native::new(Arc::clone(&wake)));
        let mut studio = Studio::new(params, platform, wake);
        if let Some(link) = &link {
            studio.show_link(link);
        }
        if let Some(base) = std::env::var_os("PERI_LINK_BASE") {
            studio.link_base = base.to_string_lossy().into_owned();
        }
        studio
    })
}
