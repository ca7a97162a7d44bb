//! Loading an export (`docs/export-format.md`, SPEC section 6): `DIR/model.json` and
//! `DIR/model.safetensors`, the weights memory-mapped, never copied on a little-endian machine.
//!
//! [`Export::open`] checks, in this order, and reports the first failure by name:
//! the files exist and read; `model.json` is JSON with `format` `"cooptraj-model"` and a known
//! `format_version`; its `architecture` is valid ([`Architecture::check`]); `model.safetensors`
//! has the size and sha256 `model.json` records (a file of another export, or bytes changed since
//! export, fail here; its cost: `cargo bench --workspace --bench load`) and parses as safetensors;
//! every tensor the architecture implies is present as `F32` with its shape, and there is no
//! other tensor.

use std::borrow::Cow;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;
use safetensors::{Dtype, SafeTensors};
use serde::Deserialize;

use crate::architecture::{Architecture, TensorSpec};
use crate::error::{Error, Result};
use crate::trained_on::TrainedOn;
use crate::weights::{WeightBytes, Weights};

/// The export format versions this engine reads: 1, whose `architecture` has no `a2a_reads`
/// (its A2A read the actors as they entered the module), and 2, which states it.
pub const FORMAT_VERSIONS: [u64; 2] = [1, 2];
/// The version [`crate::write_export`] and the Python exporter write.
pub const FORMAT_VERSION: u64 = 2;
/// The `format` tag of `model.json`.
pub const FORMAT: &str = "cooptraj-model";

/// The parts of `model.json` the engine reads.
#[derive(Deserialize)]
struct ModelJson {
    architecture: Architecture,
    weights: WeightsJson,
    #[serde(skip)]
    trained_on: Option<TrainedOn>,
}

#[derive(Deserialize)]
struct WeightsJson {
    file: String,
    bytes: u64,
    /// Hex sha256 of `model.safetensors`.
    sha256: String,
}

/// An opened, checked export: the architecture and the memory-mapped weights.
pub struct Export {
    /// The network's architecture, from `model.json`.
    pub architecture: Architecture,
    /// What it was trained on, where `model.json` records it ([`TrainedOn`]).
    pub trained_on: Option<TrainedOn>,
    weights_path: PathBuf,
    map: Arc<WeightBytes>,
    /// The tensors in state-dict order, each with the byte range of its data in `map`.
    tensors: Vec<(TensorSpec, std::ops::Range<usize>)>,
}

fn format_error(path: &Path, detail: impl Into<String>) -> Error {
    Error::Format {
        path: path.to_path_buf(),
        detail: detail.into(),
    }
}

impl Export {
    /// Opens the export in folder `dir` and checks it (module docs).
    pub fn open(dir: impl AsRef<Path>) -> Result<Self> {
        let dir = dir.as_ref();
        let json_path = dir.join("model.json");
        let text = std::fs::read_to_string(&json_path).map_err(|source| Error::Io {
            path: json_path.clone(),
            source,
        })?;
        let json = parse_model_json(&json_path, &text)?;
        let weights_path = dir.join("model.safetensors");
        let io = |source| Error::Io {
            path: weights_path.clone(),
            source,
        };
        let file = File::open(&weights_path).map_err(io)?;
        check_size(&weights_path, file.metadata().map_err(io)?.len(), &json)?;
        // SAFETY: the map is read-only; the documented precondition of `open` is that the export
        // is not modified while it is open (the exporter replaces files by rename, which leaves
        // a mapped file intact).
        let map = unsafe { Mmap::map(&file) }.map_err(io)?;
        Self::checked(json, weights_path, WeightBytes::Mapped(map))
    }

    /// An export compiled into the program (`include_bytes!` of its two files), with the checks
    /// of [`Export::open`]; `name` stands for its folder in errors (e.g. `bundled small-synth-v2`).
    /// The weights are read in place where `weights` is 4-byte aligned (wrap the
    /// `include_bytes!` in an `#[repr(align(8))]` struct), else decoded into copies.
    pub fn from_static(name: &str, json: &str, weights: &'static [u8]) -> Result<Self> {
        let dir = PathBuf::from(name);
        let json = parse_model_json(&dir.join("model.json"), json)?;
        let weights_path = dir.join("model.safetensors");
        check_size(&weights_path, weights.len() as u64, &json)?;
        Self::checked(json, weights_path, WeightBytes::Static(weights))
    }

    /// Checks the weights' bytes against `json` (checksum, then tensors).
    fn checked(json: ModelJson, weights_path: PathBuf, bytes: WeightBytes) -> Result<Self> {
        let sha256 = sha256_hex(&bytes);
        if !sha256.eq_ignore_ascii_case(&json.weights.sha256) {
            return Err(format_error(
                &weights_path,
                format!(
                    "sha256 {sha256} differs from the {} model.json records (the bytes changed \
                     since export, or the file is another export's)",
                    json.weights.sha256
                ),
            ));
        }
        let tensors = check_tensors(&weights_path, &bytes, &json.architecture)?;
        Ok(Export {
            architecture: json.architecture,
            trained_on: json.trained_on,
            weights_path,
            map: Arc::new(bytes),
            tensors,
        })
    }

    /// The tensors in state-dict order (names and shapes as the architecture implies).
    pub fn tensors(&self) -> impl Iterator<Item = &TensorSpec> {
        self.tensors.iter().map(|(t, _)| t)
    }

