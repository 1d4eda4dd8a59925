//! Turns model states into plain vertex data (CPU only; no GPU needed to build or test it).

pub mod anim;
pub mod build;
pub mod camera;
pub mod compose;
pub mod geometry;
pub mod mesh;
pub mod state;

pub use build::{SceneOptions, build, build_with, floor_items};
pub use mesh::{Bounds, LineVertex, MeshVertex, SceneData};
pub use state::{CellPhase, CellShape, RobotShape, SceneState};
