//! # cooptraj scene plots
//!
//! One scene with its predictions, drawn in the AOI's local frame: lanes, actor histories and
//! current positions, the cooperative paths and trajectories, the AOI's ground-truth future and
//! its predicted modes shaded by probability ([`ScenePlot`]). [`svg::render_svg`] draws it as
//! SVG text; [`write_plot`] writes `.svg`, or `.png` rasterised by resvg (text in the system's
//! fonts: DejaVu Sans where installed), atomically.

pub mod svg;

use std::path::{Path, PathBuf};

use graph_build::atomic_write::write_atomic;
use graph_build::SceneGraph;

/// What can go wrong when writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The output name ends in neither `.svg` nor `.png`.
    #[error("{}: a plot is written as .svg or .png", path.display())]
    Extension {
        /// The requested output.
        path: PathBuf,
    },
    /// The arrays of the plot do not fit together (the text says which).
    #[error("invalid plot input {name}: {detail}")]
    InvalidInput {
        /// The field of [`ScenePlot`].
        name: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// Rasterising or writing failed.
    #[error("{}: {detail}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
}

/// A set of predicted modes for the AOI.
#[derive(Debug, Clone, Copy)]
pub struct Modes<'a> {
    /// `[M, H, 2]` local-frame positions, metres.
    pub traj: &'a [f32],
    /// `[M]` probabilities.
    pub probs: &'a [f32],
    /// Legend label.
    pub label: &'a str,
}

/// The contents of one plot.
#[derive(Debug, Clone)]
pub struct ScenePlot<'a> {
    /// The scene's graph (lanes, actors, cooperative nodes, ground truth).
    pub graph: &'a SceneGraph,
    /// The AOI's predicted modes, shaded by probability.
    pub modes: Modes<'a>,
    /// Another prediction drawn thin and grey for comparison (for example without cooperative
    /// information).
    pub compare: Option<Modes<'a>>,
    /// First line of text above the plot.
    pub title: String,
    /// Second line (for example the errors).
    pub subtitle: String,
}

impl ScenePlot<'_> {
    fn check(&self) -> Result<(), Error> {
        for m in std::iter::once(&self.modes).chain(self.compare.as_ref()) {
            let modes = m.probs.len();
            if modes == 0 || m.traj.is_empty() || m.traj.len() % (2 * modes) != 0 {
                return Err(Error::InvalidInput {
                    name: "modes",
                    detail: format!("{} values of traj for {modes} probabilities", m.traj.len()),
                });
            }
        }
        if self.graph.actors.pos.is_empty() {
            return Err(Error::InvalidInput {
                name: "graph",
                detail: "no actor".into(),
            });
        }
        Ok(())
    }
}

/// Writes the plot to `path`: SVG for `.svg`, PNG (1000 x 760 px) for `.png`; atomically
/// (temporary file, then rename).
pub fn write_plot(path: &Path, plot: &ScenePlot<'_>) -> Result<(), Error> {
    plot.check()?;
    let text = svg::render_svg(plot);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("svg") => text.into_bytes(),
        Some("png") => rasterise(&text).map_err(|detail| Error::Write {
            path: path.to_path_buf(),
            detail,
        })?,
        _ => {
            return Err(Error::Extension {
                path: path.to_path_buf(),
            })
        }
    };
    write_atomic(path, &bytes).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        detail: e.to_string(),
    })
}

/// SVG text to PNG bytes.
fn rasterise(svg: &str) -> Result<Vec<u8>, String> {
    use resvg::{tiny_skia, usvg};
    let mut options = usvg::Options::default();
    options.fontdb_mut().load_system_fonts();
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| format!("SVG: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| "empty image".to_string())?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| format!("PNG: {e}"))
}
