//! Files to build the design and to simulate it elsewhere: the flat crease pattern (SVG), the
//! crease pattern with its folded form (FOLD), and the posed body as a mesh (OBJ, STL). Pure:
//! bytes out, the caller writes them.

pub mod fold;
pub mod pattern;
pub mod solid;
pub mod svg;

pub use svg::Palette;

use crate::model::kresling::Kresling;
use crate::model::params::{Params, fmt_num};
use crate::model::robot::Robot;
use crate::scene::RobotShape;
use crate::scene::geometry::Solid;

/// What to export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// The flat crease pattern: one cell and both towers, true scale.
    PatternSvg,
    /// FOLD 1.2: both towers' crease pattern and their folded form.
    Fold,
    /// Wavefront OBJ mesh of the posed robot.
    Obj,
    /// Binary STL mesh of the posed robot.
    Stl,
}

impl ExportFormat {
    pub const ALL: [ExportFormat; 4] = [
        ExportFormat::PatternSvg,
        ExportFormat::Fold,
        ExportFormat::Obj,
        ExportFormat::Stl,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ExportFormat::PatternSvg => "pattern-svg",
            ExportFormat::Fold => "fold",
            ExportFormat::Obj => "obj",
            ExportFormat::Stl => "stl",
        }
    }

    /// The file extension its files end in.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::PatternSvg => "svg",
            ExportFormat::Fold => "fold",
            ExportFormat::Obj => "obj",
            ExportFormat::Stl => "stl",
        }
    }

    /// What it is, in a few words (menus, messages).
    pub fn describe(self) -> &'static str {
        match self {
            ExportFormat::PatternSvg => "crease pattern (SVG, true scale)",
            ExportFormat::Fold => "crease pattern and folded form (FOLD)",
            ExportFormat::Obj => "robot mesh (OBJ)",
            ExportFormat::Stl => "robot mesh (STL)",
        }
    }
}

/// The file's bytes for the robot as it stands in `shape` (a cell of `cell`'s geometry);
/// `description` names the design and pose in the file. `palette` applies to the pattern only.
pub fn export(
    format: ExportFormat,
    palette: Palette,
    cell: &Kresling,
    shape: &RobotShape,
    description: &str,
) -> Vec<u8> {
    match format {
        ExportFormat::PatternSvg => {
            let sheet = pattern::sheet(shape, cell);
            svg::write(&sheet, cell, palette, description).into_bytes()
        }
        ExportFormat::Fold => fold::write(&pattern::towers(shape, cell), description).into_bytes(),
        ExportFormat::Obj => solid::obj(&Solid::of(shape), description).into_bytes(),
        ExportFormat::Stl => solid::stl(&Solid::of(shape)),
    }
}

/// What a file shows, in words: the pose and the cell.
pub fn description(p: &Params, pose: &str) -> String {
    let c = &p.cell;
    format!(
        "{pose}; cell n = {}, R = {} mm, H1 = {} mm, θ1 = {}°",
        c.sides,
        fmt_num(c.radius_mm),
        fmt_num(c.folded_height_mm),
        fmt_num(c.folded_twist_deg)
    )
}

/// The pose of both servos driven from rest to (φL, φR), degrees, in words.
pub fn servo_pose(phi_deg: [f64; 2]) -> String {
    if phi_deg == [0.0; 2] {
        "at rest (every cell folded)".into()
    } else {
        format!(
            "both servos from rest to φL = {}°, φR = {}°",
            fmt_num(phi_deg[0]),
            fmt_num(phi_deg[1])
        )
    }
}

/// The file for the design `p` with both servos driven from rest to `phi_deg` (the window's
/// pose), or the model's reason why that pose cannot be reached.
pub fn servo_file(
    format: ExportFormat,
    palette: Palette,
    p: &Params,
    phi_deg: [f64; 2],
) -> Result<Vec<u8>, String> {
    let robot = Robot::new(p);
    let [l, r] = phi_deg.map(f64::to_radians);
    let state =
        crate::scene::compose::pose_scene(&robot, l, r, false).map_err(|e| e.to_string())?;
    let what = description(p, &servo_pose(phi_deg));
    Ok(export(
        format,
        palette,
        robot.tower.cell(),
        &state.robot,
        &what,
    ))
}
