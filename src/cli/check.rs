//! `voxpack check SCENE`: validate and describe a scene without running it.

use super::CheckArgs;
use voxpack::plan::Plan;
use voxpack::{Scene, Setup};

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let setup = Setup::new(Scene::load(&args.scene)?)?;
    let plan = Plan::new(&setup);
    say!("{}: valid", args.scene.display());
    say_part!("{}", plan.report(&setup));
    Ok(())
}
