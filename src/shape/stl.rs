//! STL triangle meshes, binary and ASCII, read (and written, for tests and
//! examples) without an outside crate: the format is an 80-byte header, a
//! `u32` triangle count and 50 bytes per triangle (normal, three corners as
//! little-endian `f32`, a `u16` attribute), or the text form
//! `solid … facet normal … outer loop vertex x y z ×3 endloop endfacet …
//! endsolid`. Normals are ignored: the inside test needs only the corners.

use super::mesh::{Mesh, bad_mesh};
use crate::error::{Error, Result};
use std::path::Path;

/// Reads the mesh of the STL file `path`.
pub fn read(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path)
}

/// The mesh of STL `bytes` read from `path` (named in errors).
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let triangles = triangles(bytes, path)?;
    Mesh::from_triangles(&triangles, path)
}

/// The triangles of STL `bytes`, in either form.
fn triangles(bytes: &[u8], path: &Path) -> Result<Vec<[[f64; 3]; 3]>> {
    let declared = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    // A binary file may also begin with "solid": its size decides.
    if let Some(n) = declared
        && 84 + 50 * n == bytes.len() as u64
    {
        return Ok(binary(bytes, n as usize));
    }
    let text = bytes.trim_ascii_start();
    if text.starts_with(b"solid") {
        let text = std::str::from_utf8(bytes).map_err(|_| {
            bad_mesh(
                path,
                "an ASCII STL (it starts with `solid`) that is not text",
            )
        })?;
        return ascii(text, path);
    }
    Err(bad_mesh(
        path,
        match declared {
            Some(n) => format!(
                "not an STL file: as binary STL its header counts {n} triangles, so it would be {} \
                 bytes long, but it is {} bytes (truncated?); as ASCII STL it would start with `solid`",
                84 + 50 * n,
                bytes.len()
            ),
            None => format!(
                "not an STL file: {} bytes is shorter than a binary STL header (84 bytes), \
                 and it does not start with `solid`",
                bytes.len()
            ),
        },
    ))
}

fn binary(bytes: &[u8], n: usize) -> Vec<[[f64; 3]; 3]> {
    let f = |at: usize| {
        f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as f64
    };
    (0..n)
        .map(|t| {
            let base = 84 + 50 * t + 12;
            std::array::from_fn(|c| std::array::from_fn(|a| f(base + 12 * c + 4 * a)))
        })
        .collect()
}

fn ascii(text: &str, path: &Path) -> Result<Vec<[[f64; 3]; 3]>> {
    let mut out = Vec::new();
    let mut corners: Vec<[f64; 3]> = Vec::new();
    let mut in_facet = false;
    for (line_no, line) in text.lines().enumerate() {
        let at = |what: String| bad_mesh(path, format!("line {}: {what}", line_no + 1));
        let mut words = line.split_whitespace();
        match words.next() {
            Some("facet") => {
                if in_facet {
                    return Err(at("`facet` inside a facet (missing `endfacet`)".into()));
                }
                in_facet = true;
                corners.clear();
            }
            Some("vertex") => {
                if !in_facet {
                    return Err(at("`vertex` outside a facet".into()));
                }
                let mut v = [0.0; 3];
                for c in &mut v {
                    let w = words
                        .next()
                        .ok_or_else(|| at("`vertex` needs three coordinates".into()))?;
                    *c = w
                        .parse()
                        .map_err(|_| at(format!("`{w}` is not a number")))?;
                }
                corners.push(v);
            }
            Some("endfacet") => {
                if corners.len() != 3 {
                    return Err(at(format!(
                        "a facet with {} vertices; STL facets are triangles",
                        corners.len()
                    )));
                }
                out.push([corners[0], corners[1], corners[2]]);
                in_facet = false;
            }
            Some("solid" | "outer" | "endloop" | "endsolid") | None => {}
            Some(other) => return Err(at(format!("unexpected `{other}`"))),
        }
    }
    if in_facet {
        return Err(bad_mesh(
            path,
            "the file ends inside a facet (missing `endfacet`)",
        ));
    }
    Ok(out)
}

/// Binary STL of `triangles` (normals written as zero).
pub fn to_binary(triangles: &[[[f64; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out[..18].copy_from_slice(b"voxpack binary STL");
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend_from_slice(&[0u8; 12]);
        for c in t {
            for v in c {
                out.extend_from_slice(&(*v as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    out
}

/// ASCII STL of `triangles` (normals written as zero).
pub fn to_ascii(triangles: &[[[f64; 3]; 3]]) -> String {
    let mut out = String::from("solid voxpack\n");
    for t in triangles {
        out.push_str("  facet normal 0 0 0\n    outer loop\n");
        for c in t {
            out.push_str(&format!("      vertex {} {} {}\n", c[0], c[1], c[2]));
        }
        out.push_str("    endloop\n  endfacet\n");
    }
    out.push_str("endsolid voxpack\n");
    out
}
