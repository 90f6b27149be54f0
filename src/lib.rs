//! The models of the project, in plain safe Rust: the adaptive feedforward controller with its
//! reference generator, and the knuckle-cylinder plant. They know nothing of C; the `fmi` crate
//! turns them into FMUs.

#![forbid(unsafe_code)]

pub mod controller;
pub mod crane;
pub mod plant;
pub mod units;
