//! The colours of the robot and its scene (linear RGBA), the one place they are defined: the 3D
//! view draws with them and the figures name the cells' states in them too (a leaf module:
//! it depends on nothing).

pub const FOLDED: [f32; 4] = [0.30, 0.50, 0.85, 1.0];
pub const ACTIVE: [f32; 4] = [0.95, 0.55, 0.15, 1.0];
pub const DEPLOYED: [f32; 4] = [0.35, 0.72, 0.40, 1.0];
pub const MOUNTAIN: [f32; 4] = [0.55, 0.05, 0.05, 1.0];
pub const VALLEY: [f32; 4] = [0.05, 0.10, 0.45, 1.0];
pub const EDGE: [f32; 4] = [0.12, 0.12, 0.12, 1.0];
pub const PLATE: [f32; 4] = [0.62, 0.64, 0.68, 1.0];
pub const MARKER_BACK: [f32; 4] = [0.05, 0.05, 0.05, 1.0];
pub const MARKER_FRONT: [f32; 4] = [0.90, 0.10, 0.10, 1.0];
/// Foot materials: TangoBlack (high friction) and VeroWhite (low friction).
pub const FOOT_GRIP: [f32; 4] = [0.06, 0.06, 0.06, 1.0];
pub const FOOT_SLIDE: [f32; 4] = [0.93, 0.93, 0.90, 1.0];
pub const BELLOWS: [f32; 4] = [0.75, 0.85, 1.00, 0.22];
pub const GHOST: [f32; 4] = [0.95, 0.95, 1.00, 0.30];
pub const GRID: [f32; 4] = [0.70, 0.72, 0.75, 1.0];
pub const GRID_COARSE: [f32; 4] = [0.45, 0.47, 0.50, 1.0];
pub const SCALE: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
pub const TRACE: [f32; 4] = [0.85, 0.10, 0.75, 1.0];
/// Motion marks ahead of a sliding foot.
pub const SLIDING: [f32; 4] = [0.95, 0.45, 0.0, 1.0];
/// The link chain: rods and their centre lines, joints, the reference rays along the
/// back-plate normal, and the arcs of β and ψ.
pub const LINK: [f32; 4] = [1.0, 0.80, 0.0, 0.92];
pub const JOINT: [f32; 4] = [0.10, 0.10, 0.12, 1.0];
pub const LINK_REFERENCE: [f32; 4] = [0.20, 0.20, 0.22, 1.0];
pub const ANGLE_BETA: [f32; 4] = [0.0, 0.62, 0.70, 1.0];
pub const ANGLE_PSI: [f32; 4] = [0.55, 0.10, 0.90, 1.0];
