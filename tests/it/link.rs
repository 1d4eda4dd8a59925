//! Design links: every parameter round-trips exactly, defaults are left out, bad keys and
//! values are refused with the parameter table's own messages; `peri --link` reads them.

use crate::common::{peri, rejects};
use peri::link::{DEFAULT_BASE, Link, fragment, parse, url};
use peri::model::params::{Field, PARAMS, Params};
use peri::model::robot::Gait;
use peri::scene::camera::CameraPreset;
use proptest::prelude::*;

#[test]
fn the_default_design_is_servos_gait_and_camera_only() {
    assert_eq!(
        fragment(&Link::default()),
        "phi_l=0&phi_r=0&gait=left&camera=iso"
    );
    assert_eq!(parse("").unwrap(), Link::default());
    assert_eq!(parse(DEFAULT_BASE).unwrap(), Link::default());
}

#[test]
fn a_link_names_what_differs_and_reads_back() {
    let link = Link {
        params: Params::defaults()
            .with_value("feet.mu", 0.3)
            .and_then(|p| p.with_value("bellows.stiffness_n_per_m", 20.0))
            .unwrap(),
        phi_deg: [100.0, 200.0],
        gait: Gait::Left,
        camera: CameraPreset::Top,
    };
    let u = url("https://example.org/peri/index.html?x=1#old", &link);
    assert_eq!(
        u,
        "https://example.org/peri/index.html?x=1#bellows.stiffness_n_per_m=20&feet.mu=0.3\
         &phi_l=100&phi_r=200&gait=left&camera=top"
    );
    assert_eq!(parse(&u).unwrap(), link);
    // The fragment alone, with or without `#`, in any order.
    assert_eq!(
        parse("#camera=top&gait=left&phi_r=200&phi_l=100&feet.mu=0.3&bellows.stiffness_n_per_m=20")
            .unwrap(),
        link
    );
    assert_eq!(parse(&fragment(&link)).unwrap(), link);
    // Percent-escapes are read (a browser may write them).
    let order = parse("#drive.snap_order=%5B4%2C3%2C2%2C5%2C1%2C6%5D").unwrap();
    assert_eq!(order.params.drive.snap_order, [4, 3, 2, 5, 1, 6]);
    assert_eq!(parse(&fragment(&order)).unwrap(), order);
}

/// A value of `spec` other than its default, inside its allowed range at the defaults.
fn other_value(spec: &peri::model::params::ParamSpec, t: f64) -> Option<f64> {
    let d = Params::defaults();
    let (lo, hi) = spec.bounds(&d)?;
    let v = lo + t * (hi - lo);
    Some(match spec.field {
        Field::Integer { .. } => v.round(),
        _ => v,
    })
}

#[test]
fn every_parameter_round_trips_exactly() {
    let mut tried = 0;
    for spec in PARAMS.iter().filter(|s| s.is_numeric()) {
        for t in [0.0, 0.123456789, 0.5, 1.0 / 3.0, 1.0] {
            let Some(v) = other_value(spec, t) else {
                continue;
            };
            let Ok(params) = Params::defaults().with_value(&spec.name(), v) else {
                continue;
            };
            if params == Params::defaults() {
                continue;
            }
            let link = Link {
                params,
                ..Link::default()
            };
            let frag = fragment(&link);
            assert!(frag.starts_with(&format!("{}=", spec.name())), "{frag}");
            assert_eq!(parse(&frag).unwrap(), link, "{frag}");
            tried += 1;
        }
    }
    assert!(tried >= 3 * (PARAMS.len() - 1), "only {tried} values tried");
}

proptest! {
    #![proptest_config(crate::common::fixed(64))]
    #[test]
    fn any_servo_angles_and_values_round_trip(
        l in 0.0f64..300.0, r in 0.0f64..300.0, mu in 0.0f64..2.0, k in 0.0f64..1050.0,
        gait in 0usize..3, camera in 0usize..3,
    ) {
        let Ok(params) = Params::defaults()
            .with_value("feet.mu", mu)
            .and_then(|p| p.with_value("bellows.stiffness_n_per_m", k)) else {
            return Ok(());
        };
        let link = Link {
            params,
            phi_deg: [l, r],
            gait: Gait::ALL[gait],
            camera: CameraPreset::ALL[camera],
        };
        prop_assert_eq!(parse(&url(DEFAULT_BASE, &link)).unwrap(), link);
    }
}

