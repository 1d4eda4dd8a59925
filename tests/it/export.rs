//! `peri export`: the files read back — mesh counts and bounds against the scene, outward
//! normals, FOLD crease lengths and assignments against the cell and the 3D view, the SVG
//! pattern's line lengths and palettes — and its refusals.

use crate::common::{peri, rejects};
use glam::{DVec2, DVec3};
use peri::export::pattern::{self, Assignment, Role};
use peri::export::svg::strokes;
use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::scene::compose::{gait_scene, pose_scene};
use peri::scene::geometry::{Part, Side, Solid, cell_frames};
use peri::scene::{RobotShape, SceneData, SceneState, build};
use serde_json::Value;
use std::path::Path;

fn robot() -> Robot {
    Robot::new(&Params::defaults())
}

fn rest() -> RobotShape {
    gait_scene(&robot(), Gait::Forward, 0, false).unwrap().robot
}

/// Runs `peri export args…`, expecting success, and returns the file's bytes.
fn export(dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let mut all = vec!["export", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    peri().args(&all).assert().success().stdout("");
    std::fs::read(&out).unwrap()
}

const N: usize = 6;
const CELLS: usize = 2 * 6 * 2 * N;
const CUBOID: usize = 12;
const BELLOWS: usize = 48 * 24 * 2;

/// Triangles of each kind of the scene that are not the body: the plates' marker dots (opaque)
/// and the soft shadows under the two plates and four feet (translucent).
const MARKERS: usize = 4 * CUBOID;
const SHADOWS: usize = 6 * 10;

#[test]
fn the_mesh_is_the_scene_s_body() {
    // An asymmetric pose: both towers differ, the middle links and the front plate are turned.
    let state = gait_scene(&robot(), Gait::Left, 2, false).unwrap();
    let solid = Solid::of(&state.robot);
    let count = |f: fn(&Part) -> bool| solid.parts.iter().filter(|p| f(p)).count();
    assert_eq!(count(|p| matches!(p, Part::Cell { .. })), CELLS);
    assert_eq!(count(|p| matches!(p, Part::Plate { .. })), 2 * CUBOID);
    assert_eq!(count(|p| matches!(p, Part::Foot { .. })), 4 * CUBOID);
    assert_eq!(count(|p| matches!(p, Part::Bellows)), BELLOWS);
    let mut scene = SceneData::default();
    build(&state, &mut scene);
    assert_eq!(scene.opaque.len() / 3, CELLS + 6 * CUBOID + MARKERS);
    assert_eq!(scene.translucent.len() / 3, SHADOWS + BELLOWS);
    // The body's triangles are the scene's, vertex for vertex (f32 of the same f64 points).
    let body: Vec<[f32; 3]> = solid
        .triangles
        .iter()
        .zip(&solid.parts)
        .filter(|(_, p)| !matches!(p, Part::Bellows))
        .flat_map(|(t, _)| t.map(|i| solid.vertices[i as usize].as_vec3().to_array()))
        .collect();
    let drawn: Vec<[f32; 3]> = scene.opaque.iter().map(|v| v.position).collect();
    for p in &body {
        assert!(drawn.contains(p), "{p:?} is not drawn");
    }
    // Bounds: the scene's robot bounds are the body's plus the marker dots on the plates
    // (0.8 mm high); the bellows is outside both.
    let (lo, hi) = solid
        .triangles
        .iter()
        .zip(&solid.parts)
        .filter(|(_, p)| !matches!(p, Part::Bellows))
        .flat_map(|(t, _)| t.map(|i| solid.vertices[i as usize]))
        .fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
    let b = scene.robot_bounds.unwrap();
    let close = |a: f32, b: f64| (a as f64 - b).abs() < 1e-3;
    assert!(
        close(b.min.x, lo.x) && close(b.max.x, hi.x),
        "{b:?} vs {lo} {hi}"
    );
    assert!(
        close(b.min.y, lo.y) && close(b.max.y, hi.y),
        "{b:?} vs {lo} {hi}"
    );
    assert!(
        close(b.min.z, lo.z) && close(b.max.z, hi.z + 0.8),
        "{b:?} vs {lo} {hi}"
    );
}

/// Every triangle's right-hand normal points out of its part.
fn assert_outward(shape: &RobotShape, solid: &Solid) {
    let frames = [Side::Left, Side::Right].map(|s| cell_frames(shape, s));
    let mut volume = std::collections::HashMap::<Part, f64>::new();
    for (t, part) in solid.parts.iter().enumerate() {
        let [a, b, c] = solid.triangles[t].map(|i| solid.vertices[i as usize]);
        let centroid = (a + b + c) / 3.0;
        let n = solid.normal(t);
        match *part {
            Part::Cell { side, index } => {
                let f = frames[side as usize][index];
                let along = (centroid - f.base).dot(f.axis);
                let radial = centroid - (f.base + f.axis * along);
                assert!(n.dot(radial) > 0.0, "{part:?} triangle {t} faces inward");
            }
            Part::Bellows => {
                // A straight pose: the bellows' centre line is x = 0 at the axes' height.
                let z = peri::scene::geometry::axis_height(shape);
                let radial = DVec3::new(centroid.x, 0.0, centroid.z - z);
                assert!(n.dot(radial) > 0.0, "bellows triangle {t} faces inward");
            }
            _ => *volume.entry(*part).or_default() += a.dot(b.cross(c)) / 6.0,
        }
    }
    assert_eq!(volume.len(), 6, "two plates and four feet");
    for (part, v) in volume {
        assert!(v > 0.0, "{part:?}: signed volume {v}");
    }
}

#[test]
fn the_cells_of_a_straight_tower_share_their_polygons() {
    // At rest: 7 polygons of n corners per tower (each shared by the cells it joins), 8 corners
    // per box, 49 rings of 24 around the bellows.
    let solid = Solid::of(&rest());
    assert_eq!(solid.vertices.len(), 2 * 7 * N + 6 * 8 + 49 * 24);
    // Bent at the relief cuts (left gait): the two cells at a cut share one polygon too.
    let bent = gait_scene(&robot(), Gait::Left, 4, false).unwrap().robot;
    assert_eq!(Solid::of(&bent).vertices.len(), 2 * 7 * N + 6 * 8 + 49 * 24);
}

#[test]
fn every_triangle_faces_outward() {
    let state = gait_scene(&robot(), Gait::Forward, 3, false).unwrap();
    assert_outward(&state.robot, &Solid::of(&state.robot));
    assert_outward(&rest(), &Solid::of(&rest()));
}

/// (vertices, faces) of an OBJ file.
fn read_obj(text: &str) -> (Vec<DVec3>, Vec<[usize; 3]>, Vec<String>) {
    let (mut v, mut f, mut groups) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();
                assert_eq!(c.len(), 3, "{line}");
                v.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let c: Vec<usize> = it.map(|x| x.parse().unwrap()).collect();
                assert_eq!(c.len(), 3, "{line}");
                assert!(c.iter().all(|&i| (1..=v.len()).contains(&i)), "{line}");
                f.push([c[0] - 1, c[1] - 1, c[2] - 1]);
            }
            Some("g") => groups.push(it.collect::<Vec<_>>().join(" ")),
            _ => {}
        }
    }
    (v, f, groups)
}

