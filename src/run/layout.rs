//! Every file name of a run folder, in one place. A leaf: it depends on
//! nothing, so that the checkpoint protocol, the results writers and the
//! fixed base can all name their files from here.
//!
//! | file | written by |
//! |---|---|
//! | [`BOX_FILE`], [`TABLE_FILE`], [`STATE_FILE`] | each checkpoint |
//! | [`SCENE_FILE`], [`BASE_FILE`] | the start of a run |
//! | [`SUMMARY_JSON`], the `*_CSV` and `*_PNG` files | the results |

/// The box words (memory-mapped, or written whole at each checkpoint).
pub const BOX_FILE: &str = "box.bits";
/// The state file of a checkpoint, renamed into place last.
pub const STATE_FILE: &str = "state.json";
/// The particle table.
pub const TABLE_FILE: &str = "particles.bin";
/// The table of a checkpoint not yet renamed into place.
pub const TABLE_NEXT: &str = "particles.bin.next";
/// The scene as run.
pub const SCENE_FILE: &str = "scene.toml";
/// The heights of a scene's base surface, copied into the folder so that
/// the run resumes on its own.
pub const BASE_FILE: &str = "base.csv";

/// The results of a run.
pub const PARTICLES_CSV: &str = "particles.csv";
pub const PROFILE_CSV: &str = "profile.csv";
pub const PROFILE_SPECIES_CSV: &str = "profile_species.csv";
pub const PARTICLE_STATS_CSV: &str = "particle_stats.csv";
pub const COORDINATION_CSV: &str = "coordination.csv";
pub const HEIGHTMAP_CSV: &str = "heightmap.csv";
pub const HEIGHTMAP_NPY: &str = "heightmap.npy";
pub const SUMMARY_JSON: &str = "summary.json";
pub const SLICE_PNG: &str = "slice_xz.png";
pub const SLICE_SPECIES_PNG: &str = "slice_xz_species.png";
pub const SLICE_XY_PNG: &str = "slice_xy.png";
pub const SLICE_XY_SPECIES_PNG: &str = "slice_xy_species.png";
pub const HEIGHTMAP_PNG: &str = "heightmap.png";
pub const PROFILE_PNG: &str = "profile.png";
pub const COORDINATION_PNG: &str = "coordination.png";
pub const ORIENTATION_CSV: &str = "orientation.csv";
pub const ORIENTATION_PNG: &str = "orientation.png";
/// The size-distribution results.
pub const SIZES_CSV: &str = "sizes.csv";
pub const MIXTURE_CSV: &str = "mixture.csv";

/// Files whose presence marks a folder as holding a run, in the order a
/// new run checks them.
pub const RUN_MARKERS: [&str; 7] = [
    SUMMARY_JSON,
    PARTICLES_CSV,
    PROFILE_CSV,
    SCENE_FILE,
    BOX_FILE,
    STATE_FILE,
    TABLE_FILE,
];
