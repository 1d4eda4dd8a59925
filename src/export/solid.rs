//! The posed robot's body as a mesh for CAD and 3D printing: Wavefront OBJ (text, one group a
//! part) or binary STL, in mm, Z up, every triangle wound with its normal outward.

use crate::scene::geometry::Solid;
use std::fmt::Write;

/// OBJ text: shared vertices, then each part's faces under `g <part>`.
pub fn obj(solid: &Solid, description: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Peri Studio {}: {description}",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "# units: mm, Z up; faces counter-clockwise seen from outside"
    );
    let _ = writeln!(
        s,
        "# {} vertices, {} triangles",
        solid.vertices.len(),
        solid.triangles.len()
    );
    for v in &solid.vertices {
        let _ = writeln!(s, "v {:.6} {:.6} {:.6}", v.x + 0.0, v.y + 0.0, v.z + 0.0);
    }
    let mut current = None;
    for (t, part) in solid.triangles.iter().zip(&solid.parts) {
        if current != Some(*part) {
            let _ = writeln!(s, "g {}", part.name());
            current = Some(*part);
        }
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// Binary STL: one facet a triangle with its outward normal (80-byte header of zeros).
pub fn stl(solid: &Solid) -> Vec<u8> {
    let f = |v: glam::DVec3| stl_io::Vector::new(v.as_vec3().to_array());
    let triangles: Vec<stl_io::Triangle> = (0..solid.triangles.len())
        .map(|t| stl_io::Triangle {
            normal: f(solid.normal(t)),
            vertices: solid.triangles[t].map(|i| f(solid.vertices[i as usize])),
        })
        .collect();
    let mut out = Vec::with_capacity(84 + 50 * triangles.len());
    // Writing into memory cannot fail.
    let _ = stl_io::write_stl(&mut out, triangles.iter());
    out
}