#[test]
fn obj_and_stl_read_back_as_the_body() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--preset", "right", "--step", "3"];
    let shape = gait_scene(&robot(), Gait::Right, 3, false).unwrap().robot;
    let solid = Solid::of(&shape);
    let obj = String::from_utf8(export(dir.path(), "robot.obj", &args)).unwrap();
    let (v, f, groups) = read_obj(&obj);
    assert_eq!(v.len(), solid.vertices.len());
    assert_eq!(f.len(), solid.triangles.len());
    assert_eq!(f.len(), CELLS + 6 * CUBOID + BELLOWS);
    assert_eq!(groups.len(), 2 * 6 + 2 + 4 + 1, "{groups:?}");
    assert!(groups.contains(&"right_cell_6".to_string()), "{groups:?}");
    let bounds = |pts: &mut dyn Iterator<Item = DVec3>| {
        pts.fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        )
    };
    let (lo, hi) = bounds(&mut v.iter().copied());
    let (slo, shi) = solid.bounds();
    assert!((lo - slo).abs().max_element() < 1e-6 && (hi - shi).abs().max_element() < 1e-6);
    // Faces as written are the body's triangles, wound the same way.
    for (t, face) in f.iter().enumerate() {
        let n = (v[face[1]] - v[face[0]]).cross(v[face[2]] - v[face[0]]);
        assert!(n.normalize().dot(solid.normal(t)) > 0.999, "face {t}");
    }
    let stl = export(dir.path(), "robot.stl", &args);
    assert_eq!(
        stl.len(),
        84 + 50 * solid.triangles.len(),
        "binary STL size"
    );
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(&stl)).unwrap();
    assert_eq!(mesh.faces.len(), solid.triangles.len());
    for (t, face) in mesh.faces.iter().enumerate() {
        let p = face
            .vertices
            .map(|i| DVec3::from(mesh.vertices[i].0.map(f64::from)));
        let n = DVec3::from(face.normal.0.map(f64::from));
        assert!((n.length() - 1.0).abs() < 1e-5, "facet {t}: normal {n}");
        assert!(n.dot(solid.normal(t)) > 0.999, "facet {t}: normal {n}");
        let want = solid.triangles[t].map(|i| solid.vertices[i as usize]);
        for k in 0..3 {
            assert!(p[k].distance(want[k]) < 1e-4, "facet {t} corner {k}");
        }
    }
    let (lo, hi) = bounds(
        &mut mesh
            .vertices
            .iter()
            .map(|v| DVec3::from(v.0.map(f64::from))),
    );
    assert!((lo - slo).abs().max_element() < 1e-4 && (hi - shi).abs().max_element() < 1e-4);
}

/// The cell's lengths: short and long diagonals, polygon edge.
fn lengths() -> (f64, f64, f64) {
    let r = robot();
    let c = r.tower.cell();
    (c.a0_mm, c.b0_mm, c.edge_mm())
}

