//! Figures as data: axes with units, named series (lines, points, bars, heat-map grids) and
//! marks, computed from a design by the pure layer ([`build`]) and drawn by thin backends —
//! egui_plot in the window, plotters for SVG/PNG files ([`file`]) — or written as CSV
//! ([`csv`]). No backend holds figure logic: what is drawn, in which colour, with which marks,
//! is decided here once.

pub mod axes;
pub mod build;
pub mod csv;
pub mod file;
pub mod palette;

pub use build::{FigureError, FigureInputs, build};
pub use palette::Rgb;

/// The figures Peri Studio draws, in the order of the figure list (docs/figures.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FigureId {
    FreeTwist,
    CellExpansion,
    GaitExpansion,
    Paths,
    CellHeights,
    Validation,
    Fit,
    ParetoBellows,
    ParetoFriction,
    Torque,
    FloorPath,
    TurningMap,
    DesignMap,
    Sensitivity,
    Events,
    Tolerance,
}

impl FigureId {
    pub const ALL: [FigureId; 16] = [
        FigureId::FreeTwist,
        FigureId::CellExpansion,
        FigureId::GaitExpansion,
        FigureId::Paths,
        FigureId::CellHeights,
        FigureId::Validation,
        FigureId::Fit,
        FigureId::ParetoBellows,
        FigureId::ParetoFriction,
        FigureId::Torque,
        FigureId::FloorPath,
        FigureId::TurningMap,
        FigureId::DesignMap,
        FigureId::Sensitivity,
        FigureId::Events,
        FigureId::Tolerance,
    ];

    /// File name stem and `--only` name.
    pub fn name(self) -> &'static str {
        match self {
            FigureId::FreeTwist => "free_twist",
            FigureId::CellExpansion => "cell_expansion",
            FigureId::GaitExpansion => "gait_expansion",
            FigureId::Paths => "paths",
            FigureId::CellHeights => "cell_heights",
            FigureId::Validation => "validation",
            FigureId::Fit => "fit",
            FigureId::ParetoBellows => "pareto_bellows",
            FigureId::ParetoFriction => "pareto_friction",
            FigureId::Torque => "torque",
            FigureId::FloorPath => "floor_path",
            FigureId::TurningMap => "turning_map",
            FigureId::DesignMap => "design_map",
            FigureId::Sensitivity => "sensitivity",
            FigureId::Events => "events",
            FigureId::Tolerance => "tolerance",
        }
    }

    /// Short title (a tab in the window).
    pub fn short(self) -> &'static str {
        match self {
            FigureId::FreeTwist => "free twist",
            FigureId::CellExpansion => "one cell",
            FigureId::GaitExpansion => "expansion",
            FigureId::Paths => "paths",
            FigureId::CellHeights => "cell heights",
            FigureId::Validation => "validation",
            FigureId::Fit => "fit",
            FigureId::ParetoBellows => "Pareto k_b",
            FigureId::ParetoFriction => "Pareto μ",
            FigureId::Torque => "torque",
            FigureId::FloorPath => "floor path",
            FigureId::TurningMap => "turning map",
            FigureId::DesignMap => "design map",
            FigureId::Sensitivity => "sensitivity",
            FigureId::Events => "events",
            FigureId::Tolerance => "tolerance",
        }
    }

    pub fn from_name(name: &str) -> Option<FigureId> {
        FigureId::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// One axis: what it measures, in which unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Human label with the unit, e.g. "extension s (mm)".
    pub label: String,
    /// CSV column name with the unit, e.g. "extension_mm".
    pub key: String,
    /// A fixed range; `None` fits the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn new(label: impl Into<String>, key: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            key: key.into(),
            range: None,
        }
    }

    /// The unit: the label's last parenthesis ("mm" of "extension s (mm)"), or the label.
    pub fn unit(&self) -> &str {
        self.label
            .rsplit_once('(')
            .map_or(self.label.as_str(), |(_, u)| {
                u.split(')').next().unwrap_or(u)
            })
    }

    pub fn range(mut self, lo: f64, hi: f64) -> Axis {
        self.range = Some((lo, hi));
        self
    }
}

/// Line style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    Dashed,
}

/// Marker shape of a point series or a mark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Circle,
    Square,
    Diamond,
    Cross,
    Triangle,
}

/// What a series draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A polyline through the points.
    Line {
        points: Vec<[f64; 2]>,
        stroke: Stroke,
        width: f32,
    },
    /// Separate markers.
    Points {
        points: Vec<[f64; 2]>,
        shape: Shape,
        radius: f32,
        filled: bool,
    },
    /// Horizontal bars from 0 to `value` at height `y` ([value, y]); `y` rounds to the row of
    /// the panel's category.
    HBars { bars: Vec<[f64; 2]> },
    /// A grid of cells coloured by value.
    Heatmap(Heatmap),
}