#[test]
fn bad_links_are_refused_with_the_key_and_the_table_s_message() {
    let refused = |text: &str| parse(text).unwrap_err();
    // A bad value: the same words `--set` gives, under its key.
    let e = refused("#feet.mu=7");
    assert_eq!(e.key, "feet.mu");
    let set = Params::load(None, &["feet.mu=7".to_string()]).unwrap_err();
    assert_eq!(e.message, set.to_string());
    // An unknown key: the table's suggestion.
    let e = refused("#feet.muu=0.3");
    assert_eq!(e.key, "feet.muu");
    assert!(e.message.contains("feet.mu"), "{}", e.message);
    let e = refused("#cell.sides=six");
    assert_eq!(
        (e.key.as_str(), e.message.contains("integer")),
        ("cell.sides", true)
    );
    // Servo angles against the design's range, gait and camera by name.
    let e = refused("#phi_l=400");
    assert_eq!(e.key, "phi_l");
    assert!(e.message.contains("allowed 0..=300"), "{}", e.message);
    assert_eq!(refused("#phi_r=NaN").key, "phi_r");
    assert_eq!(refused("#phi_r=ten").key, "phi_r");
    let e = refused("#gait=sideways");
    assert_eq!(e.key, "gait");
    assert!(e.message.contains("forward, left or right"));
    assert_eq!(refused("#camera=fisheye").key, "camera");
    // Twice the same key, a broken escape, a key without a section.
    let e = refused("#feet.mu=0.3&feet.mu=0.4");
    assert_eq!(
        (e.key.as_str(), e.message.as_str()),
        ("feet.mu", "\"feet.mu\" is given twice")
    );
    // Another spelling of the same key is the same key: a space after it, written as `+` or
    // `%20`, or before it.
    for twice in [
        "#feet.mu=0.3&feet.mu+=0.9",
        "#feet.mu=0.3&feet.mu%20=0.9",
        "#feet.mu=0.3&%20feet.mu=0.9",
        "#phi_l=10&phi_l+=20",
    ] {
        let e = refused(twice);
        assert!(e.message.ends_with("is given twice"), "{twice}: {e:?}");
    }
    // A `#` in a value, hexadecimal and digit separators are refused as `--set` refuses them.
    for bad in [
        "#feet.mu=0.3#junk",
        "#feet.mu=0x1",
        "#feet.mu=1_0",
        "#phi_l=0x10",
    ] {
        let e = refused(bad);
        assert!(e.message.contains("expected a number"), "{bad}: {e:?}");
    }
    assert_eq!(refused("#feet.mu=%ZZ").key, "feet.mu");
    assert_eq!(refused("#mu=0.3").key, "mu");
    // Values that are each fine but together describe no robot: named by the table.
    let e = refused("#cell.sides=3&cell.folded_twist_deg=61");
    assert!(e.key.starts_with("cell."), "{e:?}");
}

/// A link is bounded: 80 000 keys are refused at once by length, and a 1 MB value is echoed
/// in a few dozen characters.
#[test]
fn huge_links_are_refused_quickly_and_echoed_briefly() {
    let many: String = (0..80_000).map(|i| format!("k{i}.x=1&")).collect();
    let start = std::time::Instant::now();
    let e = parse(&format!("#{many}")).unwrap_err();
    assert!(
        e.message.contains("at most"),
        "{}",
        &e.message[..200.min(e.message.len())]
    );
    assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    // Within the bound, many distinct unknown keys: refused by the first.
    let some: String = (0..1500).map(|i| format!("k{i}=1&")).collect();
    assert!(parse(&format!("#{some}")).unwrap_err().message.len() < 400);
    let value = "9".repeat(15_000);
    let e = parse(&format!("#feet.mu=0.{value}x")).unwrap_err();
    assert!(e.message.len() < 400, "{} bytes", e.message.len());
    assert!(e.message.contains("more characters"), "{}", e.message);
}

#[test]
fn peri_link_uses_the_link_s_design() {
    let link = "http://localhost:8000/#feet.mu=0.3&phi_l=100&phi_r=200&gait=left";
    let via_link = peri()
        .args(["--link", link, "gait", "--preset", "forward"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let via_set = peri()
        .args(["--set", "feet.mu=0.3", "gait", "--preset", "forward"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert_eq!(via_link, via_set);
    // --set applies after the link.
    let both = peri()
        .args(["--link", "#feet.mu=0.9", "--set", "feet.mu=0.3"])
        .args(["gait", "--preset", "forward"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert_eq!(both, via_set);
    rejects(
        &["--link", "#feet.mu=7", "summary"],
        &["--link: design link:", "feet.mu", "out of range"],
    );
    rejects(&["--link", "#phi_l=400", "summary"], &["phi_l = 400"]);
    rejects(
        &["--link", "#feet.mu=0.3", "--params", "x.toml", "summary"],
        &["cannot be used with"],
    );
}
