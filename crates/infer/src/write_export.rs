//! Writing an export from Rust (`docs/export-format.md`): `model.safetensors` and `model.json`
//! for an architecture and its tensors, each file written to a temporary sibling and renamed.
//! The trainer's exporter is the usual writer; this one serves tools and benchmarks that make
//! networks without Python ([`random_tensors`]: PyTorch's default initialisation).

use std::path::Path;

use graph_build::atomic_write::write_atomic;
use safetensors::tensor::{Dtype, TensorView};

use crate::architecture::Architecture;
use crate::error::{Error, Result};

/// Writes `dir/model.safetensors` and `dir/model.json` (creating `dir`). `tensors` must be
/// exactly [`Architecture::expected_tensors`], in any order, each with its shape's number of
/// values; the result opens with [`crate::export::Export::open`].
pub fn write_export(dir: &Path, arch: &Architecture, tensors: &[(String, Vec<f32>)]) -> Result<()> {
    arch.check()?;
    let expected = arch.expected_tensors();
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Io { path, source }
    };
    let mut views = Vec::with_capacity(expected.len());
    let bytes: Vec<Vec<u8>> = expected
        .iter()
        .map(|spec| {
            let values = tensors
                .iter()
                .find(|(n, _)| *n == spec.name)
                .map(|(_, v)| v)
                .ok_or_else(|| Error::invalid("tensors", format!("{} is missing", spec.name)))?;
            if values.len() != spec.shape.iter().product::<usize>() {
                return Err(Error::invalid(
                    "tensors",
                    format!(
                        "{}: {} values for shape {:?}",
                        spec.name,
                        values.len(),
                        spec.shape
                    ),
                ));
            }
            Ok(values.iter().flat_map(|v| v.to_le_bytes()).collect())
        })
        .collect::<Result<_>>()?;
    if tensors.len() != expected.len() {
        return Err(Error::invalid(
            "tensors",
            format!(
                "{} tensors, the architecture has {}",
                tensors.len(),
                expected.len()
            ),
        ));
    }
    for (spec, data) in expected.iter().zip(&bytes) {
        let view = TensorView::new(Dtype::F32, spec.shape.clone(), data)
            .map_err(|e| Error::invalid("tensors", format!("{}: {e}", spec.name)))?;
        views.push((spec.name.clone(), view));
    }
    let weights = safetensors::serialize(views, None)
        .map_err(|e| Error::invalid("tensors", e.to_string()))?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let json = serde_json::json!({
        "format": crate::export::FORMAT,
        "format_version": crate::export::FORMAT_VERSION,
        "architecture": arch,
        "parameters": arch.parameter_count(),
        "tensors": expected.iter().map(|t| (t.name.clone(), serde_json::json!({"shape": t.shape, "dtype": "float32"}))).collect::<serde_json::Map<_, _>>(),
        "training": {"config": {}, "step": null, "samples_seen": null},
        "source": {"writer": "infer::write_export"},
        "weights": {
            "file": "model.safetensors",
            "bytes": weights.len(),
            "sha256": crate::export::sha256_hex(&weights),
        },
    });
    let text = serde_json::to_string_pretty(&json).expect("JSON values serialise");
    let w = dir.join("model.safetensors");
    write_atomic(&w, &weights).map_err(|e| Error::invalid("dir", e.to_string()))?;
    let j = dir.join("model.json");
    write_atomic(&j, text.as_bytes()).map_err(|e| Error::invalid("dir", e.to_string()))
}

/// Random tensors for `arch` in PyTorch's default initialisation: Linear and Conv1d weights and
/// biases uniform in `+-1/sqrt(fan_in)`, GATv2 attention vectors uniform in `+-sqrt(6 / (1 + C))`
/// (Glorot), GroupNorm weights 1 and biases 0, GATv2 biases 0; a fixed generator from `seed`.
pub fn random_tensors(arch: &Architecture, seed: u64) -> Vec<(String, Vec<f32>)> {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = move |bound: f32| {
        // xorshift64*: plenty for weights
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let u = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32;
        (2.0 * u - 1.0) * bound
    };
    let expected = arch.expected_tensors();
    let mut out = Vec::with_capacity(expected.len());
    for spec in &expected {
        let n: usize = spec.shape.iter().product();
        let is_norm = spec.name.contains(".norm");
        let values = if is_norm {
            vec![
                if spec.name.ends_with("weight") {
                    1.0
                } else {
                    0.0
                };
                n
            ]
        } else if spec.name.ends_with(".att") {
            let c = *spec.shape.last().expect("att is [1, H, C]");
            let b = (6.0 / (1.0 + c as f32)).sqrt();
            (0..n).map(|_| uniform(b)).collect()
        } else if spec.name.contains(".att.")
            && spec.name.ends_with(".bias")
            && !spec.name.contains(".lin_")
        {
            vec![0.0; n]
        } else {
            // fan_in: the weight's elements per output row; a bias takes its weight's
            let weight = spec.name.replace(".bias", ".weight");
            let shape = &expected
                .iter()
                .find(|t| t.name == weight)
                .unwrap_or(spec)
                .shape;
            let fan_in: usize = shape[1..].iter().product::<usize>().max(1);
            let b = 1.0 / (fan_in as f32).sqrt();
            (0..n).map(|_| uniform(b)).collect()
        };
        out.push((spec.name.clone(), values));
    }
    out
}
