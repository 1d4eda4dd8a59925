//! The crease pattern of both towers and their folded form as a FOLD 1.2 file (JSON).

use super::pattern::Pattern;
use serde_json::{Map, Value, json};

/// The FOLD document: frame 0 the flat crease pattern (mm), frame 1 (in `file_frames`) the
/// folded form as posed, inheriting the edges and faces. `description` is the frame title.
pub fn write(pattern: &Pattern, description: &str) -> String {
    let round = |v: f64| {
        // 1e-9 mm keeps every length exact to far below the tests' 1e-6 while dropping the
        // last-digit noise of the trigonometry.
        let r = (v * 1e9).round() / 1e9;
        if r == 0.0 { 0.0 } else { r }
    };
    let flat: Vec<Value> = pattern
        .vertices
        .iter()
        .map(|p| json!([round(p.x), round(p.y)]))
        .collect();
    let folded: Vec<Value> = pattern
        .folded
        .iter()
        .map(|p| {
            let p = p.unwrap_or_default();
            json!([round(p.x), round(p.y), round(p.z)])
        })
        .collect();
    let mut doc = Map::new();
    doc.insert("file_spec".into(), json!(1.2));
    doc.insert(
        "file_creator".into(),
        json!(format!("Peri Studio {}", env!("CARGO_PKG_VERSION"))),
    );
    doc.insert("file_classes".into(), json!(["singleModel"]));
    doc.insert("frame_title".into(), json!(description));
    doc.insert("frame_classes".into(), json!(["creasePattern"]));
    doc.insert("frame_unit".into(), json!("mm"));
    doc.insert("vertices_coords".into(), Value::Array(flat));
    doc.insert(
        "edges_vertices".into(),
        json!(pattern.edges.iter().map(|e| e.v).collect::<Vec<_>>()),
    );
    doc.insert(
        "edges_assignment".into(),
        json!(
            pattern
                .edges
                .iter()
                .map(|e| e.assignment.letter())
                .collect::<Vec<_>>()
        ),
    );
    doc.insert(
        "edges_foldAngle".into(),
        json!(
            pattern
                .edges
                .iter()
                .map(|e| round(e.fold_deg))
                .collect::<Vec<_>>()
        ),
    );
    doc.insert("faces_vertices".into(), json!(pattern.faces));
    doc.insert(
        "peri:edges_crease".into(),
        json!(
            pattern
                .edges
                .iter()
                .map(|e| e.role.name())
                .collect::<Vec<_>>()
        ),
    );
    doc.insert(
        "file_frames".into(),
        json!([{
            "frame_title": format!("folded: {description}"),
            "frame_classes": ["foldedForm"],
            "frame_parent": 0,
            "frame_inherit": true,
            "frame_unit": "mm",
            "vertices_coords": folded,
        }]),
    );
    layout(&Value::Object(doc), 0)
}

/// JSON with one key a line and one element of a long list a line (a vertex, an edge, a face),
/// each element written compactly: readable, and a fraction of the size of fully pretty JSON.
fn layout(v: &Value, depth: usize) -> String {
    let pad = "  ".repeat(depth + 1);
    let compact = |v: &Value| serde_json::to_string(v).unwrap_or_default();
    let mut s = String::new();
    match v {
        Value::Object(map) => {
            s.push_str("{\n");
            for (i, (k, v)) in map.iter().enumerate() {
                s.push_str(&format!(
                    "{pad}{}: {}",
                    compact(&Value::from(k.as_str())),
                    layout(v, depth + 1)
                ));
                s.push_str(if i + 1 < map.len() { ",\n" } else { "\n" });
            }
            s.push_str(&"  ".repeat(depth));
            s.push('}');
        }
        Value::Array(items) if items.iter().any(|x| x.is_array() || x.is_object()) => {
            s.push_str("[\n");
            for (i, x) in items.iter().enumerate() {
                let item = if x.is_object() {
                    layout(x, depth + 1)
                } else {
                    compact(x)
                };
                s.push_str(&format!("{pad}{item}"));
                s.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            s.push_str(&"  ".repeat(depth));
            s.push(']');
        }
        other => s.push_str(&compact(other)),
    }
    if depth == 0 {
        s.push('\n');
    }
    s
}
