//! From a species' scene keys to its shape: which keys each shape needs,
//! checked with errors that name the key (`species[i].diameter`), and the
//! shape files read, named relative to the scene file.

use super::species::{Keys, Species};
use crate::error::{Error, Result};
use crate::shape::{Part, ShapeSpec, VoxelMap, npy, nrrd, stl};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The shapes a scene can name.
pub const SHAPES: &str =
    "sphere, ellipsoid, cuboid, cylinder, superellipsoid, rhombohedron, union, stl, voxels";

/// The shape the keys describe; `prefix` names them in errors
/// (`species[0]`). Files are read here.
pub fn shape_of(k: &Keys<'_>, prefix: &str) -> Result<ShapeSpec> {
    let key = |name: &str| format!("{prefix}.{name}");
    let shape = k.shape;
    let positive = |name: &str, v: Option<f64>| -> Result<f64> {
        match v {
            None => Err(Error::value(
                key(name),
                format!("missing; a {shape} needs it"),
            )),
            Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::value(
                key(name),
                format!("{v}; a size must be a finite number of voxels > 0"),
            )),
            Some(v) => Ok(v),
        }
    };
    // Keys that do not belong to this shape are refused, so a typo in the
    // shape name is not silently a different particle.
    let given = [
        ("diameter", k.diameter.is_some()),
        ("size", k.size.is_some()),
        ("length", k.length.is_some()),
        ("exponents", k.exponents.is_some()),
        ("edge", k.edge.is_some()),
        ("angle", k.angle.is_some()),
        ("file", k.file.is_some()),
        ("scale", k.scale.is_some()),
        ("parts", k.parts.is_some()),
    ];
    let only = |allowed: &[&str]| -> Result<()> {
        match given.iter().find(|(n, g)| *g && !allowed.contains(n)) {
            Some((n, _)) => Err(Error::value(key(n), format!("does not apply to a {shape}"))),
            None => Ok(()),
        }
    };
    let size3 = || -> Result<[f64; 3]> {
        let v = k.size.ok_or_else(|| {
            Error::value(key("size"), format!("missing; a {shape} needs [x, y, z]"))
        })?;
        for c in v {
            positive("size", Some(c))?;
        }
        Ok(v)
    };
    match shape {
        "sphere" => {
            only(&["diameter"])?;
            Ok(ShapeSpec::Sphere {
                diameter: positive("diameter", k.diameter)?,
            })
        }
        "ellipsoid" | "cuboid" => {
            only(&["size"])?;
            let size = size3()?;
            Ok(if shape == "ellipsoid" {
                ShapeSpec::Ellipsoid { size }
            } else {
                ShapeSpec::Cuboid { size }
            })
        }
        "cylinder" => {
            only(&["diameter", "length"])?;
            Ok(ShapeSpec::Cylinder {
                diameter: positive("diameter", k.diameter)?,
                length: positive("length", k.length)?,
            })
        }
        "superellipsoid" => {
            only(&["size", "exponents"])?;
            let size = size3()?;
            let exponents = k.exponents.ok_or_else(|| {
                Error::value(key("exponents"), "missing; a superellipsoid needs [e1, e2]")
            })?;
            if let Some(e) = exponents.iter().find(|e| !(0.1..=4.0).contains(*e)) {
                return Err(Error::value(
                    key("exponents"),
                    format!(
                        "{e}; each exponent must be 0.1..=4 (0.1 blocky, 1 ellipsoid, 2 octahedron, 4 spiky)"
                    ),
                ));
            }
            Ok(ShapeSpec::Superellipsoid { size, exponents })
        }
        "rhombohedron" => {
            only(&["edge", "angle"])?;
            let edge = positive("edge", k.edge)?;
            let angle = k.angle.unwrap_or(101.9);
            if !(angle > 10.0 && angle < 120.0) {
                return Err(Error::value(
                    key("angle"),
                    format!("{angle} degrees; between 10 and 120 (calcite: 101.9)"),
                ));
            }
            Ok(ShapeSpec::Rhombohedron { edge, angle })
        }
        "union" => {
            only(&["parts"])?;
            let parts = k.parts.filter(|p| !p.is_empty()).ok_or_else(|| {
                Error::value(key("parts"), "missing; a union needs at least one part")
            })?;
            let mut out = Vec::new();
            for (j, p) in parts.iter().enumerate() {
                let prefix = format!("{prefix}.parts[{j}]");
                if matches!(p.shape.as_str(), "union" | "stl" | "voxels") {
                    return Err(Error::value(
                        format!("{prefix}.shape"),
                        format!("`{}`; a part must be an analytic shape", p.shape),
                    ));
                }
                if p.at.iter().any(|v| !v.is_finite()) {
                    return Err(Error::value(
                        format!("{prefix}.at"),
                        "a coordinate is not finite",
                    ));
                }
                out.push(Part {
                    shape: shape_of(&p.keys(), &prefix)?,
                    at: p.at,
                });
            }
            Ok(ShapeSpec::union(out))
        }
        "stl" => {
            only(&["file", "scale"])?;
            let file = k
                .file
                .ok_or_else(|| Error::value(key("file"), "missing; an stl shape needs its file"))?;
            let scale = positive("scale", k.scale)?;
            Ok(ShapeSpec::Mesh {
                mesh: Arc::new(stl::read(file)?),
                scale,
            })
        }
        "voxels" => {
            only(&["file", "scale"])?;
            let file = k.file.ok_or_else(|| {
                Error::value(key("file"), "missing; a voxels shape needs its file")
            })?;
            let scale = match k.scale {
                None => 1.0,
                s => positive("scale", s)?,
            };
            Ok(ShapeSpec::Voxels {
                map: Arc::new(read_voxels(file, &key("file"))?),
                scale,
            })
        }
        other => Err(Error::value(
            key("shape"),
            format!("unknown shape `{other}`; one of {SHAPES}"),
        )),
    }
}