fn coords(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Checks a FOLD file's crease lengths in both frames against the cell at a stable state,
/// within `tol` mm in the folded frame, and returns the document.
fn check_fold(bytes: &[u8], folded_tol: f64) -> Value {
    let doc: Value = serde_json::from_slice(bytes).unwrap();
    assert_eq!(doc["file_spec"], 1.2);
    assert_eq!(doc["file_classes"], serde_json::json!(["singleModel"]));
    assert_eq!(doc["frame_classes"], serde_json::json!(["creasePattern"]));
    assert_eq!(doc["frame_unit"], "mm");
    for (k, _) in doc.as_object().unwrap() {
        let standard = ["file_", "frame_", "vertices_", "edges_", "faces_"];
        assert!(
            standard.iter().any(|p| k.starts_with(p)) || k.starts_with("peri:"),
            "custom key without a prefix: {k}"
        );
    }
    let flat = coords(&doc["vertices_coords"]);
    let frame = &doc["file_frames"][0];
    assert_eq!(frame["frame_classes"], serde_json::json!(["foldedForm"]));
    assert_eq!(frame["frame_parent"], 0);
    let folded = coords(&frame["vertices_coords"]);
    assert_eq!(folded.len(), flat.len());
    assert!(flat.iter().all(|p| p.len() == 2) && folded.iter().all(|p| p.len() == 3));
    let (a0, b0, c) = lengths();
    let edges = doc["edges_vertices"].as_array().unwrap();
    let assign = doc["edges_assignment"].as_array().unwrap();
    let angle = doc["edges_foldAngle"].as_array().unwrap();
    let role = doc["peri:edges_crease"].as_array().unwrap();
    assert!(edges.len() == assign.len() && edges.len() == angle.len());
    let mut counts = std::collections::HashMap::<(String, String), usize>::new();
    for (e, ((a, f), r)) in edges.iter().zip(assign.iter().zip(angle).zip(role)) {
        let [i, j] = [0, 1].map(|k| e[k].as_u64().unwrap() as usize);
        let want = match r.as_str().unwrap() {
            "short_diagonal" => a0,
            "long_diagonal" => b0,
            "row" => c,
            other => panic!("unexpected crease {other}"),
        };
        assert!((dist(&flat[i], &flat[j]) - want).abs() < 1e-6, "{r} flat");
        let d = dist(&folded[i], &folded[j]);
        assert!((d - want).abs() < folded_tol, "{r} folded: {d} vs {want}");
        let (a, f) = (a.as_str().unwrap(), f.as_f64().unwrap());
        match a {
            "M" => assert!(f < 0.0, "mountain {f}"),
            "V" => assert!(f > 0.0, "valley {f}"),
            "B" => assert_eq!(f, 0.0),
            other => panic!("assignment {other}"),
        }
        *counts
            .entry((r.as_str().unwrap().into(), a.into()))
            .or_default() += 1;
    }
    // The 3D view draws the short diagonals as mountains and the long ones as valleys: so do
    // the creases of both towers (6 cells, 6 sides; the seam's two short edges are borders).
    let get = |r: &str, a: &str| counts.get(&(r.into(), a.into())).copied().unwrap_or(0);
    assert_eq!(get("short_diagonal", "M"), 2 * 6 * (N - 1), "{counts:?}");
    assert_eq!(get("short_diagonal", "B"), 2 * 6 * 2, "{counts:?}");
    assert_eq!(get("long_diagonal", "V"), 2 * 6 * N, "{counts:?}");
    assert_eq!(get("row", "B"), 2 * 2 * N, "{counts:?}");
    assert_eq!(get("row", "M") + get("row", "V"), 2 * 5 * N, "{counts:?}");
    // Faces: counter-clockwise in the crease pattern, outward (away from the tower's axis,
    // the robot's long axis between the towers) in the folded form.
    for face in doc["faces_vertices"].as_array().unwrap() {
        let [i, j, k] = [0, 1, 2].map(|n| face[n].as_u64().unwrap() as usize);
        let (p, q, r) = (flat[i].clone(), flat[j].clone(), flat[k].clone());
        let area = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
        assert!(area > 0.0, "face {face} is clockwise");
    }
    doc
}

#[test]
fn fold_creases_have_the_cell_s_lengths_and_the_view_s_assignment() {
    let dir = tempfile::tempdir().unwrap();
    let doc = check_fold(&export(dir.path(), "rest.fold", &[]), 1e-9);
    let fold_at = |name: &str| {
        let edges = doc["edges_foldAngle"].as_array().unwrap();
        let roles = doc["peri:edges_crease"].as_array().unwrap();
        edges
            .iter()
            .zip(roles)
            .filter(|(_, r)| *r == name)
            .map(|(f, _)| f.as_f64().unwrap())
            .collect::<Vec<_>>()
    };
    // Identical cells at rest: every short diagonal folds by the same angle, and so does every
    // long one; the long diagonals fold more (they meet the flatter panels).
    let short = fold_at("short_diagonal");
    let long = fold_at("long_diagonal");
    let interior: Vec<f64> = short.into_iter().filter(|f| *f != 0.0).collect();
    assert!(
        interior.iter().all(|f| (f - interior[0]).abs() < 1e-6),
        "{interior:?}"
    );
    assert!(long.iter().all(|f| (f - long[0]).abs() < 1e-6), "{long:?}");
    assert!(interior[0] < 0.0 && long[0] > 0.0);
    // Every cell deployed (both servos at 6 Δθ = 300°) as the kinematic model poses it: the
    // other stable state, the same lengths. (The dynamic model leaves a cell where its drive
    // handed it over, not exactly at the stable state.)
    let r = robot();
    let deployed = pose_scene(&r, 300f64.to_radians(), 300f64.to_radians(), true)
        .unwrap()
        .ghost
        .unwrap();
    let f = peri::export::fold::write(&pattern::towers(&deployed, r.tower.cell()), "deployed");
    check_fold(f.as_bytes(), 1e-6);
    // A crease that the view colours as mountain is a short diagonal (and valley a long one).
    let state = SceneState {
        robot: rest(),
        ghost: None,
        trace_mm: Vec::new(),
    };
    let mut scene = SceneData::default();
    build(&state, &mut scene);
    let (a0, b0, _) = lengths();
    let mut seen = [0usize; 2];
    for pair in scene.lines.chunks(2) {
        let len = DVec3::from(pair[0].position.map(f64::from))
            .distance(DVec3::from(pair[1].position.map(f64::from)));
        if pair[0].color == peri::colors::MOUNTAIN {
            assert!((len - a0).abs() < 1e-3, "mountain of length {len}");
            seen[0] += 1;
        } else if pair[0].color == peri::colors::VALLEY {
            assert!((len - b0).abs() < 1e-3, "valley of length {len}");
            seen[1] += 1;
        }
    }
    assert_eq!(seen, [2 * 6 * N; 2]);
}

/// The `<line>`s of an SVG: (attributes) in document order, with the names of every element.
fn svg_elements(text: &str) -> (Vec<std::collections::HashMap<String, String>>, Vec<String>) {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let (mut lines, mut names) = (Vec::new(), Vec::new());
    loop {
        match reader.read_event().unwrap() {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (
                            String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                            String::from_utf8(a.value.to_vec()).unwrap(),
                        )
                    })
                    .collect();
                if name == "line" {
                    lines.push(attrs);
                } else if name == "svg" {
                    lines.insert(0, attrs);
                }
                names.push(name);
            }
            _ => {}
        }
    }
    (lines, names)
}

