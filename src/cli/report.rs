//! `peri report --out FILE.md`: the reproduction report (`crate::report`) as Markdown, with
//! its figures as SVG files in the folder beside it named after it (`docs/reproduction.md` →
//! `docs/reproduction/`). Every file is written atomically; the Markdown last, so that it never
//! links a figure that is not there yet.

use super::{CliError, CliResult};
use crate::figures::file;
use crate::io::write_atomic;
use crate::model::params::Params;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The report's Markdown file (replaced if it exists); it must end in `.md`. Its figures
    /// go to the folder beside it named after it, created if missing (docs/reproduction.md →
    /// docs/reproduction/).
    #[arg(long, value_name = "FILE.md")]
    pub out: PathBuf,
}

/// Checks the report's file name and where it goes, creating nothing: returns its figures
/// folder and that folder's name (as the report's links give it).
fn check(out: &Path) -> Result<(PathBuf, String), CliError> {
    let shown = crate::escape::path(out);
    let bad = |why: String| CliError::Input(format!("--out = {shown}: {why}"));
    if out.extension().and_then(|e| e.to_str()) != Some("md") {
        return Err(bad(
            "the report is Markdown: give a file name ending in .md".into(),
        ));
    }
    let stem = out
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
        })
        .ok_or_else(|| {
            bad(
                "the name before .md names the figures folder the report links: use letters, \
                 digits, '.', '_' or '-'"
                    .into(),
            )
        })?
        .to_string();
    if out.is_dir() {
        return Err(bad("is a directory; expected a file ending in .md".into()));
    }
    let parent = super::render::existing_parent(out).map_err(bad)?;
    let dir = parent.join(&stem);
    if dir.exists() && !dir.is_dir() {
        return Err(bad(format!(
            "its figures folder {} exists and is not a directory",
            crate::escape::path(&dir)
        )));
    }
    Ok((dir, stem))
}

pub fn run(a: &Args, p: &Params) -> CliResult {
    p.validate()?;
    let (dir, stem) = check(&a.out)?;
    let report = crate::report::build(p, &stem).map_err(|e| CliError::Input(e.to_string()))?;
    if !dir.is_dir() {
        std::fs::create_dir(&dir).map_err(|e| {
            CliError::Failure(format!(
                "cannot create the figures folder {}: {e}",
                crate::escape::path(&dir)
            ))
        })?;
    }
    report
        .figures
        .par_iter()
        .map(|(name, fig)| {
            let svg = file::svg(fig, file::default_size(fig))
                .map_err(|e| CliError::Failure(format!("{name}: cannot draw: {e}")))?;
            let target = dir.join(name);
            write_atomic(&target, svg.as_bytes()).map_err(|e| {
                CliError::Failure(format!(
                    "cannot write {}: {e}",
                    crate::escape::path(&target)
                ))
            })
        })
        .collect::<Result<Vec<()>, CliError>>()?;
    let shown = crate::escape::path(&a.out);
    write_atomic(&a.out, report.markdown.as_bytes())
        .map_err(|e| CliError::Failure(format!("cannot write {shown}: {e}")))?;
    super::output::err_line(format_args!(
        "wrote {shown} and {} figures to {}",
        report.figures.len(),
        crate::escape::path(&dir)
    ));
    Ok(())
}
