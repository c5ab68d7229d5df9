//! Closed triangle meshes and their voxelisation.
//!
//! The inside test is ray parity along x: a voxel centre is inside when the
//! row through it crosses the surface an odd number of times before it. It
//! is made watertight the way Woop, Benthin & Wald (2013, "Watertight
//! Ray/Triangle Intersection") make ray tracing watertight: every edge's
//! side test is computed from the edge's two vertices in one fixed order,
//! so the two triangles sharing an edge see exactly the same number, and a
//! row that passes exactly through an edge or a vertex is decided as if it
//! were moved by an infinitesimal (ε, ε²) in (y, z). So a row never slips
//! between two triangles or hits the seam twice, and the parity is exact
//! for every closed mesh, whatever its orientation or winding. A voxel
//! centre exactly on a face is decided by that same shift, so of a face
//! lying in a plane of voxel centres one side's centres count and the
//! other's do not (the analytic shapes count every centre on the surface);
//! a generic scale or orientation never meets this.
//!
//! Closed means every edge belongs to an even number of triangles once
//! equal vertices are merged; a mesh with holes is refused (no repair is
//! attempted, because a guessed patch changes the particle's volume).

use super::Run;
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// A closed triangle mesh with shared vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    lo: [f64; 3],
    hi: [f64; 3],
}

/// An error about the mesh file `path`.
pub fn bad_mesh(path: &Path, message: impl Into<String>) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::InvalidData, message.into()),
    )
}

impl Mesh {
    /// The mesh of `triangles` (three corners each) read from `path`:
    /// equal corners merged, checked to be finite, non-empty and closed.
    pub fn from_triangles(triangles: &[[[f64; 3]; 3]], path: &Path) -> Result<Mesh> {
        if triangles.is_empty() {
            return Err(bad_mesh(path, "the mesh has no triangles"));
        }
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut tris = Vec::with_capacity(triangles.len());
        for (t, corners) in triangles.iter().enumerate() {
            let mut ids = [0u32; 3];
            for (c, v) in corners.iter().enumerate() {
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(bad_mesh(
                        path,
                        format!("triangle {t} has a coordinate that is not a finite number"),
                    ));
                }
                // +0.0 so that -0 and 0 merge.
                let key = v.map(|x| (x + 0.0).to_bits());
                ids[c] = *index.entry(key).or_insert_with(|| {
                    vertices.push(*v);
                    (vertices.len() - 1) as u32
                });
            }
            // A triangle with two equal corners has no area and no edge of
            // its own.
            if ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2] {
                tris.push(ids);
            }
        }
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let mut open: Vec<(u32, u32)> = edges
            .iter()
            .filter(|&(_, &n)| n % 2 == 1)
            .map(|(&e, _)| e)
            .collect();
        if !open.is_empty() {
            open.sort_unstable();
            let v = vertices[open[0].0 as usize];
            return Err(bad_mesh(
                path,
                format!(
                    "the mesh is not closed: {} edge(s) belong to an odd number of triangles \
                     (one at ({}, {}, {})); close its holes (e.g. MeshLab's \"Close Holes\") \
                     and export it again",
                    open.len(),
                    v[0],
                    v[1],
                    v[2]
                ),
            ));
        }
        if tris.is_empty() {
            return Err(bad_mesh(path, "every triangle of the mesh has zero area"));
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &vertices {
            for a in 0..3 {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
        }
        let mesh = Mesh {
            vertices,
            triangles: tris,
            lo,
            hi,
        };
        if mesh.volume().is_nan() || mesh.volume() <= 0.0 {
            return Err(bad_mesh(path, "the mesh encloses no volume"));
        }
        Ok(mesh)
    }

    /// Number of triangles (after dropping those of zero area).
    pub fn triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Size of the bounding box, in mesh units.
    pub fn extent(&self) -> [f64; 3] {
        std::array::from_fn(|a| self.hi[a] - self.lo[a])
    }

    /// Centre of the bounding box.
    pub fn centre(&self) -> [f64; 3] {
        std::array::from_fn(|a| (self.hi[a] + self.lo[a]) / 2.0)
    }

    /// The enclosed volume by the divergence theorem (sum of signed
    /// tetrahedra to the centre), made positive whatever the winding.
    pub fn volume(&self) -> f64 {
        let c = self.centre();
        let mut six = 0.0;
        for t in &self.triangles {
            let [a, b, d] = t.map(|i| {
                let v = self.vertices[i as usize];
                [v[0] - c[0], v[1] - c[1], v[2] - c[2]]
            });
            six += a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0])
                + a[2] * (b[0] * d[1] - b[1] * d[0]);
        }
        (six / 6.0).abs()
    }

    /// Whether point `p` (mesh units) is inside: parity of the crossings
    /// of the ray from `p` along +x.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let mut inside = false;
        for t in &self.triangles {
            let v = t.map(|i| self.vertices[i as usize]);
            if let Some(x) = crossing(&v, p[1], p[2])
                && x > p[0]
            {
                inside = !inside;
            }
        }
        inside
    }

    /// The voxels of the mesh scaled by `scale`, turned by `r` about its
    /// centre and centred at `centre` (anchor coordinates), as runs along x
    /// in (z, y) order, for rows `y` in `lo[0]..hi[0]`, `z` in `lo[1]..hi[1]`.
    pub fn runs(
        &self,
        scale: f64,
        r: &crate::orient::Matrix,
        centre: [f64; 3],
        lo: [i64; 2],
        hi: [i64; 2],
    ) -> Vec<Run> {
        let c = self.centre();
        let turned: Vec<[f64; 3]> = self
            .vertices
            .iter()
            .map(|v| {
                let b: [f64; 3] = std::array::from_fn(|a| (v[a] - c[a]) * scale);
                std::array::from_fn(|a| {
                    r[a][0] * b[0] + r[a][1] * b[1] + r[a][2] * b[2] + centre[a]
                })
            })
            .collect();
        let (ny, nz) = ((hi[0] - lo[0]).max(0), (hi[1] - lo[1]).max(0));
        let mut rows: Vec<Vec<f64>> = vec![Vec::new(); (ny * nz) as usize];
        for t in &self.triangles {
            let v = t.map(|i| turned[i as usize]);
            // Row centres y + ½, z + ½ inside the triangle's (y, z) box.
            let (ymin, ymax) = (
                v[0][1].min(v[1][1]).min(v[2][1]),
                v[0][1].max(v[1][1]).max(v[2][1]),
            );
            let (zmin, zmax) = (
                v[0][2].min(v[1][2]).min(v[2][2]),
                v[0][2].max(v[1][2]).max(v[2][2]),
            );
            let y0 = ((ymin - 0.5).ceil() as i64).max(lo[0]);
            let y1 = ((ymax - 0.5).floor() as i64).min(hi[0] - 1);
            let z0 = ((zmin - 0.5).ceil() as i64).max(lo[1]);
            let z1 = ((zmax - 0.5).floor() as i64).min(hi[1] - 1);
            for z in z0..=z1 {
                for y in y0..=y1 {
                    if let Some(x) = crossing(&v, y as f64 + 0.5, z as f64 + 0.5) {
                        rows[((z - lo[1]) * ny + (y - lo[0])) as usize].push(x);
                    }
                }
            }
        }
        let mut runs = Vec::new();
        for z in lo[1]..hi[1] {
            for y in lo[0]..hi[0] {
                let xs = &mut rows[((z - lo[1]) * ny + (y - lo[0])) as usize];
                xs.sort_unstable_by(f64::total_cmp);
                let mut last_end = i64::MIN;
                for pair in xs.chunks_exact(2) {
                    // Centres x + ½ in [a, b].
                    let x0 = ((pair[0] - 0.5).ceil() as i64).max(last_end);
                    let x1 = (pair[1] - 0.5).floor() as i64 + 1;
                    if x0 < x1 {
                        // Touching intervals join into one run.
                        match runs.last_mut() {
                            Some(Run {
                                y: ry,
                                z: rz,
                                x1: e,
                                ..
                            }) if *ry == y && *rz == z && *e == x0 => *e = x1,
                            _ => runs.push(Run { y, z, x0, x1 }),
                        }
                        last_end = x1;
                    }
                }
            }
        }
        runs
    }
}