fn line_length(a: &std::collections::HashMap<String, String>) -> f64 {
    let g = |k: &str| a[k].parse::<f64>().unwrap();
    DVec2::new(g("x1"), g("y1")).distance(DVec2::new(g("x2"), g("y2")))
}

#[test]
fn the_pattern_svg_is_true_to_scale_in_origami_simulator_s_palette() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        String::from_utf8(export(dir.path(), "p.svg", &["--format", "pattern-svg"])).unwrap();
    let (mut lines, names) = svg_elements(&text);
    let svg = lines.remove(0);
    // Width and height in mm, one user unit a millimetre.
    let w = svg["width"].strip_suffix("mm").unwrap();
    let h = svg["height"].strip_suffix("mm").unwrap();
    assert_eq!(svg["viewBox"], format!("0 0 {w} {h}"));
    for banned in ["g", "symbol", "clipPath", "defs", "use"] {
        assert!(
            !names.iter().any(|n| n == banned),
            "<{banned}> in the pattern"
        );
    }
    let (a0, b0, c) = lengths();
    let mut by_stroke = std::collections::HashMap::<String, Vec<f64>>::new();
    for l in &lines {
        let stroke = l["stroke"].clone();
        assert!(strokes::ALL.contains(&stroke.as_str()), "stroke {stroke}");
        let opacity: f64 = l["stroke-opacity"].parse().unwrap();
        assert!(opacity > 0.0 && opacity <= 1.0, "{opacity}");
        by_stroke.entry(stroke).or_default().push(line_length(l));
    }
    let near = |v: &[f64], x: f64| v.iter().filter(|l| (*l - x).abs() < 1e-3).count();
    // One cell and two towers of six: a tab hinge (a short diagonal) per row, and 5 short and
    // 6 long diagonals between its panels.
    let rows = 1 + 6 + 6;
    let red = &by_stroke[strokes::MOUNTAIN];
    let blue = &by_stroke[strokes::VALLEY];
    assert_eq!(near(red, a0), rows * N, "mountains {red:?}");
    assert_eq!(near(blue, b0), rows * N, "valleys {blue:?}");
    // Row lines between cells (5 per tower, n each) fold one way or the other.
    assert_eq!(near(red, c) + near(blue, c), 2 * 5 * N);
    assert_eq!(red.len() + blue.len(), 2 * rows * N + 2 * 5 * N);
    // The outline: each row's first short diagonal (where the tab is glued), the bottom and
    // top row lines of each piece, and three lines around each tab.
    let black = &by_stroke[strokes::BORDER];
    assert_eq!(near(black, a0), rows, "{black:?}");
    assert_eq!(near(black, c), 3 * 2 * N, "{black:?}");
    assert_eq!(black.len(), rows + 3 * 2 * N + 3 * rows, "{black:?}");
}

