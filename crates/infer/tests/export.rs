//! Opening exports: the bundled default weights, and every named error on damaged copies.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use infer::architecture::A2aReads;
use infer::export::Export;
use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};

mod common;
use common::FIXTURES;

fn bundled() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/small-synth-v2")
}

#[test]
fn the_bundled_export_opens_and_lists_what_the_exporter_listed() {
    let export = Export::open(bundled()).unwrap();
    let a = &export.architecture;
    assert_eq!((a.d, a.heads, a.head_dim, a.head_width), (32, 2, 16, 512));
    assert_eq!(a.parameter_count(), 450_398);
    // The exporter's own listing (model.json "tensors") is an independent record of the PyTorch
    // module: the Rust derivation from SPEC 4 must hold the same names and shapes (compared
    // sorted: serde_json's map does not keep the file's order).
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(bundled().join("model.json")).unwrap())
            .unwrap();
    let listed: Vec<(String, Vec<usize>)> = json["tensors"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| {
            let shape = v["shape"].as_array().unwrap();
            (
                k.clone(),
                shape.iter().map(|s| s.as_u64().unwrap() as usize).collect(),
            )
        })
        .collect();
    let mut derived: Vec<(String, Vec<usize>)> = export
        .tensors()
        .map(|t| (t.name.clone(), t.shape.clone()))
        .collect();
    let mut listed = listed;
    derived.sort();
    listed.sort();
    assert_eq!(derived.len(), listed.len());
    assert!(
        derived == listed,
        "the derived tensors differ from model.json's listing"
    );
    let bias = export.tensor("head.2.bias").unwrap();
    assert!(
        matches!(bias, std::borrow::Cow::Borrowed(_)),
        "mapped, not copied"
    );
    assert_eq!(bias.len(), 6 * 30 * 2 + 6);
    assert!(bias.iter().all(|v| v.is_finite()));
    assert!(export
        .tensor("no.such.weight")
        .unwrap_err()
        .to_string()
        .contains("no.such.weight"));
}

/// A copy of the bundled export in a temporary folder.
fn copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in ["model.json", "model.safetensors"] {
        std::fs::copy(bundled().join(f), dir.path().join(f)).unwrap();
    }
    dir
}

fn edit_json(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let path = dir.join("model.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
}

/// Records the weights file's current size and sha256 in model.json, as the exporter would.
fn record_weights(dir: &Path) {
    let bytes = std::fs::read(dir.join("model.safetensors")).unwrap();
    edit_json(dir, |v| {
        v["weights"]["bytes"] = bytes.len().into();
        v["weights"]["sha256"] = infer::export::sha256_hex(&bytes).into();
    });
}

/// Rewrites the weights with `f` applied to (name -> (dtype, shape, bytes)), and records the new
/// size and sha256 in model.json so that only the tensor check can fail.
fn edit_weights(dir: &Path, f: impl FnOnce(&mut HashMap<String, (Dtype, Vec<usize>, Vec<u8>)>)) {
    let bytes = std::fs::read(dir.join("model.safetensors")).unwrap();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let mut tensors: HashMap<String, (Dtype, Vec<usize>, Vec<u8>)> = st
        .tensors()
        .into_iter()
        .map(|(n, v)| (n, (v.dtype(), v.shape().to_vec(), v.data().to_vec())))
        .collect();
    f(&mut tensors);
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, (dt, shape, data))| {
            (
                n.clone(),
                TensorView::new(*dt, shape.clone(), data).unwrap(),
            )
        })
        .collect();
    let out = safetensors::serialize(views, None).unwrap();
    std::fs::write(dir.join("model.safetensors"), &out).unwrap();
    record_weights(dir);
}

