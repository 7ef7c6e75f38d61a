//! imp-runtime: the program format, robot models, fields, controller and simulator.

pub mod program;
pub mod robot;
