//! Reading the parity fixtures and comparing with PyTorch's outputs.

#![allow(dead_code)] // each test binary uses part of this

use std::collections::HashMap;

use graph_build::graph::arrays::{Array, Data};
use graph_build::SceneGraph;
use safetensors::{Dtype, SafeTensors};

/// The fixture folder.
pub const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

/// A fixture file's bytes, or a panic saying how to make it.
pub fn read_fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{FIXTURES}/{name}"))
        .unwrap_or_else(|e| panic!("tests/fixtures/{name}: {e}; run tools/infer_fixtures.py"))
}

fn values<T>(
    st: &SafeTensors<'_>,
    name: &str,
    size: usize,
    decode: fn(&[u8]) -> T,
) -> (Vec<usize>, Vec<T>) {
    let v = st
        .tensor(name)
        .unwrap_or_else(|_| panic!("fixture lacks {name}"));
    (
        v.shape().to_vec(),
        v.data().chunks_exact(size).map(decode).collect(),
    )
}

/// Shape and values of an f32 tensor.
pub fn f32s(st: &SafeTensors<'_>, name: &str) -> (Vec<usize>, Vec<f32>) {
    values(st, name, 4, |b| f32::from_le_bytes(b.try_into().unwrap()))
}

/// Shape and values of an i64 tensor.
pub fn i64s(st: &SafeTensors<'_>, name: &str) -> (Vec<usize>, Vec<i64>) {
    values(st, name, 8, |b| i64::from_le_bytes(b.try_into().unwrap()))
}

/// SPEC 6 parity: every element within 1e-4 relative (values under 1 % of the largest are
/// compared against 1e-4 of that 1 %).
pub fn assert_close(got: &[f32], want: &[f32], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0f32, |m, v| m.max(v.abs()));
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= 1e-4 * b.abs().max(1e-2 * scale),
            "{what} element {i}: rust {a}, torch {b}"
        );
    }
}

/// Case `case`'s graph, from its arrays and the string arrays in the metadata.
pub fn case_graph(st: &SafeTensors<'_>, meta: &HashMap<String, String>, case: &str) -> SceneGraph {
    let prefix = format!("in.{case}.");
    let mut arrays = Vec::new();
    for (name, view) in st.tensors() {
        let Some(short) = name.strip_prefix(&prefix) else {
            continue;
        };
        let bytes = view.data();
        let data = match view.dtype() {
            Dtype::F32 => Data::F32(
                bytes
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect(),
            ),
            Dtype::I64 => Data::I64(
                bytes
                    .chunks_exact(8)
                    .map(|b| i64::from_le_bytes(b.try_into().unwrap()))
                    .collect(),
            ),
            Dtype::U8 => Data::U8(bytes.to_vec()),
            Dtype::BOOL => Data::Bool(bytes.iter().map(|&b| b != 0).collect()),
            other => panic!("{name}: dtype {other:?}"),
        };
        arrays.push(Array {
            name: short.to_string(),
            shape: view.shape().to_vec(),
            data,
        });
    }
    for name in ["scene_name", "city", "actor_ids"] {
        let json = &meta[&format!("{prefix}{name}")];
        let (shape, values) = match serde_json::from_str::<serde_json::Value>(json).unwrap() {
            serde_json::Value::String(s) => (vec![], vec![s]),
            serde_json::Value::Array(v) => (
                vec![v.len()],
                v.into_iter()
                    .map(|s| s.as_str().unwrap().to_string())
                    .collect(),
            ),
            other => panic!("{name}: {other}"),
        };
        arrays.push(Array {
            name: name.to_string(),
            shape,
            data: Data::Str(values),
        });
    }
    SceneGraph::from_arrays(arrays).unwrap_or_else(|e| panic!("case {case}: {e}"))
}
