//! The shipped robot files (`examples/robots/*.urdf`) and the tip link each is driven
//! from: one list for every test that loads them all, so a new file is named once.

use std::path::{Path, PathBuf};

/// Each shipped URDF and its tip link.
pub const TIPS: [(&str, &str); 6] = [
    ("panda.urdf", "panda_hand_tcp"),
    ("panda_ros.urdf", "panda_hand_tcp"),
    ("planar2.urdf", "tip"),
    ("planar3.urdf", "tip"),
    ("spherical.urdf", "tip"),
    ("ur5.urdf", "tool0"),
];

/// The tip link of the shipped file `file`; a file not in [`TIPS`] fails the test that
/// loads it, naming where to add it.
pub fn tip_of(file: &str) -> &'static str {
    TIPS.iter()
        .find(|(name, _)| *name == file)
        .map(|(_, tip)| *tip)
        .unwrap_or_else(|| panic!("{file}: name its tip link in runtime/tests/common/robots.rs"))
}

/// The directory of the shipped robot files.
pub fn robots_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/robots")
}
