//! Files to build the design and to simulate it elsewhere: the flat crease pattern (SVG), the
//! crease pattern with its folded form (FOLD), and the posed body as a mesh (OBJ, STL). Pure:
//! bytes out, the caller writes them.

pub mod fold;
pub mod paper;
pub mod pattern;
pub mod solid;
pub mod svg;

pub use paper::Paper;
pub use svg::Palette;

use crate::model::kresling::Kresling;
use crate::model::params::{Params, fmt_num};
use crate::model::robot::Robot;
use crate::model::tower::TowerError;
use crate::scene::RobotShape;
use crate::scene::geometry::Solid;
use std::path::{Path, PathBuf};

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

/// What an export writes: the bytes of each file (one, or for the print palette one a sheet
/// of paper; see [`sheet_path`] for where each goes) and what a user should know about them.
#[derive(Debug, Clone, PartialEq)]
pub struct Files {
    pub files: Vec<Vec<u8>>,
    pub warnings: Vec<String>,
}

/// The files for `robot` as it stands in `shape`; `description` names the design and pose in
/// them. `palette` applies to the pattern only, `paper` to the print palette only.
pub fn export_files(
    format: ExportFormat,
    palette: Palette,
    paper: Paper,
    robot: &Robot,
    shape: &RobotShape,
    description: &str,
) -> Files {
    let cell: &Kresling = robot.tower.cell();
    let one = |bytes: Vec<u8>| Files {
        files: vec![bytes],
        warnings: Vec::new(),
    };
    match format {
        ExportFormat::PatternSvg if palette == Palette::Print => {
            let pieces = pattern::pieces(shape, cell, &robot.tower.order);
            let sheets = paper::layout(&pieces, paper);
            let n = sheets.len();
            Files {
                files: sheets
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        paper::write(s, (k + 1, n), cell, paper, description).into_bytes()
                    })
                    .collect(),
                warnings: Vec::new(),
            }
        }
        ExportFormat::PatternSvg => {
            let sheet = pattern::sheet(shape, cell, &robot.tower.order);
            Files {
                files: vec![svg::write(&sheet, cell, palette, description).into_bytes()],
                warnings: svg::merge_warning(&sheet).into_iter().collect(),
            }
        }
        ExportFormat::Fold => {
            one(fold::write(&pattern::towers(shape, cell), description).into_bytes())
        }
        ExportFormat::Obj => one(solid::obj(&Solid::of(shape), description).into_bytes()),
        ExportFormat::Stl => one(solid::stl(&Solid::of(shape))),
    }
}

/// The first file of [`export_files`] on the default paper: the whole export for every format
/// but the print palette's pattern, which may take more sheets.
pub fn export(
    format: ExportFormat,
    palette: Palette,
    robot: &Robot,
    shape: &RobotShape,
    description: &str,
) -> Vec<u8> {
    export_files(format, palette, Paper::default(), robot, shape, description)
        .files
        .into_iter()
        .next()
        .unwrap_or_default()
}

/// Where file `k` (from 0) of an export asked to go to `out` is written: `out` itself, then
/// beside it `STEM-2.EXT`, `STEM-3.EXT`, … (`pattern.svg`, `pattern-2.svg`): the file asked
/// for always exists, and the sheets after it sort beside it.
pub fn sheet_path(out: &Path, k: usize) -> PathBuf {
    if k == 0 {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_default();
    let mut name = stem;
    name.push(format!("-{}", k + 1));
    if let Some(ext) = out.extension() {
        name.push(".");
        name.push(ext);
    }
    out.with_file_name(name)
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

/// The files for the design `p` with both servos driven from rest to `phi_deg` (the window's
/// pose), or the model's reason why that pose cannot be reached.
pub fn servo_files(
    format: ExportFormat,
    palette: Palette,
    paper: Paper,
    p: &Params,
    phi_deg: [f64; 2],
) -> Result<Files, TowerError> {
    let robot = Robot::new(p);
    let [l, r] = phi_deg.map(f64::to_radians);
    let state = crate::scene::compose::pose_scene(&robot, l, r, false)?;
    let what = description(p, &servo_pose(phi_deg));
    Ok(export_files(
        format,
        palette,
        paper,
        &robot,
        &state.robot,
        &what,
    ))
}

/// The first file of [`servo_files`] on the default paper (the whole export but for a print
/// pattern of several sheets).
pub fn servo_file(
    format: ExportFormat,
    palette: Palette,
    p: &Params,
    phi_deg: [f64; 2],
) -> Result<Vec<u8>, TowerError> {
    let files = servo_files(format, palette, Paper::default(), p, phi_deg)?;
    Ok(files.files.into_iter().next().unwrap_or_default())
}
