//! Files to build the design and to simulate it elsewhere: the flat crease pattern (SVG), the
//! crease pattern with its folded form (FOLD), and the posed body as a mesh (OBJ, STL). Pure:
//! bytes out, the caller writes them.

pub mod fold;
pub mod pattern;
pub mod solid;
pub mod svg;

pub use svg::Palette;

use crate::model::kresling::Kresling;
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
