//! `voxpack check SCENE`: validate and describe a scene without running it.

use super::CheckArgs;
use voxpack::Scene;
use voxpack::plan::Plan;

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let scene = Scene::load(&args.scene)?;
    let plan = Plan::new(&scene)?;
    say!("{}: valid", args.scene.display());
    say_part!("{}", plan.report(&scene));
    Ok(())
}
