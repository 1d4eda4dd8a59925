//! Fabrication tolerances: one syntax in a file, `--set` and a design link, every bad input
//! refused naming the field; perturbed designs from scrambled Sobol points, deterministic, with
//! common random numbers, distributed as specified.

use crate::common::{peri, rejects};
use peri::link::{Link, fragment, parse};
use peri::model::params::{DEFAULT_TOML, PARAMS, ParamError, Params};
use peri::model::tolerance::{MAX_SAMPLES, Spread, Tolerance, Tolerances, mean_and_se, samples};

fn set(args: &[&str]) -> Result<Params, ParamError> {
    Params::load(
        None,
        &args.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
}

fn message(r: Result<Params, ParamError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn a_design_without_a_tolerance_table_has_the_defaults() {
    let d = Params::defaults();
    assert_eq!(d.tolerance, Tolerances::defaults());
    assert_eq!(
        Params::from_toml_str("[feet]\nmu = 0.3\n")
            .unwrap()
            .tolerance,
        d.tolerance
    );
    assert_eq!(Params::from_toml_str(DEFAULT_TOML).unwrap(), d);
    let t = &d.tolerance;
    assert_eq!(t.get("cell.radius_mm"), Some(Tolerance::abs(0.2)));
    assert_eq!(
        t.get("drive.stiffness_nmm_per_rad"),
        Some(Tolerance::rel(0.1))
    );
    assert_eq!(t.get("bellows.preload_mm"), Some(Tolerance::abs(2.0)));
    assert_eq!(t.get("plate.mass_kg"), Some(Tolerance::rel(0.02)));
    assert_eq!(t.get("feet.mu"), Some(Tolerance::rel(0.1)));
    // Whole numbers and the snap order have none.
    assert_eq!(t.get("cell.sides"), None);
    assert_eq!(t.get("drive.snap_order"), None);
    // Every real parameter has a documented default.
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/model.md")).unwrap();
    let section = &doc[doc.find("## 12. Fabrication tolerance").expect("docs §12")..];
    for (spec, tol) in t.iter() {
        let row = format!("| `{}` | {} |", spec.name(), tol.text(spec));
        assert!(section.contains(&row), "docs/model.md §12 lacks {row}");
        assert!(DEFAULT_TOML.contains(&format!("\"{}\" = \"{}\"", spec.name(), tol.text(spec))));
    }
    assert_eq!(t.iter().count(), PARAMS.len() - 2);
}

#[test]
fn one_syntax_in_a_file_in_set_and_in_a_link() {
    let mu = |p: Params| p.tolerance.get("feet.mu").unwrap();
    let file = |body: &str| Params::from_toml_str(&format!("[tolerance]\n{body}\n"));
    // Relative, absolute with or without the unit, uniform, exact.
    assert_eq!(
        mu(file("\"feet.mu\" = \"20%\"").unwrap()),
        Tolerance::rel(0.2)
    );
    assert_eq!(mu(file("feet.mu = \"20 %\"").unwrap()), Tolerance::rel(0.2));
    assert_eq!(
        mu(file("feet.mu = \"0.05\"").unwrap()),
        Tolerance::abs(0.05)
    );
    assert_eq!(
        mu(file("feet.mu = \" 5% uniform \"").unwrap()),
        Tolerance::rel(0.05).uniform()
    );
    assert_eq!(
        mu(file("feet.mu = \"0.05 normal\"").unwrap()),
        Tolerance::abs(0.05)
    );
    assert_eq!(mu(file("feet.mu = \"0\"").unwrap()), Tolerance::EXACT);
    let y0 = |p: Params| p.tolerance.get("bellows.preload_mm").unwrap();
    for text in ["1 mm", "1mm", "1", "1e0 mm normal"] {
        assert_eq!(
            y0(file(&format!("\"bellows.preload_mm\" = \"{text}\"")).unwrap()),
            Tolerance::abs(1.0),
            "{text}"
        );
    }
    assert_eq!(
        y0(Params::from_toml_str("[tolerance.bellows]\npreload_mm = \"1 mm uniform\"\n").unwrap()),
        Tolerance::abs(1.0).uniform()
    );
    // --set, its key normalised as every key is.
    let p = set(&[
        " tolerance . feet . mu =15% uniform",
        "tolerance.drive.speed_rpm=0",
    ])
    .unwrap();
    assert_eq!(mu(p.clone()), Tolerance::rel(0.15).uniform());
    assert_eq!(p.tolerance.get("drive.speed_rpm"), Some(Tolerance::EXACT));
    // The other tolerances keep their defaults; a file's are overridden by --set.
    assert_eq!(p.tolerance.get("plate.mass_kg"), Some(Tolerance::rel(0.02)));
    let p = Params::load(
        Some(("f.toml", "[tolerance]\n\"feet.mu\" = \"20%\"\n")),
        &["tolerance.feet.mu=0.1".to_string()],
    )
    .unwrap();
    assert_eq!(mu(p), Tolerance::abs(0.1));
    // A link: what differs from the defaults, `%` escaped; read back exactly.
    let p = set(&[
        "tolerance.feet.mu=15% uniform",
        "tolerance.bellows.preload_mm=0.5",
    ])
    .unwrap();
    let link = Link {
        params: p,
        ..Link::default()
    };
    let f = fragment(&link);
    assert_eq!(
        f,
        "tolerance.bellows.preload_mm=0.5%20mm&tolerance.feet.mu=15%25%20uniform\
         &phi_l=0&phi_r=0&gait=left&camera=iso"
    );
    assert_eq!(parse(&f).unwrap(), link);
    assert_eq!(
        parse("#tolerance.feet.mu=15%25+uniform&tolerance.bellows.preload_mm=0.5").unwrap(),
        link
    );
    // Tolerances are part of the design: equality (and so the window's unsaved mark) sees them.
    assert_ne!(link.params, Params::defaults());
}

#[test]
fn saving_keeps_every_tolerance() {
    let mut p = Params::defaults();
    let t = &mut p.tolerance;
    t.set("feet.mu", Tolerance::rel(0.123456789).uniform())
        .unwrap();
    t.set("cell.radius_mm", Tolerance::EXACT).unwrap();
    t.set("plate.mass_kg", Tolerance::abs(0.001)).unwrap();
    t.set("drive.stiffness_nmm_per_rad", Tolerance::rel(1.0 / 3.0))
        .unwrap();
    let text = p.to_toml_string();
    assert!(text.contains("[tolerance]\n"), "{text}");
    assert!(
        text.contains("\"feet.mu\" = \"12.3456789% uniform\""),
        "{text}"
    );
    assert!(text.contains("\"cell.radius_mm\" = \"0 mm\""), "{text}");
    assert_eq!(Params::from_toml_str(&text).unwrap(), p);
    // And through JSON (the page's worker gets designs so).
    let json = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<Params>(&json).unwrap(), p);
    // A JSON design without tolerances has the defaults.
    let mut v = serde_json::to_value(Params::defaults()).unwrap();
    v.as_object_mut().unwrap().remove("tolerance");
    assert_eq!(
        serde_json::from_value::<Params>(v).unwrap(),
        Params::defaults()
    );
}

#[test]
fn bad_tolerances_are_refused_naming_the_field_value_and_what_is_allowed() {
    let syntax = "a tolerance such as 10%, 0.05 or 10% uniform: a spread, relative (%) or \
                  absolute (in the parameter's unit, here none), then optionally normal (the \
                  default) or uniform";
    let reals = "cell.radius_mm, cell.folded_height_mm, cell.folded_twist_deg, \
                 cell.bar_stiffness_n_per_mm, drive.stiffness_nmm_per_rad, drive.speed_rpm, \
                 plate.mass_kg, plate.spacing_mm, bellows.stiffness_n_per_m, \
                 bellows.preload_mm, bellows.free_length_mm, feet.mu";
    let cases: Vec<(&str, String)> = vec![
        (
            "tolerance.feet.muu=10%",
            format!(
                "unknown key `tolerance.feet.muu`; the keys of [tolerance] are {reals} (did you \
                 mean `feet.mu`?)"
            ),
        ),
        (
            "tolerance.feet.mu=-1%",
            "`tolerance.feet.mu` = \"-1%\" is out of range: allowed a spread of at least 0 (it \
             is ± the spread either side)"
                .into(),
        ),
        (
            "tolerance.feet.mu=100%",
            "`tolerance.feet.mu` = \"100%\" is out of range: allowed a relative spread below \
             100% (a spread of 100 % or more reaches zero)"
                .into(),
        ),
        (
            "tolerance.feet.mu=1e999",
            "`tolerance.feet.mu` = \"1e999\" is out of range: allowed a finite spread".into(),
        ),
        (
            "tolerance.cell.sides=1",
            format!(
                "`tolerance.cell.sides`: a whole number has no tolerance (it is the same in \
                 every robot built); the parameters with a tolerance are {reals}"
            ),
        ),
        (
            "tolerance.drive.snap_order=1",
            format!(
                "`tolerance.drive.snap_order`: a list has no tolerance (it is the same in every \
                 robot built); the parameters with a tolerance are {reals}"
            ),
        ),
        (
            "tolerance.feet.mu=0x10%",
            format!(
                "`tolerance.feet.mu` = \"0x10%\": expected {syntax} (a decimal such as 1.5, -3 \
                 or 1e-3: no hexadecimal, digit separators, commas, units or text after it)"
            ),
        ),
        (
            "tolerance.feet.mu=10% gaussian",
            format!(
                "`tolerance.feet.mu` = \"10% gaussian\": expected {syntax} (\"gaussian\": not a \
                 distribution; normal or uniform)"
            ),
        ),
        (
            "tolerance.feet.mu=uniform",
            format!(
                "`tolerance.feet.mu` = \"uniform\": expected {syntax} (no spread before the \
                 distribution)"
            ),
        ),
        (
            "tolerance.feet.mu=",
            format!("`tolerance.feet.mu` = \"\": expected {syntax} (empty)"),
        ),
        (
            "tolerance.feet.mu=1 2 uniform",
            format!(
                "`tolerance.feet.mu` = \"1 2 uniform\": expected {syntax} (\"2\": neither the \
                 unit of feet.mu (none) nor a distribution (normal or uniform))"
            ),
        ),
        (
            "tolerance.bellows.preload_mm=2 cm",
            "`tolerance.bellows.preload_mm` = \"2 cm\": expected a tolerance such as 10%, 0.2 \
             mm or 10% uniform: a spread, relative (%) or absolute (in mm), then optionally \
             normal (the default) or uniform (\"cm\": neither the unit of bellows.preload_mm (mm) nor a distribution (normal \
             or uniform))"
                .into(),
        ),
        (
            "tolerance=10%",
            "malformed --set `tolerance=10%`: a tolerance names its parameter: \
             tolerance.section.key=spread (expected section.key=value, e.g. feet.mu=0.4)"
                .into(),
        ),
    ];
    for (arg, want) in &cases {
        assert_eq!(&message(set(&[arg])), want, "{arg}");
    }
    // The same messages from a file, and field names for the window and links.
    let e = Params::from_toml_str("[tolerance]\n\"feet.mu\" = \"-1%\"\n").unwrap_err();
    assert_eq!(e.to_string(), cases[1].1);
    assert_eq!(e.fields(), ["tolerance.feet.mu"]);
    // A key given twice, in two spellings TOML does not see as one.
    assert_eq!(
        Params::from_toml_str("[tolerance]\n\"feet.mu\" = \"1%\"\nfeet.mu = \"2%\"\n")
            .unwrap_err()
            .to_string(),
        "`tolerance.feet.mu` is given twice in parameters"
    );
    assert_eq!(
        Params::from_toml_str("[tolerance]\n\"feet.mu\" = \"1%\"\n\" feet . mu\" = \"2%\"\n")
            .unwrap_err()
            .to_string(),
        "`tolerance.feet.mu` is given twice in parameters"
    );
    // A value that is not text.
    assert_eq!(
        Params::from_toml_str("[tolerance]\nfeet.mu = 0.1\n")
            .unwrap_err()
            .to_string(),
        "`tolerance.feet.mu` = 0.1: expected a tolerance as text, e.g. \"10%\", \"0.2 mm\" or \
         \"10% uniform\""
    );
    assert_eq!(
        Params::from_toml_str("tolerance = 3\n")
            .unwrap_err()
            .to_string(),
        "`tolerance` = 3: expected a table [tolerance]"
    );
    assert!(
        Params::from_toml_str("[tolerence]\n")
            .unwrap_err()
            .to_string()
            .contains("[bellows], [feet], [tolerance] (did you mean `tolerance`?)")
    );
    // A link: the key at fault and the same message; twice is refused as every key.
    let e = parse("#tolerance.feet.mu=-1%25").unwrap_err();
    assert_eq!(
        (e.key.as_str(), e.message.as_str()),
        ("tolerance.feet.mu", cases[1].1.as_str())
    );
    let e = parse("#tolerance.feet.mu=1%25&tolerance.feet.mu%20=2%25").unwrap_err();
    assert_eq!(e.message, "\"tolerance.feet.mu\" is given twice");
    // Tolerances built in code are checked by the gate.
    let mut p = Params::defaults();
    p.tolerance = Tolerances::exact();
    assert!(p.tolerance.set("feet.mu", Tolerance::abs(-0.1)).is_err());
    assert!(p.tolerance.set("feet.mu", Tolerance::rel(1.0)).is_err());
    assert!(
        p.tolerance
            .set("feet.mu", Tolerance::abs(f64::NAN))
            .is_err()
    );
    assert!(p.tolerance.set("cell.sides", Tolerance::abs(1.0)).is_err());
    assert_eq!(p.tolerance, Tolerances::exact());
}

#[test]
fn the_command_line_refuses_a_bad_tolerance_with_exit_code_2() {
    rejects(
        &["--set", "tolerance.feet.mu=-5%", "summary"],
        &["`tolerance.feet.mu` = \"-5%\" is out of range: allowed a spread of at least 0"],
    );
    rejects(
        &["--set", "tolerance.cell.sides=1", "summary"],
        &["`tolerance.cell.sides`: a whole number has no tolerance"],
    );
    rejects(
        &["--link", "#tolerance.feet.mu=5%25%20triangular", "summary"],
        &[
            "--link: design link: `tolerance.feet.mu`",
            "\"triangular\": not a distribution",
        ],
    );
    peri()
        .args(["--set", "tolerance.feet.mu=5% uniform", "summary"])
        .assert()
        .success();
}

/// Only `name` toleranced, by `tol`.
fn only(name: &str, tol: Tolerance) -> Tolerances {
    let mut t = Tolerances::exact();
    t.set(name, tol).unwrap();
    t
}

fn values(ps: &[Params], name: &str) -> Vec<f64> {
    ps.iter().map(|p| p.value_of(name).unwrap()).collect()
}

/// The sample standard deviation (through the standard error).
fn sd(v: &[f64]) -> f64 {
    mean_and_se(v).1 * (v.len() as f64).sqrt()
}

#[test]
fn samples_are_the_same_bits_for_the_same_seed_on_every_thread() {
    let p = Params::defaults();
    let a = samples(&p, &p.tolerance, 64, 7).unwrap();
    let b = std::thread::spawn(move || {
        let p = Params::defaults();
        samples(&p, &p.tolerance, 64, 7).unwrap()
    })
    .join()
    .unwrap();
    let bits = |ps: &[Params]| -> Vec<u64> {
        ps.iter()
            .flat_map(|q| PARAMS.iter().filter_map(move |s| s.get(q)))
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&samples(&p, &p.tolerance, 64, 8).unwrap()));
    // The first samples of a longer run are those of a shorter one.
    assert_eq!(
        bits(&a[..16]),
        bits(&samples(&p, &p.tolerance, 16, 7).unwrap())
    );
    // Pinned values: the same on every machine (software libm, IEEE arithmetic).
    let mu = values(&a[..3], "feet.mu");
    assert_eq!(mu, PINNED_MU, "{mu:?}");
    for q in &a {
        q.validate().unwrap();
        assert_eq!(q.tolerance, p.tolerance);
        assert_eq!(q.cell.sides, p.cell.sides);
        assert_eq!(q.drive.snap_order, p.drive.snap_order);
    }
    assert!(samples(&p, &p.tolerance, 0, 7).unwrap().is_empty());
    assert_eq!(
        samples(&p, &p.tolerance, MAX_SAMPLES + 1, 7)
            .unwrap_err()
            .to_string(),
        "`samples` = 65537 is out of range: allowed at most 65536 samples (the Sobol points of \
         one seed)"
    );
}

