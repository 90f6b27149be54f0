//! The FMI 2.0 suites: the packaged FMUs (`target/fmu/*.fmu`, written by
//! `bash scripts/build_fmus.sh`) through their C ABI, in one test binary over the common harness
//! (`tests/common`). The memory-growth test is in the `memory` binary (it measures the process
//! heap, so it needs a process without other tests).

#[path = "../common/mod.rs"]
mod common;

mod abuse;
mod defaults;
mod fuzz;
mod model_exchange;
mod params;
mod sequence;
mod stress;
