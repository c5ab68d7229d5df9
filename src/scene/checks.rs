//! The limits of the scene's scalar keys: probabilities in 0..=1, counts
//! and intervals of at least 1, box sides within [`MAX_BOX_SIDE`]. Checked
//! first, before anything is drawn, read or voxelised.

use super::Scene;
use crate::error::{Error, Result};
use crate::limits::MAX_BOX_SIDE;

/// Most random positions tried per particle at an insertion event: the
/// tries of an event run within one step, which an interrupt waits for.
pub const MAX_ATTEMPTS: u32 = 10_000;

/// Longest species name, in characters: it is written into every table,
/// picture and report.
pub const MAX_NAME_CHARS: usize = 200;

/// Largest `[sleeping] rattle`, in voxels: a rattle is a particle's small
/// excursion from its home, which stamps nothing; a reach of more than a
/// cell would let particles drift through the grid unseen.
pub const MAX_RATTLE: u32 = 16;

/// An error naming the first scalar key of `scene` outside its limits.
pub fn check_values(scene: &Scene) -> Result<()> {
    probability("rebound", scene.rebound)?;
    let b = &scene.box_;
    for (key, n) in [("box.nx", b.nx), ("box.ny", b.ny), ("box.nz", b.nz)] {
        if n < 2 {
            return Err(Error::value(key, format!("{n} voxels; at least 2")));
        }
        if n > MAX_BOX_SIDE {
            return Err(Error::value(
                key,
                format!("{n} voxels; at most {MAX_BOX_SIDE}"),
            ));
        }
    }
    let ins = &scene.insertion;
    at_least_one("insertion.per_event", ins.per_event as u64)?;
    at_least_one("insertion.every", ins.every)?;
    at_least_one("insertion.attempts", ins.attempts as u64)?;
    if ins.attempts > MAX_ATTEMPTS {
        return Err(Error::value(
            "insertion.attempts",
            format!("{}; at most {MAX_ATTEMPTS}", ins.attempts),
        ));
    }
    at_least_one("insertion.give_up_after", ins.give_up_after)?;
    at_least_one("stop.max_steps", scene.stop.max_steps)?;
    at_least_one("stop.settle_window", scene.stop.settle_window)?;
    let tol = scene.stop.settle_tolerance;
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(Error::value(
            "stop.settle_tolerance",
            format!("{tol}; a finite value >= 0"),
        ));
    }
    scene.checkpoint.check("checkpoint.every_seconds")?;
    if let Some(v) = &scene.vibration {
        at_least_one("vibration.every", v.every)?;
        if v.duration == 0 || v.duration > v.every {
            return Err(Error::value(
                "vibration.duration",
                format!(
                    "{}; between 1 and vibration.every ({})",
                    v.duration, v.every
                ),
            ));
        }
        if let Some(r) = v.rebound {
            probability("vibration.rebound", r)?;
        }
        probability("vibration.kick", v.kick)?;
    }
    if let Some(s) = &scene.sleeping {
        if s.after == 0 || s.after > u32::MAX as u64 / 2 {
            return Err(Error::value(
                "sleeping.after",
                format!("{}; between 1 and {}", s.after, u32::MAX / 2),
            ));
        }
        if !(4..=1024).contains(&s.cell) {
            return Err(Error::value(
                "sleeping.cell",
                format!("{}; between 4 and 1024 voxels", s.cell),
            ));
        }
        if s.rattle > MAX_RATTLE {
            return Err(Error::value(
                "sleeping.rattle",
                format!("{}; between 0 and {MAX_RATTLE} voxels", s.rattle),
            ));
        }
    }
    if scene.species.is_empty() {
        return Err(Error::value("species", "no species; at least one"));
    }
    for (i, s) in scene.species.iter().enumerate() {
        if let Some(name) = &s.name {
            let chars = name.chars().count();
            if chars > MAX_NAME_CHARS || name.chars().any(char::is_control) {
                return Err(Error::value(
                    format!("species[{i}].name"),
                    format!(
                        "{chars} characters{}; at most {MAX_NAME_CHARS}, on one line",
                        if name.chars().any(char::is_control) {
                            ", with a control character"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn probability(key: &str, p: f64) -> Result<()> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Error::value(
            key,
            format!("{p} is outside 0..=1 (a probability)"),
        ))
    }
}

fn at_least_one(key: &str, n: u64) -> Result<()> {
    if n == 0 {
        Err(Error::value(key, "0; at least 1"))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{Error, Setup};

    const SCENE: &str = "[box]\nnx = 20\nny = 20\nnz = 20\n[[species]]\nshape = \"sphere\"\n\
                         diameter = 4\ncount = 3\n";

    fn refused_key(text: &str) -> String {
        match Setup::parse(text) {
            Err(Error::SceneValue { key, .. }) => key,
            Err(e) => panic!("not a scene value error: {e}"),
            Ok(_) => panic!("accepted:\n{text}"),
        }
    }

    #[test]
    fn a_checkpoint_interval_past_the_limit_is_refused() {
        let text = format!("{SCENE}[checkpoint]\nevery_seconds = 1e308\n");
        assert_eq!(refused_key(&text), "checkpoint.every_seconds");
    }

    #[test]
    fn attempts_past_the_limit_are_refused() {
        let text = format!("{SCENE}[insertion]\nattempts = 4000000000\n");
        assert_eq!(refused_key(&text), "insertion.attempts");
    }

    #[test]
    fn a_species_name_past_the_limit_is_refused() {
        let long = "n".repeat(100_000);
        let text = SCENE.replace(
            "[[species]]\n",
            &format!("[[species]]\nname = \"{long}\"\n"),
        );
        assert_eq!(refused_key(&text), "species[0].name");
    }
}
