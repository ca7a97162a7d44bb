//! The lane encoder and MapNet against PyTorch: `tests/fixtures/tiny/` (a `tiny` network with
//! random weights) and `tests/fixtures/lanes_tiny.safetensors` (a real scene's lane inputs and
//! PyTorch's outputs), written by `tools/infer_fixtures.py`.

use infer::encoder::NodeEncoder;
use infer::export::Export;
use infer::lane_conv::{LaneConvBlock, Relations};
use safetensors::SafeTensors;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

fn values<T: Copy>(
    st: &SafeTensors<'_>,
    name: &str,
    decode: fn(&[u8]) -> T,
    size: usize,
) -> (Vec<usize>, Vec<T>) {
    let v = st
        .tensor(name)
        .unwrap_or_else(|_| panic!("fixture lacks {name}"));
    (
        v.shape().to_vec(),
        v.data().chunks_exact(size).map(decode).collect(),
    )
}

fn f32s(st: &SafeTensors<'_>, name: &str) -> (Vec<usize>, Vec<f32>) {
    values(st, name, |b| f32::from_le_bytes(b.try_into().unwrap()), 4)
}

fn assert_close(got: &[f32], want: &[f32], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0f32, |m, v| m.max(v.abs()));
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= 1e-4 * b.abs().max(1e-2 * scale),
            "{what} element {i}: rust {a}, torch {b}"
        );
    }
}

#[test]
fn lane_encoder_and_mapnet_match_pytorch_within_1e_4_relative() {
    let export = Export::open(format!("{FIXTURES}/tiny")).unwrap();
    let bytes = std::fs::read(format!("{FIXTURES}/lanes_tiny.safetensors")).unwrap();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let (shape, pos) = f32s(&st, "input.lane_pos");
    let n = shape[0];
    let (_, feat) = f32s(&st, "input.lane_feat");

    let encoder = NodeEncoder::from_export(&export, "lane_enc", 2, 6).unwrap();
    let (mut x, mut scratch) = (Vec::new(), Vec::new());
    encoder.apply(&pos, &feat, &mut x, &mut scratch).unwrap();
    assert_close(&x, &f32s(&st, "output.lane_enc").1, "lane_enc");

    let arch = &export.architecture;
    let names = arch.lane_relations();
    let edges: Vec<Vec<i64>> = names
        .iter()
        .map(|r| {
            values(
                &st,
                &format!("input.lane_{r}"),
                |b| i64::from_le_bytes(b.try_into().unwrap()),
                8,
            )
            .1
        })
        .collect();
    assert!(
        edges[0].len() > 100 && edges[12].len() > 10,
        "pre0 and left have edges"
    );
    let refs: Vec<&[i64]> = edges.iter().map(|e| e.as_slice()).collect();
    let relations = Relations::new(&refs, n).unwrap();
    let mapnet = LaneConvBlock::from_export(&export, "mapnet", &names, arch.lane_layers).unwrap();
    // MapNet runs on PyTorch's encoder output, so that this compares MapNet alone.
    let mut x = f32s(&st, "output.lane_enc").1;
    mapnet.apply(&mut x, &relations).unwrap();
    assert_close(&x, &f32s(&st, "output.mapnet").1, "mapnet");

    // Bad edges are named, never a panic.
    let bad: Vec<i64> = vec![0, n as i64, 1, 2];
    let mut refs_bad = refs.clone();
    refs_bad[0] = &bad;
    assert!(Relations::new(&refs_bad, n)
        .unwrap_err()
        .to_string()
        .contains("edges"));
    assert!(mapnet.apply(&mut x[..10].to_vec(), &relations).is_err());
}
