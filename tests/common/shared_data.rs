//! The one rule for the project's shared data set (`../shared/data` beside the workspace): a test
//! or bench that needs it and finds it absent says so, and under CI (`CI=true` or `CI=1`) that is
//! a failure naming the missing path, never a silent pass.
//!
//! Included with `#[path]` by the root tests, `crates/graph-build/tests` and `benches/support`;
//! the rule itself is tested in `tests/real_scenes.rs`.

use std::path::{Path, PathBuf};

/// The shared Argoverse 1 folder, relative to the folder that holds the workspace.
pub const ARGOVERSE1: &str = "shared/data/argoverse1";

/// What to do about the shared folder `dir`.
#[derive(Debug, PartialEq)]
pub enum Shared {
    /// Present: use it.
    Use(PathBuf),
    /// Absent outside CI: go on without it; the reason to print.
    Skip(String),
    /// Absent under CI: fail with this message.
    Fail(String),
}

/// Whether a value of the `CI` variable means "in CI".
pub fn ci_flag(value: Option<&str>) -> bool {
    value.is_some_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
}

/// The rule, with the CI flag as a parameter. `instead` names what is done without the folder
/// (e.g. "skipping the 69-scene test").
pub fn decide(dir: &Path, ci: bool, instead: &str) -> Shared {
    if dir.is_dir() {
        Shared::Use(dir.to_path_buf())
    } else if ci {
        Shared::Fail(format!(
            "the shared data set {} is absent, and CI is set: {instead} is not allowed in CI",
            dir.display()
        ))
    } else {
        Shared::Skip(format!(
            "the shared data set {} is absent: {instead} (with CI=true this is a failure)",
            dir.display()
        ))
    }
}

/// The shared Argoverse 1 folder of the workspace at `workspace_root`, or `None` after printing
/// why (stderr and stdout); panics under CI.
pub fn argoverse1(workspace_root: &Path, instead: &str) -> Option<PathBuf> {
    let ci = ci_flag(std::env::var("CI").ok().as_deref());
    let root = workspace_root.canonicalize().unwrap(); // `..` as the file system resolves it
    let beside = root.parent().unwrap_or(&root);
    match decide(&beside.join(ARGOVERSE1), ci, instead) {
        Shared::Use(dir) => Some(dir),
        Shared::Skip(reason) => {
            eprintln!("{reason}");
            println!("{reason}");
            None
        }
        Shared::Fail(message) => panic!("{message}"),
    }
}
