//! Peri Studio's UI, the same on the desktop (`crate::desktop`) and in a page (`crate::web`):
//! egui draws the panels over the 3D view ([`host::ViewHost`] draws it), the simulation
//! (`crate::sim`) computes what is shown, and the platform ([`platform::Platform`]) does what
//! can block: files, dialogs, recordings.

pub mod command;
pub mod controls;
pub mod diag;
pub mod drive;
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

pub use studio::Studio;
