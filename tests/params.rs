//! Parameter parsing and validation at the boundary, including garbage input.

use peri::cli::validate::parse_measurements;
use peri::model::params::{DEFAULT_TOML, ParamError, Params};
use proptest::prelude::*;

fn set(args: &[&str]) -> Result<Params, ParamError> {
    Params::load(
        None,
        &args.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
}

#[test]
fn defaults_hold_the_documented_values() {
    let p = Params::defaults();
    assert_eq!(p.cell.sides, 6);
    assert_eq!(p.cell.radius_mm, 11.0);
    assert_eq!(p.drive.snap_order, [3, 4, 2, 5, 1, 6]);
    assert_eq!(p.plate.mass_kg, 0.0662);
    assert_eq!(p.feet.mu, 0.51);
    assert_eq!(p.bellows.stiffness_n_per_m, 10.5);
    // Every key of the schema is documented by a comment in the default file.
    for (section, keys) in peri::model::params::SCHEMA {
        assert!(DEFAULT_TOML.contains(&format!("[{section}]")));
        for key in *keys {
            let line = DEFAULT_TOML
                .lines()
                .position(|l| l.starts_with(&format!("{key} =")))
                .expect(key);
            assert!(
                DEFAULT_TOML.lines().nth(line - 1).unwrap().starts_with('#'),
                "{key} has a comment"
            );
        }
    }
}

#[test]
fn toml_round_trip_is_exact() {
    let mut p = Params::defaults();
    p.feet.mu = 0.123456789012345;
    p.drive.snap_order = [1, 2, 3, 4, 5, 6];
    p.cell.sides = 5;
    p.cell.folded_twist_deg = 70.0;
    let text = p.to_toml_string();
    assert_eq!(Params::from_toml_str(&text).unwrap(), p);
}

#[test]
fn a_partial_file_keeps_the_other_defaults() {
    let p = Params::from_toml_str("[feet]\nmu = 0.3\n").unwrap();
    assert_eq!(p.feet.mu, 0.3);
    assert_eq!(p.cell, Params::defaults().cell);
}

#[test]
fn set_overrides_apply_in_order() {
    let p = set(&[
        "feet.mu=0.2",
        "feet.mu = 0.4",
        "drive.snap_order=[1,2,3,4,5,6]",
        "cell.radius_mm=12",
    ])
    .unwrap();
    assert_eq!(p.feet.mu, 0.4);
    assert_eq!(p.drive.snap_order, [1, 2, 3, 4, 5, 6]);
    assert_eq!(p.cell.radius_mm, 12.0);
}

fn err_text(r: Result<Params, ParamError>) -> String {
    r.expect_err("must be rejected").to_string()
}

#[test]
fn unknown_keys_are_named_with_a_suggestion() {
    let e = err_text(set(&["feet.muu=0.3"]));
    assert!(
        e.contains("feet.muu") && e.contains("did you mean `mu`"),
        "{e}"
    );
    let e = err_text(Params::from_toml_str("[cell]\nradius = 11\n"));
    assert!(
        e.contains("cell.radius") && e.contains("radius_mm") && e.contains("cell.sides"),
        "{e}"
    );
    let e = err_text(Params::from_toml_str("[bellow]\nstiffness_n_per_m = 1\n"));
    assert!(
        e.contains("[bellow]") && e.contains("did you mean `bellows`"),
        "{e}"
    );
    let e = err_text(set(&["feet.spacing_mm=3"]));
    assert!(
        e.contains("plate.spacing_mm"),
        "a key in the wrong section points to the right one: {e}"
    );
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err_text(Params::load(
        Some(("my.toml", "[cell]\nsides = 6\nradius_mm = = 3\n")),
        &[],
    ));
    assert!(
        e.contains("my.toml") && e.contains("line 3") && e.contains("column"),
        "{e}"
    );
}

#[test]
fn out_of_range_values_name_field_value_and_range() {
    for (arg, field, value) in [
        ("feet.mu=-0.1", "feet.mu", "-0.1"),
        ("cell.radius_mm=0", "cell.radius_mm", "0"),
        ("plate.mass_kg=nan", "plate.mass_kg", "NaN"),
        ("drive.speed_rpm=inf", "drive.speed_rpm", "inf"),
        ("bellows.preload_mm=200", "bellows.preload_mm", "200"),
        ("cell.sides=2", "cell.sides", "2"),
        ("cell.folded_twist_deg=125", "cell.folded_twist_deg", "125"),
        ("cell.folded_twist_deg=55", "cell.folded_twist_deg", "55"),
    ] {
        let e = err_text(set(&[arg]));
        assert!(
            e.contains(field) && e.contains(value) && e.contains("allowed"),
            "{arg}: {e}"
        );
    }
}

#[test]
fn geometry_without_a_deployed_state_is_rejected() {
    // θ2 = 180 − 360/n − θ1 ≤ 0.
    let e = err_text(set(&["cell.sides=4", "cell.folded_twist_deg=90"]));
    assert!(e.contains("θ2") && e.contains("(45, 90)"), "{e}");
}

#[test]
fn snap_order_must_be_a_permutation() {
    for bad in [
        "[1,2,3,4,5,5]",
        "[1,2,3]",
        "[0,1,2,3,4,5]",
        "[1,2,3,4,5,6,7]",
        "3",
        "[1.0,2,3,4,5,6]",
    ] {
        let e = err_text(set(&[&format!("drive.snap_order={bad}")]));
        assert!(
            e.contains("drive.snap_order") && e.contains("permutation"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn wrong_types_are_rejected() {
    let e = err_text(set(&["cell.sides=6.5"]));
    assert!(e.contains("cell.sides") && e.contains("integer"), "{e}");
    let e = err_text(set(&["feet.mu=\"high\""]));
    assert!(e.contains("feet.mu") && e.contains("number"), "{e}");
    let e = err_text(set(&["feet.mu=high"]));
    assert!(e.contains("feet.mu") && e.contains("high"), "{e}");
    let e = err_text(Params::from_toml_str("feet = 3\n"));
    assert!(e.contains("feet") && e.contains("table"), "{e}");
}

#[test]
fn malformed_set_strings_are_rejected() {
    for bad in ["feet.mu", "mu=0.3", "=3", ".=3", "feet.=3", "feet.mu="] {
        assert!(set(&[bad]).is_err(), "{bad}");
    }
}

#[test]
fn with_value_validates() {
    let p = Params::defaults();
    assert_eq!(p.with_value("feet.mu", 0.7).unwrap().feet.mu, 0.7);
    assert!(p.with_value("feet.mu", -1.0).is_err());
    assert!(p.with_value("cell.sides", 5.5).is_err());
    assert_eq!(p.with_value("cell.sides", 5.0).unwrap().cell.sides, 5);
    assert!(p.with_value("feet.nope", 1.0).is_err());
}

#[test]
fn measurement_csv_errors_name_line_and_column() {
    let ok = "gait,step,x_mm,y_mm\nforward,1,0.0,5.2\nleft,4,-7,11\n";
    assert_eq!(parse_measurements("m.csv", ok).unwrap().len(), 2);
    for (text, needle) in [
        ("gait,step,x,y\n", "header"),
        (
            "gait,step,x_mm,y_mm\nforward,1,0.0,abc\n",
            "line 2, column 4 (y_mm)",
        ),
        (
            "gait,step,x_mm,y_mm\nforward,1,0.0,1\nsideways,1,0,0\n",
            "line 3, column 1 (gait)",
        ),
        (
            "gait,step,x_mm,y_mm\nforward,7,0,0\n",
            "line 2, column 2 (step)",
        ),
        (
            "gait,step,x_mm,y_mm\nforward,1,0,0\nforward,1,0,1\n",
            "twice",
        ),
        ("gait,step,x_mm,y_mm\nforward,1,0\n", "line 2"),
        ("gait,step,x_mm,y_mm\nforward,1,nan,1\n", "column 3 (x_mm)"),
        ("gait,step,x_mm,y_mm\n", "no measurements"),
    ] {
        let e = parse_measurements("m.csv", text)
            .expect_err(text)
            .to_string();
        assert!(e.contains("m.csv") && e.contains(needle), "{text:?}: {e}");
    }
}

/// The error for `text`, which must be rejected.
fn csv_error(text: &str) -> String {
    parse_measurements("m.csv", text)
        .expect_err(&text.escape_debug().to_string()[..text.len().min(80)])
        .to_string()
}

#[test]
fn measurement_errors_name_the_physical_line_for_any_line_ending() {
    let rows = [
        "gait,step,x_mm,y_mm",
        "forward,1,0,1",
        "",
        "",
        "",
        "forward,2,zero,3",
    ];
    for (ending, what) in [("\n", "LF"), ("\r\n", "CRLF"), ("\r", "CR")] {
        let text = rows.join(ending) + ending;
        let e = csv_error(&text);
        assert!(e.contains("line 6, column 3 (x_mm)"), "{what}: {e}");
        // Without the final line ending, too.
        let e = csv_error(&rows.join(ending));
        assert!(e.contains("line 6, column 3 (x_mm)"), "{what}: {e}");
    }
    // Blank lines before the header and between rows, endings mixed.
    let e = csv_error("\n\ngait,step,x_mm,y_mm\r\n\r\nforward,1,0,1\r\rleft,9,0,0\n");
    assert!(e.contains("line 7, column 2 (step)"), "{e}");
    let e = csv_error("\n\r\n\rgait,step,x,y\n");
    assert!(e.contains("line 4: header"), "{e}");
    // A quoted field spanning two lines counts both.
    let e = csv_error("gait,step,x_mm,y_mm\nforward,1,\"0\n\",1\nforward,2,0,1,9\n");
    assert!(e.contains("line 4"), "{e}");
    // A row with the wrong number of fields.
    let e = csv_error("gait,step,x_mm,y_mm\r\n\r\nforward,1,0\r\n");
    assert!(e.contains("line 3"), "{e}");
}

#[test]
fn measurement_errors_count_a_million_blank_lines() {
    for ending in ["\n", "\r\n", "\r"] {
        let mut text = String::from("gait,step,x_mm,y_mm");
        text += ending;
        text += "forward,1,0,1";
        text += &ending.repeat(1_000_000);
        text += "forward,1,0,2";
        text += ending;
        let e = csv_error(&text);
        assert!(
            e.contains("line 1000002") && e.contains("twice"),
            "{ending:?}: {e}"
        );
        // And the rows either side of them are still read.
        let ok = text.replace("forward,1,0,2", "left,3,1,2");
        assert_eq!(parse_measurements("m.csv", &ok).unwrap().len(), 2);
    }
}

proptest! {
    #[test]
    fn random_toml_text_never_panics(text in "\\PC{0,200}") {
        let _ = Params::from_toml_str(&text);
    }

    #[test]
    fn toml_shaped_garbage_never_panics(
        section in "(cell|drive|plate|bellows|feet|[a-z]{1,6})",
        key in "[a-z_]{1,24}",
        value in "(-?[0-9]{1,4}(\\.[0-9]{0,3})?|nan|inf|-inf|\"[a-z]{0,4}\"|\\[[0-9, ]{0,20}\\]|true|\\{\\})",
    ) {
        let _ = Params::from_toml_str(&format!("[{section}]\n{key} = {value}\n"));
        let _ = Params::load(None, &[format!("{section}.{key}={value}")]);
    }

    #[test]
    fn known_keys_with_any_number_never_panic(idx in 0usize..13, v in proptest::num::f64::ANY) {
        let keys: Vec<String> = peri::model::params::SCHEMA.iter()
            .flat_map(|(s, ks)| ks.iter().map(move |k| format!("{s}.{k}")))
            .filter(|k| k != "drive.snap_order")
            .collect();
        let key = &keys[idx % keys.len()];
        let _ = Params::load(None, &[format!("{key}={v}")]);
        let _ = Params::defaults().with_value(key, v);
    }

    #[test]
    fn random_set_strings_never_panic(arg in "\\PC{0,60}") {
        let _ = Params::load(None, &[arg]);
    }

    #[test]
    fn random_csv_never_panics(text in "(gait,step,x_mm,y_mm\n)?[a-z0-9,.\\-\n\" ]{0,200}") {
        let _ = parse_measurements("fuzz.csv", &text);
    }
}
