//! `peri report --out FILE.md`: the reproduction report (`crate::report`) as Markdown, with
//! its figures as SVG files in the folder beside it named after it (`docs/reproduction.md` →
//! `docs/reproduction/`, made anew). The folder and the Markdown are written as temporaries and
//! moved into place together at the end, the folder first: the report never links a figure
//! that is not there, and an interrupted run leaves neither.

use super::{CliError, CliResult};
use crate::figures::file;
use crate::io::atomic::{TempDir, TempFile, persist_dir_then_file};
use crate::model::params::Params;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The report's Markdown file (replaced if it exists); it must end in `.md`. Its figures
    /// go to a new folder beside it named after it (docs/reproduction.md →
    /// docs/reproduction/), which must not exist yet.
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
    let parent = super::render::existing_parent(out).map_err(|e| bad(e.to_string()))?;
    let dir = parent.join(&stem);
    // The figures folder is the report's own: it is made anew, so that no figure of another
    // report (or another file) is left in it, and never through a link to somewhere else.
    // An existing one is refused, naming it.
    if std::fs::symlink_metadata(&dir).is_ok() {
        return Err(bad(format!(
            "its figures folder {} exists; the report writes a new one: remove it (or move \
             it away) first",
            crate::escape::path(&dir)
        )));
    }
    Ok((dir, stem))
}

pub fn run(a: &Args, p: &Params) -> CliResult {
    p.validate()?;
    let (dir, stem) = check(&a.out)?;
    let report = crate::report::build(p, &stem).map_err(|e| CliError::Input(e.to_string()))?;
    let write_err =
        |target: &Path, e: std::io::Error| super::output::write_error("--out", target, e);
    // The figures into a new folder beside the report, and the report into a temporary file;
    // both are moved into place in one step at the end (the folder first, which the report
    // links): an interruption or a failure leaves neither, and says so.
    let tmp = TempDir::beside(&dir).map_err(|e| write_err(&dir, e))?;
    report
        .figures
        .par_iter()
        .map(|(name, fig)| {
            let svg = file::svg(fig, file::default_size(fig))
                .map_err(|e| CliError::Failure(format!("{name}: cannot draw: {e}")))?;
            std::fs::write(tmp.path().join(name), svg.as_bytes())
                .map_err(|e| write_err(&dir.join(name), e))
        })
        .collect::<Result<Vec<()>, CliError>>()?;
    let mut md = TempFile::beside(&a.out).map_err(|e| write_err(&a.out, e))?;
    std::io::Write::write_all(&mut md, report.markdown.as_bytes())
        .map_err(|e| write_err(&a.out, e))?;
    persist_dir_then_file((tmp, &dir), (md, &a.out)).map_err(|e| write_err(&a.out, e))?;
    let shown = crate::escape::path(&a.out);
    super::output::err_line(format_args!(
        "wrote {shown} and {} figures to {}",
        report.figures.len(),
        crate::escape::path(&dir)
    ));
    Ok(())
}
