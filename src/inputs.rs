//! The scene files a command's input names, and the progress bar of a pass over them.

use std::path::PathBuf;

use graph_build::dataset::list_scenes;

/// Expands folders into their `.csv` files, sorted by name; a file stays itself.
pub fn scene_files(inputs: &[PathBuf]) -> graph_build::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            files.extend(list_scenes(input)?);
        } else {
            files.push(input.clone());
        }
    }
    Ok(files)
}

/// A progress bar over `len` scenes, labelled `message`.
pub fn progress_bar(len: usize, message: &'static str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} scenes ({elapsed}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}
