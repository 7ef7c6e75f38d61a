//! imp-runtime: the program format, robot models, fields, controller and simulator.

pub mod controller;
pub mod expr;
pub mod field;
pub mod inspect;
pub mod number;
pub mod program;
pub mod robot;
pub mod session;
pub mod sim;
pub mod study;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod world;
