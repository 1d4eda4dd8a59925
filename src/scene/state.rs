//! What the scene draws, as plain values taken from the model: cell heights, twists and
//! phases, the vector-loop angles, the back plate's place on the floor and which feet grip.

use crate::model::params::CELLS_PER_TOWER;
use crate::model::robot::{FloorPose, Robot, RobotPose};

/// Where a cell is in its deployment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellPhase {
    /// Not reached yet by the servo: folded.
    Folded,
    /// Being driven now.
    Active,
    /// Handed over: frozen at the height it reached.
    Deployed,
}

/// One Kresling cell as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellShape {
    /// Height H, mm.
    pub height_mm: f64,
    /// Twist θ between its bottom and top polygons, rad.
    pub twist_rad: f64,
    pub phase: CellPhase,
}

/// The robot as drawn, in the back plate's frame (origin at its centre, +Y forward, +X right).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotShape {
    pub sides: usize,
    pub radius_mm: f64,
    pub folded_height_mm: f64,
    pub spacing_mm: f64,
    /// Cells 1 (back) … 6 (front) of each tower.
    pub left: [CellShape; CELLS_PER_TOWER],
    pub right: [CellShape; CELLS_PER_TOWER],
    /// Middle-link heading β and front-plate heading ψ, rad.
    pub beta_rad: f64,
    pub psi_rad: f64,
    /// The back plate's pose on the floor.
    pub back: FloorPose,
    /// True while expanding (back feet grip, front feet slide); false while contracting.
    pub expanding: bool,
    /// Whether the left and right halves of the moving plate are sliding (else held by
    /// friction).
    pub sliding: [bool; 2],
}

/// Everything one frame shows.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneState {
    pub robot: RobotShape,
    /// A semi-transparent ghost, e.g. the kinematic model's pose.
    pub ghost: Option<RobotShape>,
    /// Front-plate centroid path on the floor, mm (world frame).
    pub trace_mm: Vec<[f64; 2]>,
}

impl RobotShape {
    /// The shape of a solved pose with servo angles (φL, φR), rad, the back plate at the
    /// floor origin, each cell at the height and twist the model gives it (for the dynamic
    /// model the compliant drive's θ*, which lags the servo; for the kinematic one θ1 − φc).
    pub fn from_pose(robot: &Robot, pose: &RobotPose, phi_l: f64, phi_r: f64) -> RobotShape {
        let t = &robot.tower;
        let c = *t.cell();
        let dtheta = c.twist_rad();
        let tower = |cells: &[f64; CELLS_PER_TOWER], twists: &[f64; CELLS_PER_TOWER], phi: f64| {
            let mut out = [CellShape {
                height_mm: c.h1_mm,
                twist_rad: c.theta1_rad,
                phase: CellPhase::Folded,
            }; CELLS_PER_TOWER];
            for (k, &cell) in t.order.iter().enumerate() {
                let start = k as f64 * dtheta;
                let phase = if phi >= start + dtheta - 1e-9 {
                    CellPhase::Deployed
                } else if phi >= start {
                    CellPhase::Active
                } else {
                    CellPhase::Folded
                };
                let h = c.h1_mm + cells[cell];
                out[cell] = CellShape {
                    height_mm: h,
                    twist_rad: twists[cell],
                    phase,
                };
            }
            out
        };
        RobotShape {
            sides: c.sides,
            radius_mm: c.radius_mm,
            folded_height_mm: c.h1_mm,
            spacing_mm: robot.spacing_mm,
            left: tower(&pose.left.cells_mm, &pose.left.twists_rad, phi_l),
            right: tower(&pose.right.cells_mm, &pose.right.twists_rad, phi_r),
            beta_rad: pose.beta_rad,
            psi_rad: pose.heading_rad,
            back: FloorPose::IDENTITY,
            expanding: true,
            sliding: [false; 2],
        }
    }

    /// The same shape with the moving plate's halves marked as sliding or held.
    pub fn with_sliding(mut self, left: bool, right: bool) -> RobotShape {
        self.sliding = [left, right];
        self
    }

    /// The same shape with its back plate at another place on the floor.
    pub fn placed(mut self, back: FloorPose, expanding: bool) -> RobotShape {
        self.back = back;
        self.expanding = expanding;
        self
    }

    /// Mirror image in the robot's long axis (left ↔ right, headings negated).
    pub fn mirrored(&self) -> RobotShape {
        let mut m = self.clone();
        m.left = self.right;
        m.right = self.left;
        m.beta_rad = -self.beta_rad;
        m.psi_rad = -self.psi_rad;
        m.back = FloorPose {
            x_mm: -self.back.x_mm,
            y_mm: self.back.y_mm,
            heading_rad: -self.back.heading_rad,
        };
        m
    }
}