#[test]
fn the_print_pattern_has_cut_and_score_layers_and_a_legend() {
    let dir = tempfile::tempdir().unwrap();
    export(dir.path(), "p.svg", &["--palette", "print"]);
    let texts = sheets(dir.path(), "p");
    let all = texts.concat();
    for needle in [
        "mountain fold: short diagonal a0 = 19.1026 mm",
        "valley fold: long diagonal b0 = 24.1709 mm",
        ">10 mm</text>",
        "right tower (mirror image)",
        // Rows of a tower say which cell they are and when it snaps (order 3, 4, 2, 5, 1, 6).
        ">cell 3, snaps 1st<",
        ">cell 6, snaps 6th<",
        ">cell 1, snaps 5th<",
    ] {
        assert!(all.contains(needle), "no {needle:?} in\n{all}");
    }
    let (a0, b0, c) = lengths();
    for text in &texts {
        for needle in [r#"<g id="cut""#, r#"<g id="score""#, r#"<g id="notes""#] {
            assert!(text.contains(needle), "no {needle:?} in\n{text}");
        }
        // Every sheet has the legend and the scale bar.
        assert!(text.contains("mountain fold: short diagonal") && text.contains(">10 mm</text>"));
        let cut =
            &text[text.find(r#"<g id="cut""#).unwrap()..text.find(r#"<g id="score""#).unwrap()];
        let score =
            &text[text.find(r#"<g id="score""#).unwrap()..text.find(r#"<g id="notes""#).unwrap()];
        assert!(!cut.contains("stroke-dasharray"), "cut lines are solid");
        let scores = score.matches("<line").count();
        assert!(scores > 0);
        assert_eq!(score.matches("stroke-dasharray").count(), scores);
        let (lines, _) = svg_elements(score);
        for l in &lines[..] {
            let len = line_length(l);
            assert!(
                [a0, b0, c].iter().any(|x| (len - x).abs() < 1e-3),
                "score line of length {len}"
            );
        }
    }
}

#[test]
fn the_pattern_s_strip_is_derived_from_the_diagonals() {
    // Another cell: the strip follows a0, b0 and c, whatever they are.
    let p = Params::defaults()
        .with_value("cell.sides", 8.0)
        .and_then(|p| p.with_value("cell.folded_twist_deg", 90.0))
        .unwrap();
    let r = Robot::new(&p);
    let cell = *r.tower.cell();
    let shape = pose_scene(&r, 0.0, 0.0, false).unwrap().robot;
    let sheet = pattern::sheet(&shape, &cell, &r.tower.order);
    for e in &sheet.edges {
        let want = match e.role {
            Role::Short | Role::TabHinge => cell.a0_mm,
            Role::Long => cell.b0_mm,
            Role::Row => cell.edge_mm(),
            Role::TabOutline => continue,
        };
        assert!((sheet.length(e) - want).abs() < 1e-9, "{e:?}");
        if e.assignment != Assignment::Border {
            let folded = sheet.folded[e.v[0]]
                .unwrap()
                .distance(sheet.folded[e.v[1]].unwrap());
            assert!((folded - want).abs() < 1e-9, "{e:?} folded {folded}");
        }
    }
    let short = sheet.edges.iter().filter(|e| e.role == Role::Short);
    assert!(
        short
            .clone()
            .all(|e| matches!(e.assignment, Assignment::Mountain | Assignment::Border))
    );
    assert!(short.clone().any(|e| e.assignment == Assignment::Mountain));
}

#[test]
fn bad_export_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let txt = at("robot.txt");
    rejects(
        &["export", "--out", &txt],
        &["--out", "robot.txt", ".svg, .fold, .obj or .stl"],
    );
    let stl = at("robot.stl");
    rejects(
        &["export", "--format", "obj", "--out", &stl],
        &["expected a file ending in .obj"],
    );
    rejects(
        &["export", "--format", "json", "--out", &stl],
        &["--format = json", "pattern-svg"],
    );
    rejects(
        &[
            "export",
            "--format",
            "stl",
            "--palette",
            "print",
            "--out",
            &stl,
        ],
        &["--palette", "pattern-svg"],
    );
    rejects(
        &["export", "--preset", "left", "--step", "5", "--out", &stl],
        &["--step = 5", "0..=4"],
    );
    rejects(
        &["export", "--phi-l", "9999", "--phi-r", "0", "--out", &stl],
        &["--phi-l"],
    );
    rejects(
        &["gait", "--preset", "left", "--format", "fold"],
        &["--format = fold", "only `peri export`"],
    );
    rejects(
        &["export", "--out", &at("no/such/dir/robot.obj")],
        &["cannot write there"],
    );
    rejects(
        &["export", "--set", "cell.sides=2", "--out", &stl],
        &["cell.sides"],
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file written"
    );
}

/// Each tower's cells in a mesh file: per tower (left, right) and cell (1 … 6), its triangles
/// as indices into the file's vertices (shared where the file shares them).
type TowerCells = [[Vec<[usize; 3]>; 6]; 2];

/// The towers' triangles of an OBJ file, by group.
fn obj_towers(text: &str) -> (Vec<DVec3>, TowerCells) {
    let mut cells: TowerCells = Default::default();
    let mut vertices = Vec::new();
    let mut current: Option<(usize, usize)> = None;
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();
                vertices.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("g") => {
                let name = it.next().unwrap();
                current = ["left", "right"].iter().enumerate().find_map(|(s, side)| {
                    let k = name.strip_prefix(&format!("{side}_cell_"))?;
                    Some((s, k.parse::<usize>().unwrap() - 1))
                });
            }
            Some("f") => {
                if let Some((s, k)) = current {
                    let c: Vec<usize> = it.map(|x| x.parse::<usize>().unwrap() - 1).collect();
                    cells[s][k].push([c[0], c[1], c[2]]);
                }
            }
            _ => {}
        }
    }
    (vertices, cells)
}

/// The towers' triangles of a binary STL file: its first 2 × 6 × 2n facets, cell by cell (the
/// order the body is written in), with the vertices `stl_io` shares between facets.
fn stl_towers(bytes: &[u8]) -> (Vec<DVec3>, TowerCells) {
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).unwrap();
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| DVec3::from(v.0.map(f64::from)))
        .collect();
    let mut cells: TowerCells = Default::default();
    for (t, face) in mesh.faces.iter().take(CELLS).enumerate() {
        let cell = t / (2 * N);
        cells[cell / 6][cell % 6].push(face.vertices);
    }
    (vertices, cells)
}

/// Vertices of `cell` that `other` does not use.
fn unshared(cell: &[[usize; 3]], other: &[[usize; 3]]) -> Vec<usize> {
    let theirs: std::collections::HashSet<usize> = other.iter().flatten().copied().collect();
    let mut mine: Vec<usize> = cell
        .iter()
        .flatten()
        .copied()
        .filter(|v| !theirs.contains(v))
        .collect();
    mine.sort_unstable();
    mine.dedup();
    mine
}

/// At each relief cut of each tower (cells 2|3 and 4|5): the top polygon of the cell below
/// (its vertices not shared with its link partner) and the bottom polygon of the cell above,
/// as (where, closest distance between their vertices, farthest any vertex of either is from
/// the other polygon), mm.
fn relief_cut_gaps(v: &[DVec3], cells: &TowerCells) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for (s, side) in ["left", "right"].iter().enumerate() {
        for below in [1, 3] {
            let c = &cells[s];
            let top = unshared(&c[below], &c[below - 1]);
            let bottom = unshared(&c[below + 1], &c[below + 2]);
            assert_eq!((top.len(), bottom.len()), (N, N), "{side} cut {below}");
            let nearest = |p: usize, ring: &[usize]| {
                ring.iter()
                    .map(|&q| v[p].distance(v[q]))
                    .fold(f64::INFINITY, f64::min)
            };
            let closest = top
                .iter()
                .map(|&p| nearest(p, &bottom))
                .fold(f64::INFINITY, f64::min);
            let farthest = top
                .iter()
                .map(|&p| nearest(p, &bottom))
                .chain(bottom.iter().map(|&p| nearest(p, &top)))
                .fold(0.0, f64::max);
            out.push((
                format!("{side} cells {}|{}", below + 1, below + 2),
                closest,
                farthest,
            ));
        }
    }
    out
}

