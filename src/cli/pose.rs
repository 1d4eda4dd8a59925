//! `peri pose`: both servos from rest to fixed angles.

use super::output::{object, r6};
use super::{CliResult, Format, servo_angle};
use crate::model::params::Params;
use crate::model::robot::{Robot, RobotPose, TowerPose};
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Left servo angle, degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub phi_l: f64,
    /// Right servo angle, degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub phi_r: f64,
}

/// One tower's links and cells, as printed.
#[derive(Debug, Serialize)]
pub struct TowerOut {
    pub links_mm: [f64; 3],
    pub cells_mm: [f64; 6],
}

/// A pose as printed.
#[derive(Debug, Serialize)]
pub struct PoseOut {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_deg: f64,
    pub beta_deg: f64,
    pub residual_mm: f64,
    pub left: TowerOut,
    pub right: TowerOut,
}

fn tower(t: &TowerPose) -> TowerOut {
    TowerOut {
        links_mm: t.links_mm.map(r6),
        cells_mm: t.cells_mm.map(r6),
    }
}

impl From<&RobotPose> for PoseOut {
    fn from(p: &RobotPose) -> Self {
        PoseOut {
            x_mm: r6(p.x_mm),
            y_mm: r6(p.y_mm),
            heading_deg: r6(p.heading_rad.to_degrees()),
            beta_deg: r6(p.beta_rad.to_degrees()),
            residual_mm: r6(p.residual_mm),
            left: tower(&p.left),
            right: tower(&p.right),
        }
    }
}

#[derive(Debug, Serialize)]
struct PairOut {
    dynamic: PoseOut,
    kinematic: PoseOut,
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let (l, r) = (
        servo_angle("--phi-l", a.phi_l, p)?,
        servo_angle("--phi-r", a.phi_r, p)?,
    );
    let pair = Robot::new(p).pose_pair(l, r)?;
    object(
        format,
        &PairOut {
            dynamic: (&pair.dynamic).into(),
            kinematic: (&pair.kinematic).into(),
        },
        out,
    )
}
