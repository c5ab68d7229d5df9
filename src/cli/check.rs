//! `voxpack check SCENE`: validate and describe a scene without running it.

use super::CheckArgs;
use super::common::with_flags;
use std::path::Path;
use voxpack::plan::{BackingChoice, Plan};
use voxpack::{Scene, Setup};

/// `voxpack run`'s default `--mmap-above-mib`, in bytes.
const MMAP_ABOVE: u64 = 1024 << 20;

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let setup = Setup::new(Scene::load(&args.scene)?)?;
    let plan = Plan::new(&setup);
    say!("{}: valid", args.scene.display());
    say_part!("{}", plan.report(&setup));
    // What `run` would refuse on this machine with its default options (a
    // folder in the current one): said, not refused, since the scene may
    // be meant for another machine.
    let out = Path::new(".");
    let backing = plan.backing(BackingChoice::Auto, MMAP_ABOVE, out);
    if let Err(e) = plan.check_fits(&backing, out) {
        say!(
            "warning    `voxpack run` would refuse it here (default backing, output in the current folder): {}",
            with_flags(e)
        );
    }
    Ok(())
}