const PINNED_MU: [f64; 3] = [0.5046552327669042, 0.5483327753894474, 0.5249289274937996];

#[test]
fn every_design_of_a_sweep_gets_the_same_offsets() {
    let a = Params::defaults();
    let b = a.with_value("feet.mu", 0.8).unwrap();
    let (sa, sb) = (
        samples(&a, &a.tolerance, 256, 1).unwrap(),
        samples(&b, &a.tolerance, 256, 1).unwrap(),
    );
    for spec in PARAMS.iter().filter(|s| s.is_numeric()) {
        let name = spec.name();
        if name == "feet.mu" {
            // The changed parameter: the same relative offset (10 % of each value).
            for (qa, qb) in sa.iter().zip(&sb) {
                let (ra, rb) = (qa.feet.mu / a.feet.mu - 1.0, qb.feet.mu / b.feet.mu - 1.0);
                assert!((ra - rb).abs() < 1e-12, "{ra} {rb}");
            }
        } else {
            let (va, vb) = (values(&sa, &name), values(&sb, &name));
            assert_eq!(
                va.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                vb.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{name}"
            );
        }
    }
    // Which other parameters are toleranced does not change a parameter's offsets.
    let alone = samples(&a, &only("feet.mu", Tolerance::rel(0.1)), 256, 1).unwrap();
    assert_eq!(values(&alone, "feet.mu"), values(&sa, "feet.mu"));
}

