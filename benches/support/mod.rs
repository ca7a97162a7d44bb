//! Bench inputs, shared by every bench (`mod support;`; a folder, so not a bench target of its
//! own): the 69 real scenes and full maps of `../shared/data` when present, else the fixture
//! scenes and cropped maps of `tests/fixtures`, with the reason printed. Under `CI=true` an absent
//! shared set is an error (`tests/common/shared_data.rs`).

use std::path::{Path, PathBuf};

#[path = "../../tests/common/shared_data.rs"]
mod shared_data;

/// (scene folder, map folder, label), after printing which data set is used and why.
pub fn argoverse_dirs() -> (PathBuf, PathBuf, &'static str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fixtures = root.join("tests/fixtures/argoverse1");
    let instead = format!("benchmarking the fixtures {} instead", fixtures.display());
    let (dir, label) = match shared_data::argoverse1(root, &instead) {
        Some(shared) => (shared, "shared"),
        None => (fixtures, "fixtures"),
    };
    eprintln!("bench data: {label} ({})", dir.display());
    (dir.join("forecasting"), dir.join("map_files"), label)
}
