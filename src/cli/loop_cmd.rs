//! `peri loop`: the vector loop alone, for given link lengths.

use super::output::{object, r6};
use super::{CliError, CliResult, Format, finite};
use crate::model::linkage::solve_loop;
use crate::model::params::Params;
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Left tower link lengths r1,r2,r3 (back to front), mm.
    #[arg(long, value_name = "R1,R2,R3", allow_hyphen_values = true)]
    pub left: String,
    /// Right tower link lengths r1,r2,r3, mm.
    #[arg(long, value_name = "R1,R2,R3", allow_hyphen_values = true)]
    pub right: String,
    /// Tower spacing at the plates, mm (default: plate.spacing_mm).
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub spacing_mm: Option<f64>,
}

#[derive(Debug, Serialize)]
struct LoopOut {
    x_mm: f64,
    y_mm: f64,
    heading_deg: f64,
    beta_deg: f64,
    residual_mm: f64,
}

/// Largest closure residual `peri loop` accepts, mm.
const MAX_RESIDUAL_MM: f64 = 1e-6;

/// Parses three comma-separated positive link lengths.
pub fn parse_links(flag: &str, s: &str) -> Result<[f64; 3], CliError> {
    let bad = |why: String| {
        CliError::Input(format!(
            "{flag} = {s:?}: {why}; expected three positive lengths in mm, e.g. 24,24,24"
        ))
    };
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad(format!("{} values given", parts.len())));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        let v: f64 = p
            .parse()
            .map_err(|_| bad(format!("`{p}` is not a number")))?;
        if !v.is_finite() || v <= 0.0 || v > 1e6 {
            return Err(bad(format!("`{p}` is not a positive finite length")));
        }
        *o = v;
    }
    Ok(out)
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let left = parse_links("--left", &a.left)?;
    let right = parse_links("--right", &a.right)?;
    let l = match a.spacing_mm {
        Some(v) => {
            let v = finite("--spacing-mm", v)?;
            if v <= 0.0 {
                return Err(CliError::Input(format!(
                    "--spacing-mm = {v}: must be positive"
                )));
            }
            v
        }
        None => p.plate.spacing_mm,
    };
    let s = solve_loop(l, left, right, None);
    // The solver closes every closable loop to well under a nanometre; a larger residual means
    // no pose joins these links (the middle links cannot bridge the end links' difference).
    if s.residual_mm > MAX_RESIDUAL_MM {
        return Err(CliError::Input(format!(
            "the loop does not close for --left {} --right {} at spacing {l} mm: the best pose \
             (heading {:.3}°) leaves a residual of {:.6} mm; the middle links (Δ2 = {} mm) \
             cannot bridge the end links (Δ1 = {} mm, Δ3 = {} mm)",
            a.left,
            a.right,
            s.psi_rad.to_degrees(),
            s.residual_mm,
            right[1] - left[1],
            right[0] - left[0],
            right[2] - left[2],
        )));
    }
    let o = LoopOut {
        x_mm: r6(s.centroid_mm[0]),
        y_mm: r6(s.centroid_mm[1]),
        heading_deg: r6(s.psi_rad.to_degrees()),
        beta_deg: r6(s.beta_rad.to_degrees()),
        residual_mm: r6(s.residual_mm),
    };
    object(format, &o, out)
}
