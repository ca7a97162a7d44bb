//! `cooptraj._native.Engine`: the Rust inference engine ([`infer::Model`]) on graph dicts, with
//! the GIL released; no torch involved.

use std::path::PathBuf;

use graph_build::{Batch, SceneGraph};
use infer::{Model, Prediction};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{guard, to_py};
use crate::{arrays_from_dict, graph_from_dict, threads_arg};

/// faer's GEMM rate (GFLOP/s) for `[m, k] x [k, n]` on one thread, median of `runs`
/// (`infer::profile::gemm_gflops`), with the GIL released.
#[pyfunction]
pub(crate) fn gemm_gflops(py: Python<'_>, m: usize, n: usize, k: usize, runs: usize) -> f64 {
    py.detach(|| infer::profile::gemm_gflops(m, n, k, runs))
}

/// The range of every sized architecture field, `[(field, min, max)]`
/// (`infer::architecture::RANGES`): what `ModelConfig` checks, so that the trainer and the engine
/// accept the same networks.
#[pyfunction]
pub(crate) fn architecture_ranges() -> Vec<(&'static str, usize, usize)> {
    infer::architecture::RANGES.to_vec()
}

/// The exported network at `path`, run by the Rust engine (see `cooptraj.Engine`).
#[pyclass(frozen, module = "cooptraj._native")]
pub(crate) struct Engine {
    model: Model,
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (path, threads))]
    fn new(py: Python<'_>, path: PathBuf, threads: &Bound<'_, PyAny>) -> PyResult<Self> {
        guard(|| {
            let threads = threads_arg(py, threads)?;
            let model = to_py(py, py.detach(|| Model::load(&path)))?.with_threads(threads);
            Ok(Engine { model })
        })
    }

    /// Threads a batch's scenes are spread over.
    #[getter]
    fn threads(&self) -> usize {
        self.model.threads()
    }

    /// The architecture of `model.json`, as JSON text.
    #[getter]
    fn architecture_json(&self) -> String {
        let a = &self.model.architecture;
        serde_json::json!({
            "d": a.d, "heads": a.heads, "head_dim": a.head_dim, "head_width": a.head_width,
            "tcn_dilations": a.tcn_dilations, "lane_layers": a.lane_layers,
            "path_layers": a.path_layers, "fusion_layers": a.fusion_layers,
            "lane_dilations": a.lane_dilations, "path_dilations": a.path_dilations,
            "modes": a.modes, "history_steps": a.history_steps, "future_steps": a.future_steps,
            "modules": a.modules, "baseline": a.baseline,
            "parameters": a.parameter_count(),
        })
        .to_string()
    }

    /// Per module of a forward pass on the graph dict `arrays` (on this thread, GIL released):
    /// `(name, flops, matmul_flops, seconds)`, the time a median of `runs` passes.
    fn profile(
        &self,
        py: Python<'_>,
        arrays: &Bound<'_, PyAny>,
        runs: usize,
    ) -> PyResult<Vec<(String, u64, u64, f64)>> {
        guard(|| {
            let graph = graph_from_dict(py, arrays)?;
            let costs = py.detach(|| {
                let mut ws = infer::Workspace::default();
                infer::profile::profile(&self.model, &graph, &mut ws, runs)
            });
            Ok(to_py(py, costs)?
                .into_iter()
                .map(|c| (c.name, c.flops, c.matmul_flops, c.seconds))
                .collect())
        })
    }

    /// Predicts every actor of `arrays`, a graph dict or a batch dict (it has `scene_names`);
    /// returns `traj` [A, M, H, 2] (local frame), `traj_city` [A, M, H, 2] (float64), `logits`
    /// and `probs` [A, M], over all actors of the batch in order.
    fn predict(&self, py: Python<'_>, arrays: &Bound<'_, PyAny>) -> PyResult<Py<PyDict>> {
        guard(|| {
            let arrays = arrays_from_dict(arrays)?;
            let is_batch = arrays.iter().any(|a| a.name == "scene_names");
            let preds = py.detach(|| -> infer::Result<Vec<Prediction>> {
                if is_batch {
                    self.model.predict_batch(&Batch::from_arrays(arrays)?)
                } else {
                    Ok(vec![self
                        .model
                        .predict(&SceneGraph::from_arrays(arrays)?)?])
                }
            });
            let preds = to_py(py, preds)?;
            let (m, h) = (
                self.model.architecture.modes,
                self.model.architecture.future_steps,
            );
            let a: usize = preds.iter().map(|p| p.actors).sum();
            let out = PyDict::new(py);
            let traj: Vec<f32> = preds.iter().flat_map(|p| p.traj.iter().copied()).collect();
            let city: Vec<f64> = preds
                .iter()
                .flat_map(|p| p.traj_city.iter().copied())
                .collect();
            let logits: Vec<f32> = preds
                .iter()
                .flat_map(|p| p.logits.iter().copied())
                .collect();
            let probs: Vec<f32> = preds.iter().flat_map(|p| p.probs.iter().copied()).collect();
            out.set_item("traj", PyArray1::from_vec(py, traj).reshape([a, m, h, 2])?)?;
            out.set_item(
                "traj_city",
                PyArray1::from_vec(py, city).reshape([a, m, h, 2])?,
            )?;
            out.set_item("logits", PyArray1::from_vec(py, logits).reshape([a, m])?)?;
            out.set_item("probs", PyArray1::from_vec(py, probs).reshape([a, m])?)?;
            Ok(out.unbind())
        })
    }
}
