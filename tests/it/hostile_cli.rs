//! The real binary under random parameter tables and arguments: values inside and outside every
//! range, garbage, random combinations. Never a panic, never an exit code other than 0 or 2,
//! never a hang, never NaN or null in a successful output.

use crate::common;

use assert_cmd::Command;
use peri::model::params::{PARAMS, ParamSpec};
use proptest::prelude::*;
use std::time::Duration;

/// A value for a parameter: inside its range, at or beyond an end, or not a number at all.
fn value(spec: &ParamSpec, pick: u8, f: f64) -> String {
    let Some((lo, hi)) = spec.bounds(&peri::model::params::Params::defaults()) else {
        return match pick % 4 {
            0 => "[1, 2, 3, 4, 5, 6]".into(),
            1 => "[6, 5, 4, 3, 2, 1]".into(),
            2 => "[1, 1, 2, 3, 4, 5]".into(),
            _ => "[3, 4]".into(),
        };
    };
    match pick % 10 {
        0 => format!("{}", lo - (hi - lo) * f - 1e-3),
        1 => format!("{}", hi + (hi - lo) * f + 1e-3),
        2 => format!("{lo}"),
        3 => format!("{hi}"),
        4 => [
            "nan", "inf", "-inf", "1e999", "\"x\"", "true", "[1]", "0x10",
        ][(f * 7.99) as usize]
            .to_string(),
        _ => {
            let v = lo + f * (hi - lo);
            if spec.is_numeric() && spec.key == "sides" {
                format!("{}", v.round())
            } else {
                format!("{v}")
            }
        }
    }
}

fn command(which: u8) -> Vec<&'static str> {
    match which % 8 {
        0 => vec!["cell"],
        1 => vec!["pose", "--phi-l", "100", "--phi-r", "200"],
        2 => vec!["gait", "--preset", "left"],
        3 => vec!["gait", "--preset", "forward", "--cycles", "3"],
        4 => vec![],
        5 => vec![
            "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1", "--steps", "3",
        ],
        6 => vec!["trace", "--preset", "right", "--dt-ms", "20"],
        _ => vec!["--format", "csv", "gait", "--preset", "right"],
    }
}

/// The one null a successful output may hold: the turning radius of a design that does not turn
/// (an infinite radius, documented in `peri sweep --help`), and then its curvature is 0.
fn nulls_are_straight_lines(v: &serde_json::Value) -> bool {
    use serde_json::Value;
    match v {
        Value::Null => false,
        Value::Array(a) => a.iter().all(nulls_are_straight_lines),
        Value::Object(o) => o.iter().all(|(k, x)| match x {
            Value::Null => k == "radius_mm" && o.get("curvature_per_m") == Some(&Value::from(0.0)),
            _ => nulls_are_straight_lines(x),
        }),
        _ => true,
    }
}

proptest! {
    #![proptest_config(common::fixed(40))]

    #[test]
    fn random_tables_exit_cleanly(
        sets in proptest::collection::vec((0usize..64, any::<u8>(), 0.0f64..1.0), 0..5),
        which in any::<u8>(),
    ) {
        let mut cmd = Command::cargo_bin("peri").unwrap();
        let mut args: Vec<String> = Vec::new();
        for (i, pick, f) in &sets {
            let spec = &PARAMS[i % PARAMS.len()];
            args.push("--set".into());
            args.push(format!("{}={}", spec.name(), value(spec, *pick, *f)));
        }
        args.extend(command(which).iter().map(|s| s.to_string()));
        let out = cmd.args(&args).timeout(Duration::from_secs(30)).output().unwrap();
        let code = out.status.code();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        prop_assert!(
            code == Some(0) || code == Some(2),
            "{args:?}: exit {code:?}\n{stderr}"
        );
        if code == Some(0) {
            for bad in ["NaN", "inf"] {
                prop_assert!(!stdout.contains(bad), "{args:?}: {bad} in\n{stdout}");
            }
            if let Ok(json) = serde_json::from_str::<serde_json::Value>(&stdout) {
                prop_assert!(nulls_are_straight_lines(&json), "{args:?}: null in\n{stdout}");
            } else {
                prop_assert!(!stdout.contains("null"), "{args:?}: null in\n{stdout}");
            }
        } else {
            prop_assert!(stderr.starts_with("error: ") && stderr.len() > 20, "{args:?}: {stderr}");
        }
    }
}