/// The voxel map of a `.npy`, `.nhdr` or `.nrrd` file; `key` names the
/// scene key in the error for another extension.
pub fn read_voxels(file: &Path, key: &str) -> Result<VoxelMap> {
    match file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("npy") => npy::read(file),
        Some("nhdr" | "nrrd") => nrrd::read(file),
        _ => Err(Error::value(
            key,
            format!(
                "{}: a voxel map is read from .npy, .nhdr or .nrrd",
                file.display()
            ),
        )),
    }
}

/// `path` made absolute against the folder of the scene file, `base`.
pub fn resolve(path: &Path, base: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    };
    std::path::absolute(&joined).unwrap_or(joined)
}

/// What a species whose shape file is not one piece asks for: its
/// `pieces` key, checked; `species` is its index in the scene.
pub fn pieces_allowed(s: &Species, species: usize, from_file: bool) -> Result<bool> {
    let key = format!("species[{species}].pieces");
    let warn = match s.pieces.as_deref() {
        None | Some("error") => false,
        Some("warn") => true,
        Some(other) => {
            return Err(Error::value(
                key,
                format!("`{other}`; \"error\" or \"warn\""),
            ));
        }
    };
    if !from_file && s.pieces.is_some() {
        return Err(Error::value(
            key,
            "applies only to a shape read from a file",
        ));
    }
    Ok(warn)
}

/// The error or warning for a shape file whose voxels (of scene species
/// `species`, at `size`) are not one connected piece.
pub fn pieces_message(
    s: &Species,
    species: usize,
    size: Option<f64>,
    warn: bool,
) -> Result<String> {
    let file = s
        .file
        .as_deref()
        .unwrap_or(Path::new("?"))
        .display()
        .to_string();
    let size = size.map_or(String::new(), |d| format!(" at size {d:.2}"));
    let message = format!(
        "{file}: the voxels of species[{species}]{size} are not one connected piece; \
         a particle moves as one body, so its pieces would move together"
    );
    if warn {
        Ok(message)
    } else {
        Err(Error::value(
            format!("species[{species}].pieces"),
            format!("{message} (set pieces = \"warn\" to pack it anyway)"),
        ))
    }
}
