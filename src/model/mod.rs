//! The physics of Peri (PHYSICS.md): pure functions and values, no I/O, no GPU, no UI.

pub mod drive;
pub mod kresling;
pub mod params;
pub mod ode;
pub mod tower;
pub mod linkage;
pub mod robot;
pub mod design;
pub mod validate;