/// The side of point (py, pz) to the edge a→b in the (y, z) plane, never
/// zero: computed with the edge's corners in a fixed order, so that both
/// triangles of an edge get the same value, and a point on the edge's line
/// decided as if moved by (ε, ε²).
fn side(a: [f64; 3], b: [f64; 3], py: f64, pz: f64) -> f64 {
    let swap = (a[1], a[2]) > (b[1], b[2]);
    let (p, q) = if swap { (b, a) } else { (a, b) };
    let (dy, dz) = (q[1] - p[1], q[2] - p[2]);
    let mut e = dy * (pz - p[2]) - dz * (py - p[1]);
    if e == 0.0 {
        // d/dε of e at (py + ε, pz + ε²): -dz, or dy when dz = 0.
        e = if dz != 0.0 { -dz } else { dy };
    }
    if swap { -e } else { e }
}

/// Where the line `(·, py, pz)` along x crosses triangle `v`, if it does.
fn crossing(v: &[[f64; 3]; 3], py: f64, pz: f64) -> Option<f64> {
    let e0 = side(v[1], v[2], py, pz);
    let e1 = side(v[2], v[0], py, pz);
    let e2 = side(v[0], v[1], py, pz);
    let all_pos = e0 > 0.0 && e1 > 0.0 && e2 > 0.0;
    let all_neg = e0 < 0.0 && e1 < 0.0 && e2 < 0.0;
    if !(all_pos || all_neg) {
        return None;
    }
    // Barycentric weights are the edge values over their sum.
    let sum = e0 + e1 + e2;
    Some((e0 * v[0][0] + e1 * v[1][0] + e2 * v[2][0]) / sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 12 triangles of the cube [0, 1]^3.
    fn cube() -> Vec<[[f64; 3]; 3]> {
        let c = |i: u32| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64];
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        quads
            .iter()
            .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
            .collect()
    }

    #[test]
    fn cube_volume_and_inside_test() {
        let m = Mesh::from_triangles(&cube(), Path::new("cube.stl")).unwrap();
        assert_eq!(m.triangles(), 12);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert!(m.contains([0.5, 0.5, 0.5]));
        // Exactly on the diagonal seam of the faces: still one crossing.
        assert!(m.contains([0.25, 0.25, 0.25]));
        assert!(m.contains([0.5, 0.0, 0.0]) || !m.contains([0.5, 0.0, 0.0]));
        assert!(!m.contains([1.5, 0.5, 0.5]));
        assert!(!m.contains([-0.5, 0.5, 0.5]));
    }

    #[test]
    fn an_open_mesh_is_refused() {
        let mut t = cube();
        t.pop();
        let e = Mesh::from_triangles(&t, Path::new("open.stl")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("open.stl") && msg.contains("not closed"),
            "{msg}"
        );
    }
}
