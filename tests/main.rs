//! The one integration-test binary (after ripgrep's `tests/tests.rs`): the
//! shared helpers in `common/`, and one module per concern in `suite/`.
//! Add a test to the module of its concern rather than a new binary.

mod common;

mod suite {
    mod bad_scenes;
    mod checkpoint;
    mod cli;
    mod container;
    mod distributed;
    mod effects;
    mod export;
    mod figures;
    mod fuzz;
    mod hard_cases;
    mod hardening;
    mod invariants;
    mod large_boxes;
    mod parallel;
    mod provenance;
    mod reporting;
    mod rotation;
    mod shapes;
    mod sleeping;
    mod stats;
    mod stats_cli;
    mod stats_parallel;
    mod units;
    mod voxelise_once;
}
