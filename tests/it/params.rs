//! Parameter parsing and validation at the boundary, including garbage input.

use crate::common;

use peri::model::params::{DEFAULT_TOML, PARAMS, ParamError, ParamSpec, Params, markdown_table};
use peri::model::validate::parse_measurements;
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
    // Every key of the table is documented by a comment in the default file, and the file's
    // values are the table's defaults.
    for spec in PARAMS {
        assert!(DEFAULT_TOML.contains(&format!("[{}]", spec.section)));
        let line = DEFAULT_TOML
            .lines()
            .position(|l| l.starts_with(&format!("{} =", spec.key)))
            .expect(spec.key);
        assert!(
            DEFAULT_TOML.lines().nth(line - 1).unwrap().starts_with('#'),
            "{} has a comment",
            spec.key
        );
    }
    assert_eq!(Params::from_toml_str(DEFAULT_TOML).unwrap(), p);
    p.validate().unwrap();
}

#[test]
fn the_readme_parameter_table_is_generated_from_the_program() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let (begin, end) = ("<!-- params:begin -->\n", "<!-- params:end -->");
    let a = readme.find(begin).expect("README has the begin marker") + begin.len();
    let b = readme.find(end).expect("README has the end marker");
    let table = markdown_table();
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, format!("{}{table}{}", &readme[..a], &readme[b..])).unwrap();
        return;
    }
    assert_eq!(
        &readme[a..b],
        table,
        "README's parameter table is stale: UPDATE_SNAPSHOTS=1 cargo test --release --test it params::"
    );
    for spec in PARAMS {
        assert!(table.contains(&format!("`{}`", spec.name())));
    }
}

#[test]
fn validate_is_the_complete_gate_and_names_the_key() {
    // Params built directly (as a window or a library caller would) with each invalid value.
    let mut cases: Vec<(Params, &str)> = Vec::new();
    for spec in PARAMS {
        let name = spec.name();
        let Some((lo, hi)) = spec.bounds(&Params::defaults()) else {
            continue;
        };
        for bad in [lo - 1.0, hi * 2.0 + 1.0, f64::NAN, f64::INFINITY, -1e-300] {
            if bad >= lo && bad <= hi {
                continue;
            }
            let Ok(p) = Params::defaults().with_value(&name, bad) else {
                // with_value itself refuses (validates); build the struct by hand instead.
                let mut p = Params::defaults();
                set_raw(&mut p, &name, bad);
                cases.push((p, spec.key));
                continue;
            };
            panic!("{name} = {bad} accepted: {p:?}");
        }
    }
    for order in [[0; 6], [1, 1, 2, 3, 4, 5], [1, 2, 3, 4, 5, 7]] {
        let mut p = Params::defaults();
        p.drive.snap_order = order;
        cases.push((p, "snap_order"));
    }
    let mut p = Params::defaults();
    p.cell.sides = 2;
    cases.push((p, "sides"));
    assert!(cases.len() > 40);
    for (p, key) in cases {
        let e = p.validate().expect_err(key);
        let fields = e.fields();
        assert!(
            fields.iter().any(|f| f.ends_with(key)),
            "{key}: {e} names {fields:?}"
        );
        assert!(e.to_string().contains(key), "{e}");
    }
}

/// Sets a field directly, bypassing every check.
fn set_raw(p: &mut Params, name: &str, v: f64) {
    match name {
        "cell.sides" => {
            p.cell.sides = if v.is_finite() && v > 0.0 {
                v as u32
            } else {
                0
            }
        }
        "cell.radius_mm" => p.cell.radius_mm = v,
        "cell.folded_height_mm" => p.cell.folded_height_mm = v,
        "cell.folded_twist_deg" => p.cell.folded_twist_deg = v,
        "cell.bar_stiffness_n_per_mm" => p.cell.bar_stiffness_n_per_mm = v,
        "drive.stiffness_nmm_per_rad" => p.drive.stiffness_nmm_per_rad = v,
        "drive.speed_rpm" => p.drive.speed_rpm = v,
        "plate.mass_kg" => p.plate.mass_kg = v,
        "plate.spacing_mm" => p.plate.spacing_mm = v,
        "bellows.stiffness_n_per_m" => p.bellows.stiffness_n_per_m = v,
        "bellows.preload_mm" => p.bellows.preload_mm = v,
        "bellows.free_length_mm" => p.bellows.free_length_mm = v,
        "feet.mu" => p.feet.mu = v,
        other => panic!("unknown {other}"),
    }
}