fn open_err(dir: &Path) -> String {
    match Export::open(dir) {
        Ok(_) => panic!("a damaged export opened"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_files_name_the_file() {
    let dir = copy();
    std::fs::remove_file(dir.path().join("model.safetensors")).unwrap();
    assert!(open_err(dir.path()).contains("model.safetensors"));
    std::fs::remove_file(dir.path().join("model.json")).unwrap();
    assert!(open_err(dir.path()).contains("model.json"));
}

#[test]
fn format_and_version_errors() {
    let dir = copy();
    edit_json(dir.path(), |v| v["format_version"] = 3.into());
    let e = open_err(dir.path());
    assert!(
        e.contains("model.json") && e.contains("unsupported format_version 3"),
        "{e}"
    );
    edit_json(dir.path(), |v| v["format_version"] = 2.into());
    edit_json(dir.path(), |v| v["format"] = "other".into());
    assert!(open_err(dir.path()).contains("format is Some(\"other\")"));
    std::fs::write(dir.path().join("model.json"), "{ not json").unwrap();
    assert!(open_err(dir.path()).contains("not JSON"));
}

#[test]
fn version_1_exports_read_a2a_at_the_module_entry() {
    // The bundled export is version 1, which predates `a2a_reads`: every such export trained
    // A2A over its entry's actors. Version 2 states the reading; version 1 may not.
    let dir = copy();
    let arch = Export::open(dir.path()).unwrap().architecture;
    assert_eq!(arch.a2a_reads, A2aReads::ModuleEntry);
    edit_json(dir.path(), |v| v["format_version"] = 2.into());
    assert!(open_err(dir.path()).contains("missing field `a2a_reads`"));
    edit_json(dir.path(), |v| {
        v["architecture"]["a2a_reads"] = "previous_layer".into()
    });
    let arch = Export::open(dir.path()).unwrap().architecture;
    assert_eq!(arch.a2a_reads, A2aReads::PreviousLayer);
    edit_json(dir.path(), |v| v["format_version"] = 1.into());
    let e = open_err(dir.path());
    assert!(
        e.contains("format_version 1 has no architecture.a2a_reads"),
        "{e}"
    );
    edit_json(dir.path(), |v| {
        v["format_version"] = 2.into();
        v["architecture"]["a2a_reads"] = "frozen".into();
    });
    assert!(open_err(dir.path()).contains("unknown variant `frozen`"));
}

#[test]
fn truncated_weights_are_named() {
    let dir = copy();
    let path = dir.path().join("model.safetensors");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 100]).unwrap();
    let e = open_err(dir.path());
    assert!(
        e.contains("model.safetensors") && e.contains("truncated"),
        "{e}"
    );
    // The recorded size and checksum edited to match: the safetensors parser catches it.
    record_weights(dir.path());
    assert!(open_err(dir.path()).contains("not a valid safetensors file"));
}

#[test]
fn changed_weight_bytes_under_a_stale_checksum_are_refused() {
    // One bit of the last weight flipped: same size, valid safetensors, different model. The
    // Python loader refuses it by the sha256 model.json records; so must this one.
    let dir = copy();
    let path = dir.path().join("model.safetensors");
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x01;
    std::fs::write(&path, &bytes).unwrap();
    SafeTensors::deserialize(&bytes).expect("still a valid safetensors file");
    let e = open_err(dir.path());
    assert!(
        e.contains("model.safetensors") && e.contains("sha256") && e.contains("differs"),
        "{e}"
    );
    // The same bytes with their checksum recorded open.
    record_weights(dir.path());
    Export::open(dir.path()).unwrap();
    // A model.json without a checksum is not this format.
    edit_json(dir.path(), |v| {
        v["weights"].as_object_mut().unwrap().remove("sha256");
    });
    assert!(open_err(dir.path()).contains("sha256"));
}

#[test]
fn absurd_architecture_sizes_are_refused_before_allocating() {
    // Each of these once made the loader allocate until the process aborted (or overflow).
    for (field, value) in [
        ("lane_layers", serde_json::json!(1u64 << 40)),
        ("fusion_layers", serde_json::json!(1_000_000_000)),
        ("head_width", serde_json::json!(1u64 << 50)),
        ("modes", serde_json::json!(100_000)),
        ("d", serde_json::json!(1u64 << 33)),
        ("tcn_dilations", serde_json::json!([1, 1u64 << 40, 9])),
    ] {
        let dir = copy();
        edit_json(dir.path(), |v| v["architecture"][field] = value.clone());
        let e = open_err(dir.path());
        assert!(
            e.contains(&format!("architecture field {field}: ")) && e.contains("outside"),
            "{field}: {e}"
        );
    }
}

#[test]
fn tensor_mismatches_name_the_first_tensor() {
    let dir = copy();
    edit_weights(dir.path(), |t| {
        t.remove("l2p.att.0.att");
    });
    let e = open_err(dir.path());
    assert!(e.contains("tensor l2p.att.0.att: missing"), "{e}");

    let dir = copy();
    edit_weights(dir.path(), |t| {
        let (_, shape, data) = t.get_mut("head.0.bias").unwrap();
        *shape = vec![511];
        data.truncate(511 * 4);
    });
    assert!(open_err(dir.path()).contains("tensor head.0.bias: shape [511], expected [512]"));

    let dir = copy();
    edit_weights(dir.path(), |t| {
        let (dt, _, data) = t.get_mut("head.0.bias").unwrap();
        *dt = Dtype::F64;
        let doubled: Vec<u8> = data.chunks(4).flat_map(|_| 0f64.to_le_bytes()).collect();
        *data = doubled;
    });
    assert!(open_err(dir.path()).contains("tensor head.0.bias: dtype F64, expected F32"));

    let dir = copy();
    edit_weights(dir.path(), |t| {
        t.insert("zz.extra".into(), (Dtype::F32, vec![1], vec![0; 4]));
    });
    assert!(open_err(dir.path()).contains("tensor zz.extra: not part of this architecture"));

    // An architecture that does not fit the weights: the first tensor in state-dict order.
    let dir = copy();
    edit_json(dir.path(), |v| {
        v["architecture"]["d"] = 64.into();
        v["architecture"]["head_dim"] = 32.into();
    });
    let e = open_err(dir.path());
    assert!(
        e.contains("tensor tcn.convs.0.weight: shape [16, 3, 3], expected [32, 3, 3]"),
        "{e}"
    );
    edit_json(dir.path(), |v| v["architecture"]["heads"] = 3.into());
    assert!(open_err(dir.path()).contains("architecture field heads"));
}

#[test]
fn rust_written_exports_open_and_round_trip() {
    use infer::architecture::Architecture;
    use infer::write_export::{random_tensors, write_export};
    let tmp = tempfile::tempdir().unwrap();
    // The fixture network written again from Rust predicts the same bits.
    let tiny = Export::open(format!("{FIXTURES}/tiny")).unwrap();
    let tensors: Vec<(String, Vec<f32>)> = tiny
        .tensors()
        .map(|t| (t.name.clone(), tiny.tensor(&t.name).unwrap().into_owned()))
        .collect();
    write_export(&tmp.path().join("tiny"), &tiny.architecture, &tensors).unwrap();
    let again = Export::open(tmp.path().join("tiny")).unwrap();
    assert_eq!(again.architecture, tiny.architecture);
    for (name, values) in &tensors {
        assert_eq!(
            again.tensor(name).unwrap().as_ref(),
            values.as_slice(),
            "{name}"
        );
        assert!(
            again.weights(name).unwrap().is_mapped(),
            "{name} read in place"
        );
    }
    // Random paper-size weights: every tensor, PyTorch's init bounds.
    let paper = Architecture::paper(false);
    let random = random_tensors(&paper, 1);
    assert_eq!(
        random.iter().map(|(_, v)| v.len()).sum::<usize>(),
        17_850_606
    );
    let (_, w) = random.iter().find(|(n, _)| n == "head.0.weight").unwrap();
    assert!(w.iter().all(|v| v.abs() <= 1.0 / 16.0) && w.iter().any(|v| v.abs() > 0.05));
    write_export(&tmp.path().join("paper"), &paper, &random).unwrap();
    assert_eq!(
        Export::open(tmp.path().join("paper")).unwrap().architecture,
        paper
    );
    // Missing or misshapen tensors are named.
    let err = write_export(&tmp.path().join("x"), &paper, &random[1..]).unwrap_err();
    assert!(err.to_string().contains("tcn.convs.0.weight"), "{err}");
}