/// A named, coloured series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub colour: Rgb,
    pub item: Item,
}

impl Series {
    pub fn line(name: impl Into<String>, colour: Rgb, points: Vec<[f64; 2]>) -> Series {
        Series {
            name: name.into(),
            colour,
            item: Item::Line {
                points,
                stroke: Stroke::Solid,
                width: 2.0,
            },
        }
    }

    pub fn dashed(name: impl Into<String>, colour: Rgb, points: Vec<[f64; 2]>) -> Series {
        Series {
            name: name.into(),
            colour,
            item: Item::Line {
                points,
                stroke: Stroke::Dashed,
                width: 2.0,
            },
        }
    }

    pub fn points(
        name: impl Into<String>,
        colour: Rgb,
        shape: Shape,
        points: Vec<[f64; 2]>,
    ) -> Series {
        Series {
            name: name.into(),
            colour,
            item: Item::Points {
                points,
                shape,
                radius: 3.5,
                filled: true,
            },
        }
    }

    /// The points a line or point series passes through (empty for bars and grids).
    pub fn xy(&self) -> &[[f64; 2]] {
        match &self.item {
            Item::Line { points, .. } | Item::Points { points, .. } => points,
            Item::HBars { bars } => bars,
            Item::Heatmap(_) => &[],
        }
    }
}

/// Colour scale of a heat map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Low → high (viridis), for magnitudes.
    Sequential,
    /// Blue → white → red around zero, for signed values (headings).
    Diverging,
}

/// A grid of values over two axes, row-major (row = y index, from the lowest y).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Cell centres along x and y.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `y.len()` rows of `x.len()` values; NaN = not computed or no value.
    pub values: Vec<f64>,
    /// What the colour stands for, with its unit, and its CSV column.
    pub value: Axis,
    pub scale: Scale,
    /// Value range of the colours (symmetric around 0 for a diverging scale).
    pub range: (f64, f64),
    /// Cells drawn with an outline (e.g. the Pareto-optimal designs).
    pub outlined: Vec<bool>,
}

impl Heatmap {
    pub fn value_at(&self, ix: usize, iy: usize) -> f64 {
        self.values[iy * self.x.len() + ix]
    }

    /// Width and height of one cell in axis units.
    pub fn cell_size(&self) -> (f64, f64) {
        let step = |v: &[f64]| {
            if v.len() > 1 {
                (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
            } else {
                1.0
            }
        };
        (step(&self.x), step(&self.y))
    }

    /// The cell under a point in axis units, if any.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (w, h) = self.cell_size();
        let index = |v: f64, c: &[f64], s: f64| {
            let i = ((v - c[0]) / s + 0.5).floor();
            (i >= 0.0 && (i as usize) < c.len()).then_some(i as usize)
        };
        Some((index(x, &self.x, w)?, index(y, &self.y, h)?))
    }

    /// The colour of a value on this map's scale (grey for NaN).
    pub fn colour(&self, v: f64) -> Rgb {
        palette::scale_colour(self.scale, self.range, v)
    }

    /// The colour bar, drawn from the definition by both backends: `n` steps of (value,
    /// colour) from the low to the high end of the range.
    pub fn colour_bar(&self, n: usize) -> Vec<(f64, Rgb)> {
        let (lo, hi) = self.range;
        (0..n)
            .map(|i| {
                let v = lo + (hi - lo) * (i as f64 + 0.5) / n as f64;
                (v, self.colour(v))
            })
            .collect()
    }
}

/// What a mark stands for (its look follows from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    /// A stable state (filled circle).
    Stable,
    /// An unstable equilibrium, the snap-through point (open circle).
    Unstable,
    /// A force extremum (diamond).
    Extremum,
    /// A cell hand-over (vertical line).
    HandOver,
    /// A cell passing its snap height (triangle).
    Snap,
    /// The design or servo angles now loaded (cross).
    Current,
    /// A discontinuity of a metric along a sweep (vertical line).
    Jump,
}

/// An annotation at a point, or a vertical line at `at[0]` when `vertical`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub kind: MarkKind,
    pub label: String,
    pub at: [f64; 2],
    pub vertical: bool,
}

impl Mark {
    pub fn point(kind: MarkKind, label: impl Into<String>, x: f64, y: f64) -> Mark {
        Mark {
            kind,
            label: label.into(),
            at: [x, y],
            vertical: false,
        }
    }

    pub fn vline(kind: MarkKind, label: impl Into<String>, x: f64) -> Mark {
        Mark {
            kind,
            label: label.into(),
            at: [x, f64::NAN],
            vertical: true,
        }
    }

