//! Every integration test in one binary (one link of wgpu, egui and the model instead of one
//! per file), a module per subject. The allocation-counting test of the scene
//! (`tests/scene_alloc.rs`) stays a binary of its own: it installs a global allocator.

mod common;

mod app_ui;
mod calibration;
mod cell;
mod cli;
mod drive;
mod energy;
mod events;
mod export;
mod figures;
mod fit;
mod friction;
mod host;
mod hostile_cli;
mod hostile_params;
mod input;
mod link;
mod linkage;
mod params;
mod plan;
mod record;
mod render_cli;
mod report;
mod robust;
mod robustness;
mod scene;
mod shaders;
mod sim;
mod snapshots;
mod tolerance;
mod web_e2e;
mod webdriver;
mod window_e2e;
