//! Reading the parity fixtures and comparing with PyTorch's outputs.

#![allow(dead_code)] // each test binary uses part of this

use safetensors::SafeTensors;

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
