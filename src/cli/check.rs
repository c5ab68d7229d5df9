//! `voxpack check SCENE`: validate and describe a scene without running it,
//! as lines or (`--json`) one JSON document.

use super::CheckArgs;
use super::common::with_flags;
use serde::Serialize;
use std::path::Path;
use voxpack::plan::{BackingChoice, Plan};
use voxpack::{Scene, Setup};

/// `voxpack run`'s default `--mmap-above-mib`, in bytes.
const MMAP_ABOVE: u64 = 1024 << 20;

/// What `check --json` prints.
#[derive(Serialize)]
struct CheckReport {
    scene: String,
    valid: bool,
    #[serde(rename = "box")]
    box_: BoxJson,
    particles: u64,
    /// Bytes of the particle table once every particle is in.
    particle_bytes: u64,
    /// One entry per size class.
    species: Vec<SpeciesJson>,
    solid_voxels: u64,
    max_steps: u64,
    /// What the scene's particles or this machine make doubtful.
    warnings: Vec<String>,
    /// The report `check` prints without `--json`, line by line.
    report: Vec<String>,
}

#[derive(Serialize)]
struct BoxJson {
    nx: u32,
    ny: u32,
    nz: u32,
    voxels: u64,
    bytes: u64,
    periodic_x: bool,
    periodic_y: bool,
}

#[derive(Serialize)]
struct SpeciesJson {
    name: String,
    shape: String,
    count: u32,
    voxels: u64,
    extent: [u32; 3],
    /// Lattice step in degrees of a turning class, and the orientations
    /// within its reach; `null` when it does not turn.
    turn_step_deg: Option<u32>,
    orientations: Option<u64>,
}

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let setup = Setup::new(Scene::load(&args.scene)?)?;
    let plan = Plan::new(&setup);
    let report = plan.report(&setup);
    // What `run` would refuse on this machine with its default options (a
    // folder in the current one): said, not refused, since the scene may
    // be meant for another machine.
    let out = Path::new(".");
    let backing = plan.backing(BackingChoice::Auto, MMAP_ABOVE, out);
    let refusal = plan.check_fits(&backing, out).err().map(|e| {
        format!(
            "`voxpack run` would refuse it here (default backing, output in the current folder): {}",
            with_flags(e)
        )
    });
    if args.json {
        let d = plan.dims;
        let mut warnings: Vec<String> = setup.warnings().iter().map(|w| w.to_string()).collect();
        warnings.extend(refusal);
        return super::json::print(&CheckReport {
            scene: args.scene.display().to_string(),
            valid: true,
            box_: BoxJson {
                nx: d.nx,
                ny: d.ny,
                nz: d.nz,
                voxels: d.voxels(),
                bytes: d.bytes(),
                periodic_x: d.periodic_x,
                periodic_y: d.periodic_y,
            },
            particles: plan.particles,
            particle_bytes: plan.table_bytes(),
            species: plan
                .species
                .iter()
                .map(|s| SpeciesJson {
                    name: s.name.clone(),
                    shape: s.shape.clone(),
                    count: s.count,
                    voxels: s.voxels,
                    extent: s.extent,
                    turn_step_deg: s.turning.map(|t| t.0),
                    orientations: s.turning.map(|t| t.1),
                })
                .collect(),
            solid_voxels: plan.solid_voxels(),
            max_steps: setup.scene().stop.max_steps,
            warnings,
            report: report.lines().map(str::to_string).collect(),
        });
    }
    say!("{}: valid", args.scene.display());
    say_part!("{report}");
    if let Some(r) = refusal {
        say!("warning    {r}");
    }
    Ok(())
}