#[test]
fn samples_follow_the_specified_distributions() {
    let p = Params::defaults();
    let n = 1024;
    // Normal, far from the range's ends: mean and σ as specified.
    for (name, tol, sigma) in [
        ("feet.mu", Tolerance::rel(0.1), 0.051),
        ("bellows.preload_mm", Tolerance::abs(2.0), 2.0),
        ("cell.radius_mm", Tolerance::abs(0.2), 0.2),
    ] {
        let v = values(&samples(&p, &only(name, tol), n, 3).unwrap(), name);
        let (mean, se) = mean_and_se(&v);
        let x0 = p.value_of(name).unwrap();
        assert!(
            (mean - x0).abs() < 0.005 * sigma,
            "{name}: mean {mean} of {x0}"
        );
        assert!(
            (sd(&v) / sigma - 1.0).abs() < 0.01,
            "{name}: σ {} of {sigma}",
            sd(&v)
        );
        assert!(
            (se / (sigma / (n as f64).sqrt()) - 1.0).abs() < 0.01,
            "{name}: se {se}"
        );
    }
    // Uniform: inside ± the spread, σ = spread/√3.
    let tol = Tolerance::abs(2.0).uniform();
    let v = values(
        &samples(&p, &only("bellows.preload_mm", tol), n, 3).unwrap(),
        "bellows.preload_mm",
    );
    assert!(v.iter().all(|y| (29.5..=33.5).contains(y)), "{v:?}");
    let (mean, _) = mean_and_se(&v);
    assert!((mean - 31.5).abs() < 0.005, "{mean}");
    assert!(
        (sd(&v) / (2.0 / 3f64.sqrt()) - 1.0).abs() < 0.01,
        "{}",
        sd(&v)
    );
    assert!(v.iter().any(|y| *y < 29.52) && v.iter().any(|y| *y > 33.48));
    // Truncated at the range's end: a friction of 0 (its lower bound) with σ = 0.1 is a half
    // normal, mean σ√(2/π), never below 0.
    let q = p.with_value("feet.mu", 0.0).unwrap();
    let v = values(
        &samples(&q, &only("feet.mu", Tolerance::abs(0.1)), n, 3).unwrap(),
        "feet.mu",
    );
    assert!(v.iter().all(|m| *m >= 0.0 && *m <= 2.0));
    let (mean, _) = mean_and_se(&v);
    let half = 0.1 * (2.0 / std::f64::consts::PI).sqrt();
    assert!((mean / half - 1.0).abs() < 0.01, "{mean} {half}");
    // Cut uniform: a bellows stiffness of 0.5 N/m ± 2 is uniform on [0, 2.5].
    let q = p.with_value("bellows.stiffness_n_per_m", 0.5).unwrap();
    let tol = Tolerance::abs(2.0).uniform();
    let v = values(
        &samples(&q, &only("bellows.stiffness_n_per_m", tol), n, 3).unwrap(),
        "bellows.stiffness_n_per_m",
    );
    assert!(v.iter().all(|k| (0.0..=2.5).contains(k)));
    assert!((mean_and_se(&v).0 - 1.25).abs() < 0.01);
    // Wide tolerances on every parameter, a design at its combined limits (preload at the free
    // length, towers touching, the tallest cell): every sample inside every range, valid.
    let mut wide = Tolerances::exact();
    for (spec, _) in Tolerances::defaults().iter() {
        wide.set(&spec.name(), Tolerance::rel(0.9)).unwrap();
    }
    let edge = Params::load(
        None,
        &[
            "bellows.preload_mm=130",
            "plate.spacing_mm=22",
            "cell.folded_height_mm=22",
        ]
        .map(String::from),
    )
    .unwrap();
    for design in [&p, &edge] {
        for q in samples(design, &wide, n, 11).unwrap() {
            q.validate().unwrap();
            for spec in PARAMS {
                if let (Some(v), Some((lo, hi))) = (spec.get(&q), spec.bounds(&q)) {
                    assert!(
                        v >= lo && v <= hi,
                        "{}: {v} outside [{lo}, {hi}]",
                        spec.name()
                    );
                }
            }
        }
    }
}

