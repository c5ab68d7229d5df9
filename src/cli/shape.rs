//! `voxpack shape SPEC`: measure one shape before a long run and draw its
//! three projections. SPEC is a scene file (with `--species`), a shape file
//! (`.stl`, `.npy`, `.nhdr`, `.nrrd`, with `--scale`), or the keys of a
//! species inline, e.g. `'shape = "rhombohedron", edge = 12, angle = 101.9'`.

use anyhow::Context;
use std::path::{Path, PathBuf};
use voxpack::Setup;
use voxpack::orient::Lattice;
use voxpack::scene::Species;
use voxpack::scene::keys::{read_voxels, shape_of};
use voxpack::shape::measure::measure;
use voxpack::shape::{ShapeSpec, stl};

#[derive(clap::Args)]
pub struct ShapeArgs {
    /// A scene file, a shape file (.stl, .npy, .nhdr, .nrrd), or species
    /// keys inline: 'shape = "superellipsoid", size = [20, 20, 12], exponents = [0.4, 0.4]'.
    pub spec: String,
    /// The species of a scene file: its index or name.
    #[arg(long, default_value = "0")]
    pub species: String,
    /// The size (equivalent-sphere diameter, voxels) of a species with a
    /// size distribution; default: its median.
    #[arg(long)]
    pub size: Option<f64>,
    /// Voxels per mesh unit (.stl) or per file voxel (voxel files).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Turns the shape by the angles a, b, c in whole degrees
    /// (R = Rx(a)·Ry(b)·Rz(c)), as a particle would be.
    #[arg(long, value_delimiter = ',')]
    pub rotate: Option<Vec<u32>>,
    /// The picture of its projections (`none`: no picture). A symbolic
    /// link is followed; anything else that is not a regular file is
    /// refused.
    #[arg(long, default_value = "shape.png")]
    pub png: PathBuf,
    /// Also save the voxel map as .npy (or .nhdr with its .raw).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Print the measures as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

/// What `shape --json` prints.
#[derive(serde::Serialize)]
struct ShapeReport {
    name: String,
    shape: String,
    voxels: u64,
    nominal_volume: f64,
    voxels_over_nominal: f64,
    equivalent_diameter: f64,
    extent: [u32; 3],
    principal_lengths: [f64; 3],
    elongation: f64,
    flatness: f64,
    short_over_long: f64,
    surface_area: f64,
    sphericity: f64,
    one_piece: bool,
    /// The projections' picture; `null` under `--png none`.
    png: Option<String>,
    /// The saved voxel map, if any.
    saved: Option<String>,
    voxelise_seconds: f64,
    seconds: f64,
}

/// Wraps inline keys as a species table.
#[derive(serde::Deserialize)]
struct Inline {
    s: Species,
}

fn spec_of(args: &ShapeArgs) -> anyhow::Result<(ShapeSpec, String)> {
    let path = Path::new(&args.spec);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let scale = args.scale;
    if !(scale.is_finite() && scale > 0.0) {
        anyhow::bail!("option `--scale`: {scale}; a finite number > 0");
    }
    if let Some(size) = args.size
        && !(size.is_finite() && size > 0.0)
    {
        anyhow::bail!("option `--size`: {size}; a finite diameter > 0 voxels");
    }
    match ext.as_deref() {
        Some("toml") => {
            // The whole scene is checked first, as a run would.
            let setup = Setup::load(path)?;
            let scene = setup.scene();
            let j = match args.species.parse::<usize>() {
                Ok(j) => j,
                Err(_) => scene
                    .species
                    .iter()
                    .position(|s| s.name.as_deref() == Some(&args.species))
                    .with_context(|| {
                        format!("option `--species`: no species named `{}`", args.species)
                    })?,
            };
            let s = scene.species.get(j).with_context(|| {
                format!(
                    "option `--species`: {j}; the scene has {} species",
                    scene.species.len()
                )
            })?;
            let (shape, sizes) = voxpack::scene::classes::base(s, j)?;
            let name = s.name.clone().unwrap_or_else(|| format!("species[{j}]"));
            let shape = match (sizes, args.size) {
                (None, None) => shape,
                (None, Some(_)) => {
                    anyhow::bail!("option `--size`: species[{j}] has no size distribution")
                }
                (Some(z), size) => {
                    let d = match size {
                        Some(d) => d,
                        None => median(&z.distribution),
                    };
                    shape.scaled(d / shape.equivalent_diameter())
                }
            };
            Ok((shape, name))
        }
        Some("stl") => Ok((
            ShapeSpec::Mesh {
                mesh: std::sync::Arc::new(stl::read(path)?),
                scale,
            },
            args.spec.clone(),
        )),
        Some("npy" | "nhdr" | "nrrd") => Ok((
            ShapeSpec::Voxels {
                map: std::sync::Arc::new(read_voxels(path, "SPEC")?),
                scale,
            },
            args.spec.clone(),
        )),
        _ => {
            let text = format!("s = {{ {} }}", args.spec);
            let inline: Inline = toml::from_str(&text).map_err(|e| {
                let what = e
                    .message()
                    .lines()
                    .map(str::trim)
                    .collect::<Vec<_>>()
                    .join("; ");
                anyhow::anyhow!("SPEC is not a scene, a shape file or species keys: {what}")
            })?;
            let mut s = inline.s;
            if let Some(f) = &s.file {
                s.file = Some(voxpack::scene::keys::resolve(f, Path::new("")));
            }
            Ok((shape_of(&s.keys(), "SPEC")?, s.shape.clone()))
        }
    }
}

/// The number median of a distribution.
fn median(d: &voxpack::sizes::Distribution) -> f64 {
    match d {
        voxpack::sizes::Distribution::LogNormal { median, .. } => *median,
        voxpack::sizes::Distribution::Table { sizes, .. } => *sizes
            .iter()
            .find(|&&s| d.number_cdf(s) >= 0.5)
            .unwrap_or(&sizes[0]),
    }
}

pub fn shape(args: ShapeArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let (shape, name) = spec_of(&args)?;
    // A dense map of the bounding box is built: refuse one beyond reason.
    if let Err(m) = shape.check_map_size() {
        anyhow::bail!("{name}: {m}");
    }
    let map = match &args.rotate {
        None => shape.voxelise(),
        Some(a) => {
            let lattice = Lattice::new(1).expect("1 divides 360");
            if a.len() != 3 || a.iter().any(|&v| v >= 360) {
                anyhow::bail!("option `--rotate`: three angles a,b,c in degrees below 360");
            }
            shape
                .voxelise_rotated(&lattice.matrix(lattice.index([a[0], a[1], a[2]])))
                .map
        }
    };
    if map.count() == 0 {
        anyhow::bail!("{name}: the shape holds no voxel centre; make it larger");
    }
    let voxelised = started.elapsed().as_secs_f64();
    let m = measure(&map);
    // Printed at the end in one write, so a closed pipe (`| head`) is no error.
    let mut out = String::new();
    macro_rules! say {
        ($($t:tt)*) => {{
            use std::fmt::Write as _;
            let _ = writeln!(out, $($t)*);
        }};
    }
    say!("shape: {name} ({})", shape.kind());
    say!("voxels: {}", m.voxels);
    say!(
        "nominal volume: {:.1} voxels (voxels / nominal = {:.4})",
        shape.nominal_volume(),
        m.voxels as f64 / shape.nominal_volume()
    );
    say!(
        "equivalent-sphere diameter: {:.3} voxels (of the voxels)",
        m.equivalent_diameter
    );
    say!(
        "bounding box: {} x {} x {} voxels",
        m.extent[0],
        m.extent[1],
        m.extent[2]
    );
    let [l, i, s] = m.principal_lengths;
    say!("principal lengths: {l:.2}, {i:.2}, {s:.2} voxels");
    say!(
        "aspect ratios: intermediate/long {:.3}, short/intermediate {:.3}, short/long {:.3}",
        m.elongation,
        m.flatness,
        if l > 0.0 { s / l } else { 0.0 }
    );
    say!(
        "surface area: {:.1} voxel faces (Crofton estimate)",
        m.surface_area
    );
    say!("sphericity: {:.3}", m.sphericity);
    say!(
        "one piece: {}",
        if map.is_connected(false) { "yes" } else { "no" }
    );
    let title = format!(
        "{name}: {} voxels, d_eq {:.2}",
        m.voxels, m.equivalent_diameter
    );
    let png = args.png.as_os_str() != "none";
    if png {
        voxpack::output::projection::write_png(&map, &title, &args.png)?;
        say!("projections: {}", args.png.display());
    } else {
        say!("projections: none (--png none)");
    }
    if let Some(path) = &args.save {
        match path.extension().and_then(|e| e.to_str()) {
            Some("nhdr") => voxpack::shape::nrrd::write(&map, path)?,
            _ => voxpack::shape::npy::write(&map, path)?,
        }
        say!("voxel map: {}", path.display());
    }
    if args.json {
        return super::json::print(&ShapeReport {
            name,
            shape: shape.kind().to_string(),
            voxels: m.voxels,
            nominal_volume: shape.nominal_volume(),
            voxels_over_nominal: m.voxels as f64 / shape.nominal_volume(),
            equivalent_diameter: m.equivalent_diameter,
            extent: m.extent,
            principal_lengths: m.principal_lengths,
            elongation: m.elongation,
            flatness: m.flatness,
            short_over_long: if l > 0.0 { s / l } else { 0.0 },
            surface_area: m.surface_area,
            sphericity: m.sphericity,
            one_piece: map.is_connected(false),
            png: png.then(|| args.png.display().to_string()),
            saved: args.save.as_ref().map(|p| p.display().to_string()),
            voxelise_seconds: voxelised,
            seconds: started.elapsed().as_secs_f64(),
        });
    }
    say!(
        "time: {:.3} s to voxelise, {:.3} s in all",
        voxelised,
        started.elapsed().as_secs_f64()
    );
    say_part!("{out}");
    Ok(())
}