/// Edges of a tower's cells that only one triangle uses.
fn open_edges(cells: &[Vec<[usize; 3]>; 6]) -> usize {
    let mut uses = std::collections::HashMap::<(usize, usize), usize>::new();
    for t in cells.iter().flatten() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    uses.values().filter(|&&n| n == 1).count()
}

#[test]
fn the_rings_at_the_relief_cuts_meet_in_obj_and_stl() {
    let dir = tempfile::tempdir().unwrap();
    let mut gaps = Vec::new();
    for (l, r) in [("100", "200"), ("50", "200")] {
        let args = ["--phi-l", l, "--phi-r", r];
        let obj = String::from_utf8(export(dir.path(), "robot.obj", &args)).unwrap();
        let stl = export(dir.path(), "robot.stl", &args);
        for (what, (v, cells)) in [("OBJ", obj_towers(&obj)), ("STL", stl_towers(&stl))] {
            // The links turn at the cuts, so the two cells meet on one shared polygon there.
            for (cut, closest, farthest) in relief_cut_gaps(&v, &cells) {
                if closest >= 1e-6 || farthest >= 1e-6 {
                    gaps.push(format!(
                        "{what} at ({l}°, {r}°), {cut}: closest vertices {closest:.4} mm \
                         apart, farthest {farthest:.4} mm from the other polygon"
                    ));
                }
            }
            // Each tower is one surface: open only at its two ends.
            for (s, tower) in cells.iter().enumerate() {
                let open = open_edges(tower);
                if open != 2 * N {
                    gaps.push(format!(
                        "{what} at ({l}°, {r}°), tower {s}: {open} open edges"
                    ));
                }
            }
        }
    }
    assert!(gaps.is_empty(), "{}", gaps.join("\n"));
}

#[test]
fn the_folded_form_is_the_mesh_s_towers() {
    // Bent at the relief cuts: every folded vertex of the FOLD file is a corner of the mesh.
    let dir = tempfile::tempdir().unwrap();
    let args = ["--phi-l", "100", "--phi-r", "200"];
    let doc: Value = serde_json::from_slice(&export(dir.path(), "robot.fold", &args)).unwrap();
    let (mesh, _, _) =
        read_obj(&String::from_utf8(export(dir.path(), "robot.obj", &args)).unwrap());
    let folded = coords(&doc["file_frames"][0]["vertices_coords"]);
    assert_eq!(folded.len(), 2 * 7 * (N + 1));
    for p in folded {
        let p = DVec3::new(p[0], p[1], p[2]);
        let d = mesh
            .iter()
            .map(|q| q.distance(p))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 2e-6, "folded vertex {p} is {d} mm from the mesh");
    }
}

/// The z range of the bellows and of the plates, and the lowest z of the feet, mm.
struct Heights {
    bellows: [f64; 2],
    plates: [f64; 2],
    feet: f64,
}

fn heights(solid: &Solid) -> Heights {
    let mut h = Heights {
        bellows: [f64::INFINITY, f64::NEG_INFINITY],
        plates: [f64::INFINITY, f64::NEG_INFINITY],
        feet: f64::INFINITY,
    };
    for (t, part) in solid.triangles.iter().zip(&solid.parts) {
        for p in t.map(|i| solid.vertices[i as usize]) {
            let range = match part {
                Part::Bellows => &mut h.bellows,
                Part::Plate { .. } => &mut h.plates,
                Part::Foot { .. } => {
                    h.feet = h.feet.min(p.z);
                    continue;
                }
                Part::Cell { .. } => continue,
            };
            range[0] = range[0].min(p.z);
            range[1] = range[1].max(p.z);
        }
    }
    h
}

#[test]
fn the_bellows_stands_within_the_plates_above_the_floor() {
    // The file as written: the bellows group's lowest vertex is above the feet's.
    let dir = tempfile::tempdir().unwrap();
    let args = ["--phi-l", "50", "--phi-r", "200"];
    let obj = String::from_utf8(export(dir.path(), "robot.obj", &args)).unwrap();
    let (v, _, _) = read_obj(&obj);
    let mut group = String::new();
    let (mut bellows, mut feet) = (f64::INFINITY, f64::INFINITY);
    for line in obj.lines() {
        if let Some(g) = line.strip_prefix("g ") {
            group = g.to_string();
        } else if let Some(f) = line.strip_prefix("f ") {
            for i in f.split_whitespace() {
                let z = v[i.parse::<usize>().unwrap() - 1].z;
                if group == "bellows" {
                    bellows = bellows.min(z);
                } else if group.contains("_foot_") {
                    feet = feet.min(z);
                }
            }
        }
    }
    assert_eq!(feet, 0.0, "the feet stand on the floor");
    assert!(
        bellows >= feet,
        "the bellows reaches down to z = {bellows} mm"
    );
    // Sized to the plates for every design, the smallest and the largest cells included.
    type Change = fn(&mut Params);
    let designs: [(&str, Change); 4] = [
        ("defaults", |_| {}),
        ("smallest cells", |p| {
            p.cell.radius_mm = 2.0;
            p.cell.folded_height_mm = 2.0;
            p.plate.spacing_mm = 4.0;
        }),
        ("largest cells", |p| {
            p.cell.radius_mm = 200.0;
            p.plate.spacing_mm = 1000.0;
        }),
        ("three sides", |p| {
            p.cell.sides = 3;
            p.cell.folded_twist_deg = 50.0;
        }),
    ];
    for (name, set) in designs {
        let mut p = Params::defaults();
        set(&mut p);
        p.validate().unwrap();
        let r = Robot::new(&p);
        for (pl, pr) in [(0.0, 0.0), (100.0, 200.0), (200.0, 50.0)] {
            let [l, rr] = [pl, pr].map(f64::to_radians);
            let shape = pose_scene(&r, l, rr, false).unwrap().robot;
            let h = heights(&Solid::of(&shape));
            assert!(
                h.feet == 0.0 && h.plates[0] > 0.0,
                "{name} at ({pl}°, {pr}°)"
            );
            assert!(
                h.bellows[0] >= h.plates[0] - 1e-9 && h.bellows[1] <= h.plates[1] + 1e-9,
                "{name} at ({pl}°, {pr}°): bellows over z = {:?} mm, plates {:?}",
                h.bellows,
                h.plates
            );
        }
    }
}