#[test]
fn the_issue_examples_of_unphysical_values_are_refused() {
    for (arg, key) in [
        ("drive.speed_rpm=1e-6", "drive.speed_rpm"),
        ("plate.mass_kg=1e-12", "plate.mass_kg"),
        ("cell.radius_mm=1e-300", "cell.radius_mm"),
    ] {
        let e = err_text(set(&[arg]));
        assert!(e.contains(key) && e.contains("allowed"), "{arg}: {e}");
    }
}

#[test]
fn geometry_that_cannot_be_driven_names_the_cell_parameters() {
    // n = 3, θ1 = 45°: θ2 = 15°, Δθ = 30°, six cells turn only 180° of the gaits' 200°.
    let e = err_text(set(&["cell.sides=3", "cell.folded_twist_deg=45"]));
    assert!(
        e.contains("cell.folded_twist_deg") && e.contains("cell.sides") && e.contains("200"),
        "{e}"
    );
    let mut p = Params::defaults();
    p.cell.sides = 3;
    p.cell.folded_twist_deg = 45.0;
    let fields = p.validate().unwrap_err().fields();
    assert_eq!(fields, ["cell.folded_twist_deg", "cell.sides"]);
    // The bounds the window's slider shows are exactly the accepted ones.
    let spec = ParamSpec::find("cell.folded_twist_deg").unwrap();
    let (lo, hi) = spec.bounds(&p).unwrap();
    assert!(p.with_value("cell.folded_twist_deg", lo).is_ok());
    assert!(p.with_value("cell.folded_twist_deg", hi).is_ok());
    assert!(p.with_value("cell.folded_twist_deg", lo - 1e-9).is_err());
    assert!(p.with_value("cell.folded_twist_deg", hi + 1e-9).is_err());
}

#[test]
fn a_set_value_is_one_number_in_the_one_number_syntax() {
    let e = err_text(set(&["feet.mu=5\n[feet]\nmu=99"]));
    assert!(
        e.contains("feet.mu") && e.contains("expected a number"),
        "{e}"
    );
    let e = err_text(set(&["feet.mu=0.3\nx = 1"]));
    assert!(e.contains("expected a number"), "{e}");
    // TOML's own forms and a comment after the value are refused, as the window refuses them.
    for bad in [
        "0.3#junk",
        "0.3 # low",
        "0x1",
        "1_00",
        "+inf",
        "nan",
        "0o7",
        "1,5",
    ] {
        let e = err_text(set(&[&format!("feet.mu={bad}")]));
        assert!(
            e.contains("`feet.mu`")
                && e.contains(&format!("{bad:?}"))
                && e.contains("expected a number"),
            "{bad}: {e}"
        );
    }
    let e = err_text(set(&["cell.sides=0x6"]));
    assert!(
        e.contains("cell.sides") && e.contains("expected an integer"),
        "{e}"
    );
    let e = err_text(set(&["drive.snap_order=[3,4,2,5,1,0x6]"]));
    assert!(e.contains("drive.snap_order"), "{e}");
    assert_eq!(set(&[" feet . mu = 0.3 "]).unwrap().feet.mu, 0.3);
    assert_eq!(set(&["cell.sides=5"]).unwrap().cell.sides, 5);
    assert_eq!(set(&["cell.sides=5.0"]).unwrap().cell.sides, 5);
    assert_eq!(
        set(&["drive.snap_order=[1, 2, 3, 4, 5, 6]"])
            .unwrap()
            .drive
            .snap_order,
        [1, 2, 3, 4, 5, 6]
    );
}

