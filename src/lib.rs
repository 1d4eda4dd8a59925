//! Peri Studio: the model of the Peri origami crawling robot and the tools built on it.

pub mod analysis;
pub mod app;
/// The command line (natively only: a browser has none).
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod colors;
/// The desktop window (natively only).
#[cfg(not(target_arch = "wasm32"))]
pub mod desktop;
pub mod escape;
pub mod export;
pub mod figures;
pub mod io;
pub mod link;
pub mod model;
pub mod record;
pub mod render;
pub mod report;
pub mod scene;
pub mod sim;
#[cfg(target_arch = "wasm32")]
pub mod web;
