//! A figure's data as CSV, for re-plotting elsewhere: one row per point, bar, grid cell or mark;
//! the columns are `panel`, `series`, then every axis of the figure by its key with the unit in
//! the name (`extension_mm`, `force_n`, …), in order of first appearance. A row fills the
//! columns of its own panel's axes; a missing value (a vertical mark's y, a cell with no value)
//! is empty.

use super::{Figure, Item};

/// A panel's columns: x, y and, for a heat map, its value and outline flag.
type Columns = (usize, usize, Option<(usize, Option<usize>)>);

/// The header and rows of a figure's CSV.
pub fn table(fig: &Figure) -> (Vec<String>, Vec<Vec<String>>) {
    let mut columns: Vec<String> = vec!["panel".into(), "series".into()];
    let mut col = |key: &str| -> usize {
        match columns.iter().position(|c| c == key) {
            Some(i) => i,
            None => {
                columns.push(key.to_string());
                columns.len() - 1
            }
        }
    };
    // Column indices per panel: x, y and, for a heat map, its value (and outline flag).
    let layout: Vec<Columns> = fig
        .panels
        .iter()
        .map(|p| {
            let (x, y) = (col(&p.x.key), col(&p.y.key));
            let z = p.heatmap().map(|h| {
                let v = col(&h.value.key);
                let o = h.outlined.iter().any(|b| *b).then(|| col("outlined"));
                (v, o)
            });
            (x, y, z)
        })
        .collect();
    let width = columns.len();
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    let mut rows = Vec::new();
    for (p, &(xc, yc, zc)) in fig.panels.iter().zip(&layout) {
        let mut row = |series: &str, x: String, y: String, extra: &[(usize, String)]| {
            let mut r = vec![String::new(); width];
            r[0] = p.title.clone();
            r[1] = series.to_string();
            r[xc] = x;
            r[yc] = y;
            for (i, v) in extra {
                r[*i] = v.clone();
            }
            rows.push(r);
        };
        for s in &p.series {
            match &s.item {
                Item::Line { points, .. } | Item::Points { points, .. } => {
                    for q in points {
                        row(&s.name, num(q[0]), num(q[1]), &[]);
                    }
                }
                Item::HBars { bars } => {
                    for b in bars {
                        let cat = p
                            .categories
                            .get(b[1].round() as usize)
                            .cloned()
                            .unwrap_or_else(|| num(b[1]));
                        row(&s.name, num(b[0]), cat, &[]);
                    }
                }
                Item::Heatmap(h) => {
                    let (vc, oc) = zc.unwrap_or((xc, None));
                    for (iy, y) in h.y.iter().enumerate() {
                        for (ix, x) in h.x.iter().enumerate() {
                            let k = iy * h.x.len() + ix;
                            let mut extra = vec![(vc, num(h.values[k]))];
                            if let Some(oc) = oc {
                                extra.push((oc, h.outlined[k].to_string()));
                            }
                            row(&s.name, num(*x), num(*y), &extra);
                        }
                    }
                }
            }
        }
        for m in &p.marks {
            row(
                &format!("mark: {}", m.label),
                num(m.at[0]),
                num(m.at[1]),
                &[],
            );
        }
    }
    (columns, rows)
}

/// The CSV text of a figure.
pub fn to_string(fig: &Figure) -> String {
    let (header, rows) = table(fig);
    let mut w = ::csv::Writer::from_writer(Vec::new());
    // Writing to a Vec cannot fail; a record of the header's width is always accepted.
    let _ = w.write_record(&header);
    for r in &rows {
        let _ = w.write_record(r);
    }
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}