/// Every SVG file of a multi-sheet export: `FILE`, then `FILE-2.svg`, `FILE-3.svg`, … as far
/// as they exist.
fn sheets(dir: &Path, stem: &str) -> Vec<String> {
    let mut out = vec![std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap()];
    for k in 2.. {
        match std::fs::read_to_string(dir.join(format!("{stem}-{k}.svg"))) {
            Ok(t) => out.push(t),
            Err(_) => break,
        }
    }
    out
}

/// A sheet's size in mm and every point it places: the ends of its lines, the corners of its
/// rectangles and where its texts start, each with what it is and how far it reaches across
/// (a text: 0.6 em a character, generous for sans-serif letters).
struct SheetPoints {
    size: DVec2,
    points: Vec<(String, DVec2, f64)>,
    /// Lines in the cut and score layers.
    pattern_lines: usize,
}

fn sheet_points(text: &str) -> SheetPoints {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut size = DVec2::ZERO;
    let mut points = Vec::new();
    let mut layers: Vec<String> = Vec::new();
    let mut pattern_lines = 0;
    let mut in_text = None;
    let mut clip_depth = 0;
    loop {
        let event = reader.read_event().unwrap();
        let (e, empty) = match &event {
            Event::Eof => break,
            Event::Start(e) => (e.clone(), false),
            Event::Empty(e) => (e.clone(), true),
            Event::End(e) => {
                let name = e.name();
                if name.as_ref() == b"g" {
                    layers.pop();
                } else if name.as_ref() == b"clipPath" {
                    clip_depth -= 1;
                }
                continue;
            }
            Event::Text(t) => {
                if let Some((at, font)) = in_text.take() {
                    let text = t.decode().unwrap().to_string();
                    let width = 0.6 * font * text.chars().count() as f64;
                    points.push((text, at, width));
                }
                continue;
            }
            _ => continue,
        };
        let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
        let attrs: std::collections::HashMap<String, String> = e
            .attributes()
            .map(|a| {
                let a = a.unwrap();
                (
                    String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                    String::from_utf8(a.value.to_vec()).unwrap(),
                )
            })
            .collect();
        let g = |k: &str| attrs[k].trim_end_matches("mm").parse::<f64>().unwrap();
        match name.as_str() {
            "svg" => {
                size = DVec2::new(g("width"), g("height"));
                assert_eq!(
                    attrs["viewBox"],
                    format!("0 0 {} {}", g("width"), g("height"))
                );
            }
            "g" if !empty => layers.push(attrs.get("id").cloned().unwrap_or_default()),
            "clipPath" if !empty => clip_depth += 1,
            _ if clip_depth > 0 => {}
            "line" => {
                if layers.iter().any(|l| l == "cut" || l == "score") {
                    pattern_lines += 1;
                }
                points.push((name.clone(), DVec2::new(g("x1"), g("y1")), 0.0));
                points.push((name, DVec2::new(g("x2"), g("y2")), 0.0));
            }
            "rect" => {
                let (x, y) = (g("x"), g("y"));
                points.push((name.clone(), DVec2::new(x, y), 0.0));
                points.push((name, DVec2::new(x + g("width"), y + g("height")), 0.0));
            }
            "text" => in_text = Some((DVec2::new(g("x"), g("y")), g("font-size"))),
            _ => {}
        }
    }
    SheetPoints {
        size,
        points,
        pattern_lines,
    }
}

/// Checks that every sheet is the paper's size and places everything inside its 10 mm
/// margins (a text's estimated width included); returns the lines of the pattern drawn.
fn check_sheets(texts: &[String], paper: DVec2, what: &str) -> usize {
    let mut lines = 0;
    for (k, text) in texts.iter().enumerate() {
        let s = sheet_points(text);
        assert!(
            (s.size - paper).abs().max_element() < 1e-9,
            "{what}, sheet {}: {} × {} mm",
            k + 1,
            s.size.x,
            s.size.y
        );
        assert!(
            text.contains(&format!("sheet {} of {}", k + 1, texts.len())),
            "{what}, sheet {}",
            k + 1
        );
        for (name, p, width) in &s.points {
            assert!(
                p.x >= 10.0 - 1e-9
                    && p.x + width <= paper.x - 10.0 + 1e-9
                    && p.y >= 10.0 - 1e-9
                    && p.y <= paper.y - 10.0 + 1e-9,
                "{what}, sheet {}: {name:?} at {p} is outside the margins of {paper}",
                k + 1
            );
        }
        lines += s.pattern_lines;
    }
    lines
}

