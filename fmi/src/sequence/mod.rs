//! The calling sequence: the state machines of both editions as tables ([`tables`]), the
//! vocabulary they are written in ([`machine`]: versions, interface types, states, functions and
//! their names), and [`Edition`], one value per edition for everything else the two editions do
//! differently. This file only re-exports them.

pub mod edition;
pub mod machine;
pub mod tables;

pub use edition::{Edition, States, TimeLimit, FMI2, FMI3};
pub use machine::{Func, Interface, MachineState, Version};