    pub fn colour(&self) -> Rgb {
        match self.kind {
            MarkKind::Stable => palette::STABLE,
            MarkKind::Unstable => palette::UNSTABLE,
            MarkKind::Extremum => palette::EXTREMUM,
            MarkKind::HandOver => palette::HAND_OVER,
            MarkKind::Snap => palette::SNAP,
            MarkKind::Current => palette::CURRENT,
            MarkKind::Jump => palette::JUMP,
        }
    }

    pub fn shape(&self) -> Shape {
        match self.kind {
            MarkKind::Stable | MarkKind::Unstable => Shape::Circle,
            MarkKind::Extremum => Shape::Diamond,
            MarkKind::Snap => Shape::Triangle,
            MarkKind::HandOver | MarkKind::Current | MarkKind::Jump => Shape::Cross,
        }
    }

    /// Whether the marker is filled.
    pub fn filled(&self) -> bool {
        !matches!(self.kind, MarkKind::Unstable | MarkKind::Current)
    }
}

/// What the time cursor of a panel measures (the window scrubs playback along it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cursor {
    /// x is the simulation time of the gait, s.
    TimeS,
    /// x is the left servo angle of the gait, degrees.
    ServoDeg,
}

/// What clicking a point of a panel loads.
#[derive(Debug, Clone, PartialEq)]
pub enum Pick {
    /// Designs of a sweep: `points[i]` (in the panel's axes) is the design with parameter
    /// `key` = `values[i]`.
    Sweep {
        key: String,
        values: Vec<f64>,
        points: Vec<[f64; 2]>,
    },
    /// The heat map's cells are servo angles (x = φL, y = φR, degrees).
    Servos,
    /// The heat map's cells are designs: x and y are the values of these parameters.
    Design { x_key: String, y_key: String },
}

/// Where a panel's legend sits (chosen with the data, where it hides the least).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// Half the height of a bar of a bar chart, in rows; two series share a row, one at
/// `row − BAR_OFFSET`, the other at `row + BAR_OFFSET`.
pub const BAR_HALF: f64 = 0.18;
pub const BAR_OFFSET: f64 = 0.2;

/// One plot: axes, series and marks.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub marks: Vec<Mark>,
    /// Names of the rows of a bar chart (y = 0, 1, …), bottom first.
    pub categories: Vec<String>,
    /// Equal scales on both axes (paths in the plane).
    pub equal_aspect: bool,
    pub cursor: Option<Cursor>,
    pub pick: Option<Pick>,
    pub legend: Corner,
}

impl Panel {
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Panel {
        Panel {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            marks: Vec::new(),
            categories: Vec::new(),
            equal_aspect: false,
            cursor: None,
            pick: None,
            legend: Corner::UpperLeft,
        }
    }

    pub fn legend(mut self, at: Corner) -> Panel {
        self.legend = at;
        self
    }

    /// The heat map of this panel, if it has one.
    pub fn heatmap(&self) -> Option<&Heatmap> {
        self.series.iter().find_map(|s| match &s.item {
            Item::Heatmap(h) => Some(h),
            _ => None,
        })
    }

    /// The data's extent along x and y (axis ranges where fixed), over series and marks.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut x = [f64::INFINITY, f64::NEG_INFINITY];
        let mut y = [f64::INFINITY, f64::NEG_INFINITY];
        let mut add = |p: [f64; 2]| {
            if p[0].is_finite() {
                x = [x[0].min(p[0]), x[1].max(p[0])];
            }
            if p[1].is_finite() {
                y = [y[0].min(p[1]), y[1].max(p[1])];
            }
        };
        for s in &self.series {
            match &s.item {
                Item::HBars { bars } => {
                    for b in bars {
                        add([0.0, b[1].round() - 0.5]);
                        add([b[0], b[1].round() + 0.5]);
                    }
                }
                Item::Heatmap(h) => {
                    let (w, hh) = h.cell_size();
                    if let (Some(x0), Some(x1), Some(y0), Some(y1)) =
                        (h.x.first(), h.x.last(), h.y.first(), h.y.last())
                    {
                        add([x0 - w / 2.0, y0 - hh / 2.0]);
                        add([x1 + w / 2.0, y1 + hh / 2.0]);
                    }
                }
                _ => s.xy().iter().for_each(|&p| add(p)),
            }
        }
        for m in &self.marks {
            add(m.at);
        }
        let fit = |r: [f64; 2], fixed: Option<(f64, f64)>| match fixed {
            Some((a, b)) => [a, b],
            None if r[0] > r[1] => [0.0, 1.0],
            None if r[0] == r[1] => [r[0] - 0.5, r[1] + 0.5],
            None => r,
        };
        (fit(x, self.x.range), fit(y, self.y.range))
    }
}

/// A whole figure: one or more panels side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub id: FigureId,
    pub title: String,
    /// One sentence on what the figure shows (and, beyond the paper's figures, why).
    pub caption: String,
    pub panels: Vec<Panel>,
}
