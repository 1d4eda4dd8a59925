//! The physics of Peri (docs/model.md): pure functions and values, no I/O, no GPU, no UI.

pub mod design;
pub mod drive;
pub mod events;
pub mod fit;
pub mod kresling;
pub mod linkage;
pub mod number;
pub mod ode;
pub mod params;
pub mod plan;
pub mod robot;
pub mod robust;
pub mod solve1d;
pub mod timeline;
pub mod tolerance;
pub mod tower;
pub mod validate;
