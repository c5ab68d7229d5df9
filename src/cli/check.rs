//! `voxpack check SCENE`: validate and describe a scene without running it.

use super::CheckArgs;
use voxpack::Scene;
use voxpack::plan::Plan;

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let scene = Scene::load(&args.scene)?;
    let plan = Plan::new(&scene)?;
    println!("{}: valid", args.scene.display());
    print!("{}", plan.report(&scene));
    Ok(())
}