    /// The byte range of tensor `name` in the mapped file.
    fn range(&self, name: &str) -> Result<std::ops::Range<usize>> {
        self.tensors
            .iter()
            .find(|(t, _)| t.name == name)
            .map(|(_, r)| r.clone())
            .ok_or_else(|| Error::Tensor {
                path: self.weights_path.clone(),
                name: name.to_string(),
                detail: "not in this architecture".into(),
            })
    }

    /// The values of tensor `name`, row-major in its PyTorch shape: borrowed from the mapped file
    /// when its data is 4-byte aligned on a little-endian machine (always, for files the
    /// exporter writes), else decoded into a copy.
    pub fn tensor(&self, name: &str) -> Result<Cow<'_, [f32]>> {
        Ok(match self.weights(name)? {
            Weights::Mapped(_, range) => Cow::Borrowed(bytemuck::cast_slice(&self.map[range])),
            Weights::Owned(v) => Cow::Owned(v),
        })
    }

    /// Tensor `name` as a [`Weights`] handle that keeps the mapped file alive: what the network's
    /// layers hold, so that loading copies no weight.
    pub fn weights(&self, name: &str) -> Result<Weights> {
        Ok(Weights::from_map(&self.map, self.range(name)?))
    }
}

/// `model.json`'s text (read from `json_path`), checked: format tag, version, architecture,
/// weights file name.
fn parse_model_json(json_path: &Path, text: &str) -> Result<ModelJson> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| format_error(json_path, format!("not JSON: {e}")))?;
    match value.get("format").and_then(|f| f.as_str()) {
        Some(FORMAT) => {}
        other => {
            return Err(format_error(
                json_path,
                format!("format is {other:?}, expected {FORMAT:?}"),
            ))
        }
    }
    let version = value.get("format_version").and_then(|v| v.as_u64());
    if !version.is_some_and(|v| FORMAT_VERSIONS.contains(&v)) {
        return Err(format_error(
            json_path,
            format!(
                "unsupported format_version {}; this engine reads {FORMAT_VERSIONS:?}",
                value
                    .get("format_version")
                    .map_or("(missing)".into(), |v| v.to_string())
            ),
        ));
    }
    let mut value = value;
    if version == Some(1) {
        // Version 1 predates `a2a_reads`: every such export was trained with A2A reading the
        // actors as they entered the module.
        let arch = value
            .get_mut("architecture")
            .and_then(|a| a.as_object_mut());
        if let Some(arch) = arch {
            if arch.contains_key("a2a_reads") {
                return Err(format_error(
                    json_path,
                    "format_version 1 has no architecture.a2a_reads (version 2 does)",
                ));
            }
            arch.insert("a2a_reads".into(), "module_entry".into());
        }
    }
    let trained_on = TrainedOn::from_model_json(&value);
    let mut json: ModelJson =
        serde_json::from_value(value).map_err(|e| format_error(json_path, e.to_string()))?;
    json.trained_on = trained_on;
    json.architecture.check()?;
    if json.weights.file != "model.safetensors" {
        return Err(format_error(
            json_path,
            format!(
                "weights.file is {:?}, expected \"model.safetensors\"",
                json.weights.file
            ),
        ));
    }
    Ok(json)
}

/// The weights file's size against the one `json` records.
fn check_size(weights_path: &Path, len: u64, json: &ModelJson) -> Result<()> {
    if len != json.weights.bytes {
        return Err(format_error(
            weights_path,
            format!(
                "{len} bytes, but model.json records {} (truncated, or not this export's weights)",
                json.weights.bytes
            ),
        ));
    }
    Ok(())
}

/// The lowercase hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Parses the safetensors header and checks it against the architecture's tensors; returns
/// their data ranges in state-dict order.
fn check_tensors(
    path: &Path,
    map: &[u8],
    arch: &Architecture,
) -> Result<Vec<(TensorSpec, std::ops::Range<usize>)>> {
    let st = SafeTensors::deserialize(map)
        .map_err(|e| format_error(path, format!("not a valid safetensors file: {e}")))?;
    let tensor_error = |name: &str, detail: String| Error::Tensor {
        path: path.to_path_buf(),
        name: name.to_string(),
        detail,
    };
    let expected = arch.expected_tensors();
    let mut out = Vec::with_capacity(expected.len());
    for spec in expected {
        let view = st
            .tensor(&spec.name)
            .map_err(|_| tensor_error(&spec.name, "missing".into()))?;
        if view.dtype() != Dtype::F32 {
            return Err(tensor_error(
                &spec.name,
                format!("dtype {:?}, expected F32", view.dtype()),
            ));
        }
        if view.shape() != spec.shape.as_slice() {
            return Err(tensor_error(
                &spec.name,
                format!("shape {:?}, expected {:?}", view.shape(), spec.shape),
            ));
        }
        let data = view.data();
        let start = data.as_ptr() as usize - map.as_ptr() as usize;
        out.push((spec, start..start + data.len()));
    }
    if st.len() != out.len() {
        let mut extra: Vec<String> = st
            .names()
            .into_iter()
            .filter(|n| !out.iter().any(|(t, _)| t.name == *n))
            .map(str::to_string)
            .collect();
        extra.sort();
        return Err(tensor_error(
            &extra[0],
            format!(
                "not part of this architecture ({} such tensors)",
                extra.len()
            ),
        ));
    }
    Ok(out)
}