#[test]
fn mean_and_standard_error_of_a_known_case() {
    let (m, se) = mean_and_se(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(m, 2.5);
    // s² = 5/3, se = s/√4.
    assert!((se - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15, "{se}");
    assert_eq!(mean_and_se(&[5.0]), (5.0, f64::INFINITY));
    assert!(mean_and_se(&[]).0.is_nan());
    assert_eq!(mean_and_se(&[2.0, 2.0, 2.0]), (2.0, 0.0));
}

#[test]
fn a_relative_spread_never_reaches_100_percent() {
    for text in [
        "99.999999999999995%",
        "99.9999999999999999%",
        "99.99999999999999%",
    ] {
        if let Ok(p) = set(&[&format!("tolerance.feet.mu={text}")]) {
            let Some(Tolerance {
                spread: Spread::Rel(r),
                ..
            }) = p.tolerance.get("feet.mu")
            else {
                panic!("{text}: not relative");
            };
            assert!(r < 1.0, "{text}: {r}");
        }
    }
}

proptest::proptest! {
    #![proptest_config(crate::common::fixed(256))]
    #[test]
    fn every_tolerance_reads_back_from_its_text(
        fraction in 0.0f64..1.0,
        abs in 0.0f64..1e3,
        uniform: bool,
        row in 0usize..12,
    ) {
        let (spec, _) = Tolerances::defaults().iter().nth(row).unwrap();
        for mut tol in [Tolerance::rel(fraction), Tolerance::abs(abs)] {
            if uniform {
                tol = tol.uniform();
            }
            let text = tol.text(spec);
            proptest::prop_assert_eq!(Tolerance::parse(spec, &text), Ok(tol), "{}", text);
        }
    }
}