#[test]
fn a_file_holds_its_numbers_to_the_same_syntax() {
    for bad in ["mu = 0x1", "mu = 1_0", "mu = +inf", "mu = nan"] {
        let e = Params::from_toml_str(&format!("[feet]\n{bad}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("feet.mu") && e.contains("expected a number"),
            "{bad}: {e}"
        );
    }
    let e = Params::from_toml_str("[drive]\nsnap_order = [3, 4, 2, 5, 1, 0x6]\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("drive.snap_order"), "{e}");
    let p = Params::from_toml_str(
        "[feet]\nmu = 0.3 # low\n[drive]\nsnap_order = [3, 4, 2, 5, 1, 6,]\n",
    );
    assert_eq!(p.unwrap().feet.mu, 0.3);
}

#[test]
fn an_overflowing_number_is_out_of_range() {
    let e = err_text(set(&["feet.mu=1e999"]));
    assert!(e.contains("feet.mu") && e.contains("out of range"), "{e}");
}

#[test]
fn toml_round_trip_is_exact() {
    let mut p = Params::defaults();
    p.feet.mu = 0.123456789012345;
    p.drive.snap_order = [1, 2, 3, 4, 5, 6];
    p.cell.sides = 5;
    p.cell.folded_twist_deg = 75.0;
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
        ("drive.speed_rpm=1e999", "drive.speed_rpm", "inf"),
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
    // Not numbers at all, in the one number syntax.
    for arg in ["plate.mass_kg=nan", "drive.speed_rpm=inf"] {
        let e = err_text(set(&[arg]));
        assert!(e.contains("expected a number"), "{arg}: {e}");
    }
}

#[test]
fn geometry_without_a_deployed_state_is_rejected() {
    // θ2 = 180 − 360/n − θ1 ≤ 0.
    let e = err_text(set(&["cell.sides=4", "cell.folded_twist_deg=90"]));
    assert!(e.contains("θ2") && e.contains("[61.667, 89.000]"), "{e}");
}

#[test]
fn snap_order_must_be_a_permutation() {
    for bad in [
        "[1,2,3,4,5,5]",
        "[1,2,3]",
        "[0,1,2,3,4,5]",
        "[1,2,3,4,5,6,7]",
        "3",
        "[1.5,2,3,4,5,6]",
        "[0x1,2,3,4,5,6]",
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
    #![proptest_config(common::fixed(256))]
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
        let keys: Vec<String> = PARAMS.iter()
            .filter(|s| s.is_numeric())
            .map(ParamSpec::name)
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

#[test]
fn every_parameter_is_explored_over_a_part_of_its_allowed_range() {
    use peri::model::params::Field;
    for spec in PARAMS.iter().filter(|s| s.is_numeric()) {
        let name = spec.name();
        let e = spec.explore().unwrap();
        let (min, max) = match spec.field {
            Field::Real { min, max, .. } => (min, max),
            Field::Integer { min, max, .. } => (min as f64, max as f64),
            Field::Order { .. } => unreachable!(),
        };
        assert!(
            min <= e.min && e.min < e.max && e.max <= max,
            "{name}: {e:?}"
        );
        let d = spec.default_value().unwrap();
        assert!(
            e.min <= d && d <= e.max,
            "{name}: default {d} outside {e:?}"
        );
        // Logarithmic where the range spans decades (and so starts above zero).
        assert_eq!(e.log, e.min > 0.0 && e.max / e.min >= 50.0, "{name}: {e:?}");
        // Narrowed to what the defaults allow, it is still a range holding the default.
        let (lo, hi) = spec.explore_in(&Params::defaults()).unwrap();
        assert!(lo < hi && lo <= d && d <= hi, "{name}: {lo}…{hi}");
    }
    let range = |key: &str| {
        let e = ParamSpec::find(key).unwrap().explore().unwrap();
        (e.min, e.max)
    };
    // The paper's Pareto sweeps and the default design map are the table's ranges.
    assert_eq!(range("bellows.stiffness_n_per_m"), (0.0, 50.0));
    assert_eq!(range("feet.mu"), (0.1, 1.0));
    use peri::figures::build::{MapSpec, SweepSpec};
    let m = MapSpec::default();
    assert_eq!(m.x_range, range(&m.x_key));
    assert_eq!(m.y_range, range(&m.y_key));
    for s in [SweepSpec::bellows(), SweepSpec::friction()] {
        assert_eq!(s.range, range(&s.key));
    }
}

#[test]
fn the_bounds_of_a_parameter_are_exactly_what_the_gate_accepts() {
    // Every combined check narrows both of its parameters: the radius by the folded height
    // and the spacing, the number of sides by the folded twist, the free length by the
    // preload.
    let d = Params::defaults();
    for (name, lo, hi) in [
        ("cell.radius_mm", 6.0, 22.0),
        ("cell.sides", 4.0, 8.0),
        ("bellows.free_length_mm", 31.5, 1000.0),
    ] {
        let spec = ParamSpec::find(name).unwrap();
        assert_eq!(spec.bounds(&d), Some((lo, hi)), "{name}");
    }
    for spec in PARAMS.iter().filter(|s| s.is_numeric()) {
        let name = spec.name();
        let (lo, hi) = spec.bounds(&d).unwrap();
        let step = if name == "cell.sides" {
            1.0
        } else {
            1e-9 * hi.abs().max(1.0)
        };
        assert!(d.with_value(&name, lo).is_ok(), "{name} = {lo}");
        assert!(d.with_value(&name, hi).is_ok(), "{name} = {hi}");
        assert!(d.with_value(&name, lo - step).is_err(), "{name} below {lo}");
        assert!(d.with_value(&name, hi + step).is_err(), "{name} above {hi}");
    }
}

#[test]
fn a_whole_number_axis_takes_each_whole_value_once() {
    use peri::figures::axes::{axis_range, axis_values};
    use peri::figures::build::MapSpec;
    assert_eq!(
        axis_values("cell.sides", (4.0, 8.0), 64),
        [4.0, 5.0, 6.0, 7.0, 8.0]
    );
    assert_eq!(
        axis_values("cell.sides", (3.0, 12.0), 4),
        [3.0, 6.0, 9.0, 12.0]
    );
    assert_eq!(axis_values("cell.sides", (4.2, 4.8), 64), Vec::<f64>::new());
    // A map over the number of sides and the folded twist: narrowed so that every cell is a
    // design (the twist bounds move with the number of sides).
    let d = Params::defaults();
    let x = axis_range(&d, "cell.sides", Some(("feet.mu", (0.1, 1.0)))).unwrap();
    let y = axis_range(&d, "cell.folded_twist_deg", Some(("cell.sides", x))).unwrap();
    let spec = MapSpec {
        x_key: "cell.sides".into(),
        x_range: x,
        y_key: "cell.folded_twist_deg".into(),
        y_range: y,
        steps: (64, 8),
    };
    spec.check(&d).unwrap();
    for n in spec.xs() {
        for t in spec.ys() {
            d.with_value("cell.sides", n)
                .and_then(|p| p.with_value("cell.folded_twist_deg", t))
                .unwrap_or_else(|e| panic!("n = {n}, θ1 = {t}: {e}"));
        }
    }
    // Where the other axis reaches designs that are not, it says why.
    let e = axis_range(
        &d,
        "cell.folded_twist_deg",
        Some(("cell.sides", (3.0, 12.0))),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("cell.folded_twist_deg") && e.contains("cell.sides"),
        "{e}"
    );
}
