//! The arm and end-point that the compiler's tests write before their tasks,
//! in one place: the integration tests include it through `common/mod.rs`,
//! the crate's unit tests as `crate::preamble` (a path module, so that it
//! names nothing of the crate and compiles in both).

/// The paper's two-link SCARA-like arm (links of 0.5 m and 2 kg, 0.4 m and
/// 1.5 kg; reach 0.9 m, no gravity) and a commanded end-point mass of 2 kg,
/// eq. (4): what a task in a test needs before its `task` block.
pub const PLANAR_ARM: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}

endpoint {
    mass 2 kg
}
";

/// The paper's 1:2:3 planar arm of Figs. 2b and 5 (links of 0.2, 0.4 and 0.6 m, of 1,
/// 2 and 3 kg; no gravity), square in (x, y, φ) for a task with orientation: its
/// `robot` block alone, each test writing its own end-point. (The crate's unit
/// tests, which include this file too, use only [`PLANAR_ARM`].)
#[allow(dead_code)]
pub const TRIPLE_ROBOT: &str = "robot triple = planar {
    link l1 length 0.2 m, mass 1 kg
    link l2 length 0.4 m, mass 2 kg
    link l3 length 0.6 m, mass 3 kg
}
";
