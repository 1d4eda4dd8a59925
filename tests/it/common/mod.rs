//! Shared test configuration.

use proptest::test_runner::{Config, RngSeed};

/// Property-test settings for CI: a fixed seed, so every run of the suite tries the same cases
/// and a failure reproduces. `PROPTEST_RNG_SEED=<u64>` and `PROPTEST_CASES=<n>` explore others
/// (failures found that way are saved in the `.proptest-regressions` files and replayed first).
pub fn fixed(cases: u32) -> Config {
    let env = Config::default();
    Config {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            env.cases
        } else {
            cases
        },
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            env.rng_seed
        } else {
            RngSeed::Fixed(0x5045_5249)
        },
        ..env
    }
}

/// The `peri` binary under test.
pub fn peri() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("peri").unwrap()
}

/// Runs `peri args`, expecting success, and reads its stdout as JSON.
pub fn peri_json(args: &[&str]) -> serde_json::Value {
    let out = peri()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    serde_json::from_slice(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON: {e}"))
}

/// Runs `peri args` and checks that it is refused: exit code 2, nothing on stdout, and every
/// needle in the message on stderr (which never reports a panic).
pub fn rejects(args: &[&str], needles: &[&str]) {
    let a = peri().args(args).assert().code(2).stdout("");
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

/// Checks that no temporary of this test (under `dir`) is live; other tests of this binary
/// may be writing elsewhere.
pub fn assert_no_live_temporaries_in(dir: &std::path::Path) {
    let live = peri::io::atomic::live_paths();
    assert!(live.iter().all(|p| !p.starts_with(dir)), "{live:?}");
}

/// Counts the elements of an XML text (an SVG), failing with `what` where it is not XML.
pub fn xml_elements(text: &str, what: &str) -> usize {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut elements = 0;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Eof) => return elements,
            Ok(quick_xml::events::Event::Start(_) | quick_xml::events::Event::Empty(_)) => {
                elements += 1
            }
            Ok(_) => {}
            Err(e) => panic!("{what}: not XML: {e}"),
        }
    }
}

/// Whether every one of `tools` (commands on PATH, or absolute paths) is there. Where one is
/// missing the test cannot run: with `CI` set it fails, naming the tool and `install` (how to get
/// it); elsewhere it says loudly that it is skipped and the caller returns.
pub fn require(what: &str, tools: &[&str], install: &str) -> bool {
    let missing: Vec<&str> = tools
        .iter()
        .copied()
        .filter(|t| {
            if t.starts_with('/') {
                !std::path::Path::new(t).exists()
            } else {
                !std::process::Command::new("sh")
                    .args(["-c", &format!("command -v '{t}'")])
                    .stdout(std::process::Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success())
            }
        })
        .collect();
    if missing.is_empty() {
        return true;
    }
    let msg = format!("{what} needs {} ({install})", missing.join(", "));
    if std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false" && v != "0") {
        panic!("{msg}; CI is set, so a missing tool is a failure");
    }
    eprintln!("\n*** SKIPPED: {msg} ***\n");
    false
}
