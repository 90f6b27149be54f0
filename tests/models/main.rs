//! The models in Rust, without loading an FMU: the plant's physics, numerics and Jacobian
//! (`plant_*`, over the closed loop of `support/scenario.rs`), both models' declarations as the
//! layer checks them, and the packager's platforms (fake binaries).

// Each plant suite includes its helpers from support/ by #[path], as when each was a binary of
// its own (so their files are unchanged by the grouping).
#![allow(clippy::duplicate_mod)]

mod declarations;
mod fmu_platforms;
mod plant_jacobian;
mod plant_numerics;
mod plant_physics;
mod sample_period;
mod work_bounds;
