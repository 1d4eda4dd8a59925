//! The reproduction report: the checked-in `docs/reproduction.md` is what `peri report` writes
//! now, every figure it links exists and parses, its numbers print the same anywhere, and its
//! verdicts follow the model (a model that breaks a claim flips the verdict).

use crate::common;

use peri::model::params::Params;
use peri::report::{self, Claim, Verdict};
use std::path::{Path, PathBuf};

const REGENERATE: &str = "rm -r docs/reproduction && cargo run --release -- report --out \
                          docs/reproduction.md (or UPDATE_SNAPSHOTS=1 cargo test --release --test it \
                          report::)";

fn docs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs")
}

/// The targets of the Markdown's image links that end in .svg.
fn svg_links(md: &str) -> Vec<String> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .filter(|t| t.ends_with(".svg"))
        .map(str::to_string)
        .collect()
}

/// Reads an SVG file and checks that it is well-formed XML with a drawing in it.
fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e} ({REGENERATE})", path.display()));
    let elements = crate::common::xml_elements(&text, &path.display().to_string());
    assert!(elements > 50, "{}: {elements} elements", path.display());
    assert!(text.starts_with("<svg"), "{}", path.display());
}

/// The first line where two texts differ, as a message.
fn first_difference(checked_in: &str, generated: &str) -> String {
    let (a, b): (Vec<&str>, Vec<&str>) =
        (checked_in.lines().collect(), generated.lines().collect());
    let n = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    format!(
        "docs/reproduction.md is stale: line {} differs\n  checked in: {}\n  generated:  {}\nregenerate it: {REGENERATE}",
        n + 1,
        a.get(n).unwrap_or(&"(end of file)"),
        b.get(n).unwrap_or(&"(end of file)"),
    )
}