#[test]
fn the_print_pattern_is_laid_out_on_sheets_of_paper() {
    let dir = tempfile::tempdir().unwrap();
    let r = robot();
    let edges = pattern::sheet(&rest(), r.tower.cell(), &r.tower.order)
        .edges
        .len();
    for (paper, size, args) in [
        ("a4", DVec2::new(210.0, 297.0), vec!["--paper", "a4"]),
        (
            "letter",
            DVec2::new(215.9, 279.4),
            vec!["--paper", "letter"],
        ),
        ("the default (a4)", DVec2::new(210.0, 297.0), vec![]),
    ] {
        let stem = format!("p-{}", paper.len());
        let mut all = vec!["--palette", "print"];
        all.extend(&args);
        export(dir.path(), &format!("{stem}.svg"), &all);
        let texts = sheets(dir.path(), &stem);
        let sizes: Vec<_> = texts.iter().map(|t| sheet_points(t).size).collect();
        eprintln!("{paper}: {} sheets {sizes:?}", texts.len());
        // Every line of the pattern once: whole pieces to a sheet.
        assert_eq!(check_sheets(&texts, size, paper), edges, "{paper}");
        let joined = texts.concat();
        for title in [
            "one cell",
            "left tower",
            "right tower (mirror image)",
            ">10 mm</text>",
        ] {
            assert!(joined.contains(title), "{paper}: no {title:?}");
        }
    }
    // Cells too large for a sheet: their strips are split over several, each inside its
    // margins, every line drawn at least once.
    let big = ["--set", "cell.radius_mm=40", "--set", "plate.spacing_mm=80"];
    let mut all = vec!["--palette", "print", "--paper", "letter"];
    all.extend(big);
    export(dir.path(), "big.svg", &all);
    let texts = sheets(dir.path(), "big");
    assert!(texts.len() > 3, "{} sheets", texts.len());
    let p = Params::defaults()
        .with_value("plate.spacing_mm", 80.0)
        .and_then(|p| p.with_value("cell.radius_mm", 40.0))
        .unwrap();
    let rb = Robot::new(&p);
    let shape = pose_scene(&rb, 0.0, 0.0, false).unwrap().robot;
    let edges = pattern::sheet(&shape, rb.tower.cell(), &rb.tower.order)
        .edges
        .len();
    assert!(check_sheets(&texts, DVec2::new(215.9, 279.4), "R = 40 mm") >= edges);
}

#[test]
fn bad_paper_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("p.svg");
    let svg = svg.to_str().unwrap();
    rejects(
        &[
            "export",
            "--palette",
            "print",
            "--paper",
            "a3",
            "--out",
            svg,
        ],
        &["--paper", "a3", "a4", "letter"],
    );
    rejects(
        &["export", "--paper", "a4", "--out", svg],
        &["--paper", "--palette print"],
    );
    let stl = dir.path().join("r.stl");
    rejects(
        &[
            "export",
            "--paper",
            "letter",
            "--out",
            stl.to_str().unwrap(),
        ],
        &["--paper", "--palette print"],
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn the_palette_help_names_what_the_simulator_ignores() {
    let dir = tempfile::tempdir().unwrap();
    let text = String::from_utf8(export(dir.path(), "p.svg", &[])).unwrap();
    let (_, names) = svg_elements(&text);
    let help = peri().args(["export", "--help"]).assert().success();
    let help = String::from_utf8(help.get_output().stdout.clone()).unwrap();
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    // Every element besides the lines (and the document and its title) is named as one that
    // Origami Simulator's importer passes over.
    let mut others: Vec<&String> = names
        .iter()
        .filter(|n| !["svg", "title", "line"].contains(&n.as_str()))
        .collect();
    others.dedup();
    assert!(!others.is_empty());
    for name in others {
        assert!(
            help.contains(&format!("<{name}>")),
            "--help does not name <{name}>:\n{help}"
        );
    }
    assert!(help.contains("importer ignores"), "{help}");
    assert!(!help.contains("no groups or text"), "{help}");
}

/// The closest two distinct line ends of an SVG as written, user units, and the two points.
fn closest_ends(text: &str) -> (f64, DVec2, DVec2) {
    let (mut lines, _) = svg_elements(text);
    lines.remove(0);
    let g = |a: &std::collections::HashMap<String, String>, k: &str| a[k].parse::<f64>().unwrap();
    let mut pts: Vec<DVec2> = lines
        .iter()
        .flat_map(|l| {
            [
                DVec2::new(g(l, "x1"), g(l, "y1")),
                DVec2::new(g(l, "x2"), g(l, "y2")),
            ]
        })
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    let mut best = (f64::INFINITY, DVec2::ZERO, DVec2::ZERO);
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            let d = p.distance(*q);
            if d > 0.0 && d < best.0 {
                best = (d, *p, *q);
            }
        }
    }
    best
}

#[test]
fn vertices_closer_than_the_simulator_merges_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, args: &[&str]| {
        let out = dir.path().join(name);
        let mut all = vec!["export", "--out", out.to_str().unwrap()];
        all.extend_from_slice(args);
        let a = peri().args(&all).assert().success().stdout("");
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        (std::fs::read_to_string(&out).unwrap(), err)
    };
    // Small cells: the glue tabs' corners come within 3 units of each other.
    let small = [
        "--set",
        "cell.radius_mm=4",
        "--set",
        "cell.folded_height_mm=4",
    ];
    let (text, err) = run("small.svg", &small);
    let (d, p, q) = closest_ends(&text);
    assert!(d < 3.0, "{d}");
    assert!(err.contains("warning"), "{err}");
    assert!(
        err.contains(&format!("{d:.3}")),
        "no distance {d:.3} in {err}"
    );
    let point = |v: DVec2| format!("({}, {})", v.x, v.y);
    assert!(
        err.contains(&point(p)) || err.contains(&point(q)),
        "neither {} nor {} in {err}",
        point(p),
        point(q)
    );
    assert!(err.contains("3 units"), "{err}");
    // The defaults are clear of it; so is the print palette, which no simulator imports.
    let (text, err) = run("default.svg", &[]);
    assert!(closest_ends(&text).0 >= 3.0);
    assert!(!err.contains("warning"), "{err}");
    let mut print = vec!["--palette", "print"];
    print.extend(small);
    let (_, err) = run("print.svg", &print);
    assert!(!err.contains("warning"), "{err}");
}
