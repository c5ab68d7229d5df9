//! `voxpack.shape(spec)`: one shape voxelised and measured as
//! `voxpack shape` does, from species keys (a dict, or inline TOML keys)
//! or a shape file (`.stl`, `.npy`, `.nhdr`, `.nrrd`).

use crate::errors::OrRaise;
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::Path;
use std::sync::Arc;
use voxpack::orient::Lattice;
use voxpack::scene::Species;
use voxpack::scene::keys::{read_voxels, resolve, shape_of};
use voxpack::shape::measure::measure;
use voxpack::shape::{ShapeSpec, stl};
use voxpack::{Error, VoxelMap};

/// The species keys `{ shape = ..., ... }` in `toml` (inline keys, or a
/// dict sent as JSON).
fn species_of(kind: &str, text: &str) -> voxpack::Result<Species> {
    let syntax = |message: String| Error::SceneSyntax {
        path: "<shape keys>".into(),
        message,
    };
    let table: toml::Table = match kind {
        "json" => {
            let value: serde_json::Value =
                serde_json::from_str(text).map_err(|e| syntax(e.to_string()))?;
            let text = toml::to_string(&value).map_err(|e| syntax(e.to_string()))?;
            toml::from_str(&text).map_err(|e| syntax(e.message().to_string()))?
        }
        _ => {
            let wrapped = format!("s = {{ {text} }}");
            let mut t: toml::Table = toml::from_str(&wrapped)
                .map_err(|e| syntax(voxpack::scene::toml_error_line(&wrapped, &e)))?;
            match t.remove("s") {
                Some(toml::Value::Table(s)) => s,
                _ => toml::Table::new(),
            }
        }
    };
    let mut s: Species = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| syntax(e.message().to_string()))?;
    if let Some(f) = &s.file {
        s.file = Some(resolve(f, Path::new("")));
    }
    Ok(s)
}

/// The shape of `spec`: `kind` is `path`, `toml` or `json`.
fn spec_of(kind: &str, spec: &str, scale: f64) -> voxpack::Result<(ShapeSpec, String)> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::value(
            "scale",
            format!("{scale}; a finite number > 0"),
        ));
    }
    if kind == "path" {
        let path = Path::new(spec);
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        return match ext.as_deref() {
            Some("stl") => Ok((
                ShapeSpec::Mesh {
                    mesh: Arc::new(stl::read(path)?),
                    scale,
                },
                spec.to_string(),
            )),
            Some("npy" | "nhdr" | "nrrd") => Ok((
                ShapeSpec::Voxels {
                    map: Arc::new(read_voxels(path, "spec")?),
                    scale,
                },
                spec.to_string(),
            )),
            _ => Err(Error::value(
                "spec",
                format!("{spec}: a shape file is .stl, .npy, .nhdr or .nrrd"),
            )),
        };
    }
    let s = species_of(kind, spec)?;
    Ok((shape_of(&s.keys(), "spec")?, s.shape.clone()))
}

/// The voxel map of `shape`, turned by `rotate` (whole degrees), refused
/// beyond the limits a dense map allows.
fn voxelise(shape: &ShapeSpec, name: &str, rotate: Option<[u32; 3]>) -> voxpack::Result<VoxelMap> {
    let limit = voxpack::limits::MAX_PARTICLE_EXTENT as f64;
    let e = shape.extent();
    if e.iter().any(|&v| !(v.is_finite() && v.ceil() <= limit)) || e.iter().product::<f64>() > 1e9 {
        return Err(Error::value(
            "spec",
            format!(
                "{name}: the shape is {:.0} x {:.0} x {:.0} voxels; at most {limit} a side and 1e9 in its bounding box",
                e[0], e[1], e[2]
            ),
        ));
    }
    let map = match rotate {
        None => shape.voxelise(),
        Some(a) => {
            if a.iter().any(|&v| v >= 360) {
                return Err(Error::value(
                    "rotate",
                    "three angles a, b, c in degrees below 360",
                ));
            }
            let lattice = Lattice::new(1).expect("1 divides 360");
            shape
                .voxelise_rotated(&lattice.matrix(lattice.index(a)))
                .map
        }
    };
    if map.count() == 0 {
        return Err(Error::value(
            "spec",
            format!("{name}: the shape holds no voxel centre; make it larger"),
        ));
    }
    Ok(map)
}

/// What a shape is besides its voxels: extent (x, y, z), measures as
/// JSON, name, kind of shape, one piece.
type Facts = ([u32; 3], String, String, String, bool);

/// Voxelises and measures one shape (see `voxpack.shape`).
#[pyfunction]
#[pyo3(signature = (kind, spec, scale, rotate))]
pub fn shape<'py>(
    py: Python<'py>,
    kind: &str,
    spec: &str,
    scale: f64,
    rotate: Option<[u32; 3]>,
) -> PyResult<(Bound<'py, PyByteArray>, Facts)> {
    let measured = py
        .detach(|| -> voxpack::Result<(Vec<u8>, Facts)> {
            let (shape, name) = spec_of(kind, spec, scale)?;
            let map = voxelise(&shape, &name, rotate)?;
            let m = measure(&map);
            let json =
                serde_json::to_string(&m).map_err(|e| Error::value("spec", e.to_string()))?;
            // Voxels as bytes, x fastest: a [z, y, x] array on the Python side.
            let bytes = map.voxels().iter().map(|&v| v as u8).collect();
            let kind = shape.kind().to_string();
            Ok((
                bytes,
                (map.extent(), json, name, kind, map.is_connected(false)),
            ))
        })
        .or_raise()?;
    let (bytes, facts) = measured;
    Ok((PyByteArray::new(py, &bytes), facts))
}