#[test]
fn the_checked_in_report_is_what_peri_report_writes() {
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        // The report makes its figures folder anew.
        let _ = std::fs::remove_dir_all(docs().join("reproduction"));
        common::peri()
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["report", "--out", "docs/reproduction.md"])
            .assert()
            .success();
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reproduction.md");
    let a = common::peri()
        .arg("report")
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout("");
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("wrote") && err.contains("6 figures"), "{err}");
    let generated = std::fs::read_to_string(&out).unwrap();
    let checked_in = std::fs::read_to_string(docs().join("reproduction.md"))
        .unwrap_or_else(|e| panic!("docs/reproduction.md: {e}; write it: {REGENERATE}"));
    assert!(
        generated == checked_in,
        "{}",
        first_difference(&checked_in, &generated)
    );
    // Every linked figure was written beside the report, and is checked in beside it.
    let links = svg_links(&generated);
    assert_eq!(links.len(), 6, "{links:?}");
    for link in &links {
        assert!(link.starts_with("reproduction/"), "{link}");
        assert_svg(&dir.path().join(link));
        assert_svg(&docs().join(link));
    }
    // …and nothing else is there: no stale figure of an older report.
    let mut files: Vec<String> = std::fs::read_dir(docs().join("reproduction"))
        .unwrap()
        .map(|e| format!("reproduction/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    files.sort();
    let mut linked = links.clone();
    linked.sort();
    assert_eq!(files, linked, "docs/reproduction/ holds other files");
    common::assert_no_live_temporaries_in(dir.path());
}

#[test]
fn the_report_is_pure_and_prints_no_number_at_a_rounding_boundary() {
    let p = Params::defaults();
    let a = report::build(&p, "reproduction").unwrap();
    assert!(
        a.fragile.is_empty(),
        "numbers at a rounding boundary (another machine could print them differently): {:?}",
        a.fragile
    );
    assert_eq!(
        a.verdicts.iter().map(|v| v.0).collect::<Vec<_>>(),
        Claim::ALL.to_vec()
    );
    // Every section has its heading, figure and verdict.
    for (i, c) in Claim::ALL.iter().enumerate() {
        assert!(a.markdown.contains(&format!("## {}. {}", i + 1, c.title())));
    }
    assert_eq!(a.markdown.matches("**Verdict: ").count(), Claim::ALL.len());
    assert_eq!(a.figures.len(), 6);
    // No machine-specific text: the same text again, and nothing that looks like a path.
    let b = report::build(&p, "reproduction").unwrap();
    assert_eq!(a.markdown, b.markdown);
    assert!(!a.markdown.contains(env!("CARGO_MANIFEST_DIR")));
    assert!(!a.markdown.contains(" -0") && !a.markdown.contains("−0 "));
    // The folder name is the caller's.
    let c = report::build(&p, "elsewhere").unwrap();
    assert_eq!(c.markdown.matches("](elsewhere/").count(), 6);
}

#[test]
fn a_preload_that_no_longer_balances_friction_breaks_the_fig_6_claim() {
    let p = Params::defaults();
    assert_eq!(
        report::verdict(Claim::BellowsFriction, &p).unwrap(),
        Verdict::Reproduced
    );
    // Without preload the bellows pulls the plate back instead of cancelling friction.
    let q = p.with_value("bellows.preload_mm", 0.0).unwrap();
    assert_eq!(
        report::verdict(Claim::BellowsFriction, &q).unwrap(),
        Verdict::NotReproduced
    );
}

#[test]
fn a_drive_that_stalls_breaks_the_fig_8_claim() {
    let p = Params::defaults();
    assert_eq!(
        report::verdict(Claim::Sequential, &p).unwrap(),
        Verdict::Partly
    );
    // A soft drive creeps instead of snapping (docs/model.md §10: stall around 8 N·mm/rad).
    let q = p.with_value("drive.stiffness_nmm_per_rad", 8.0).unwrap();
    assert_eq!(
        report::verdict(Claim::Sequential, &q).unwrap(),
        Verdict::NotReproduced
    );
}

#[test]
fn the_report_names_changed_parameters() {
    let q = Params::defaults().with_value("feet.mu", 0.4).unwrap();
    let r = report::build(&q, "reproduction").unwrap();
    assert!(
        r.markdown.contains("except `feet.mu` = 0.4."),
        "{}",
        &r.markdown[..2000]
    );
}

#[test]
fn peri_report_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    common::rejects(
        &["report", "--out", &d("report.txt")],
        &["--out", "ending in .md"],
    );
    common::rejects(
        &["report", "--out", &d("report")],
        &["--out", "ending in .md"],
    );
    common::rejects(
        &["report", "--out", &d("missing/report.md")],
        &["--out", "does not exist"],
    );
    common::rejects(
        &["report", "--out", &d("a b.md")],
        &["--out", "figures folder"],
    );
    std::fs::create_dir(dir.path().join("folder.md")).unwrap();
    common::rejects(
        &["report", "--out", &d("folder.md")],
        &["--out", "is a directory"],
    );
    std::fs::write(dir.path().join("taken"), "a file").unwrap();
    common::rejects(
        &["report", "--out", &d("taken.md")],
        &["--out", "taken exists"],
    );
    // An existing figures folder is refused (never written into), and so is a link to one.
    std::fs::create_dir(dir.path().join("old")).unwrap();
    std::fs::write(dir.path().join("old/keep.txt"), "mine").unwrap();
    common::rejects(
        &["report", "--out", &d("old.md")],
        &["--out", "old exists", "writes a new one"],
    );
    std::os::unix::fs::symlink(dir.path().join("old"), dir.path().join("linked")).unwrap();
    common::rejects(
        &["report", "--out", &d("linked.md")],
        &["--out", "linked exists"],
    );
    assert_eq!(
        std::fs::read_dir(dir.path().join("old")).unwrap().count(),
        1,
        "nothing was written into the existing folder"
    );
    common::rejects(
        &["report", "--out", &d("r.md"), "--format", "csv"],
        &["--format", "Markdown"],
    );
    common::rejects(
        &["report", "--out", &d("r.md"), "--set", "feet.mu=-1"],
        &["feet.mu"],
    );
    common::rejects(&["report"], &["--out"]);
    // Nothing was written by the refused runs.
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["folder.md", "linked", "old", "taken"]);
}
