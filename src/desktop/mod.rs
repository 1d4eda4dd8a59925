//! Peri Studio on the desktop: winit owns the event loop and the window ([`window`]), the UI
//! is drawn into a texture of its own and composited with the 3D view ([`compositor`]), and
//! the platform ([`platform::Native`]) runs files, dialogs, fits, recordings and the
//! simulation on threads.

pub mod compositor;
pub mod platform;
pub mod window;

pub use platform::Native;

pub use window::WindowError;

use crate::app::Studio;
use crate::model::params::Params;
use std::sync::Arc;

/// Opens the window on `params` (showing the servo angles, gait and camera of `link`, if
/// given) and runs until it is closed. `PERI_LINK_BASE` sets the site address "Copy link"
/// puts before the design.
pub fn run(params: Params, link: Option<crate::link::Link>) -> Result<(), WindowError> {
    window::run(move |proxy| {
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(window::waker(proxy));
        let platform = Box::new(Native::new(Arc::clone(&wake)));
        let mut studio = Studio::new(params, platform);
        if let Some(link) = &link {
            studio.show_link(link);
        }
        if let Some(base) = std::env::var_os("PERI_LINK_BASE") {
            studio.link_base = base.to_string_lossy().into_owned();
        }
        studio
    })
}
