//! Bench inputs: the 69 real scenes and full maps of `../shared/data` when present, else the
//! fixture scenes and cropped maps of `tests/fixtures`.

use std::path::PathBuf;

/// (scene folder, map folder, label).
pub fn argoverse_dirs() -> (PathBuf, PathBuf, &'static str) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = root.join("../shared/data/argoverse1");
    if shared.exists() {
        (
            shared.join("forecasting"),
            shared.join("map_files"),
            "shared",
        )
    } else {
        let f = root.join("tests/fixtures/argoverse1");
        (f.join("forecasting"), f.join("map_files"), "fixtures")
    }
}

/// The map files of a folder, sorted.
#[allow(dead_code)] // each bench includes this file; not all of them read maps by file
pub fn map_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let ext = "xml";
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    files.sort();
    files
}
