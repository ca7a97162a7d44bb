//! What the engine's benchmark and profile example share: the paper network with random weights
//! (PyTorch's initialisation), and the real scenes they run on.

use std::path::{Path, PathBuf};

use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::{Dataset, Sampling, SceneGraph};
use infer::architecture::Architecture;
use infer::write_export::{random_tensors, write_export};
use infer::Model;

/// The real Argoverse 1 scenes of `../shared/data/argoverse1` (else the 5 bundled fixtures) in
/// training mode (seed 0: path, trajectory and plain actors), by increasing lane node count.
pub fn scenes() -> Vec<SceneGraph> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let shared = root.join("../shared/data/argoverse1");
    let dir: PathBuf = if shared.is_dir() {
        shared
    } else {
        eprintln!(
            "{} absent: using the bundled fixture scenes",
            shared.display()
        );
        root.join("tests/fixtures/argoverse1")
    };
    let ds = Dataset::open(&dir.join("forecasting"), &dir.join("map_files")).unwrap();
    let sampling = Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed: 0,
        epoch: 0,
    };
    let mut graphs: Vec<SceneGraph> = (0..ds.len())
        .map(|i| ds.get(i, &sampling).unwrap())
        .collect();
    graphs.sort_by_key(|g| g.lanes.ctr.len());
    graphs
}

/// The paper network with random weights (seed 0), exported into `dir` and loaded.
pub fn paper_model(dir: &Path) -> Model {
    let arch = Architecture::paper(false);
    write_export(dir, &arch, &random_tensors(&arch, 0)).unwrap();
    Model::load(dir).unwrap()
}
