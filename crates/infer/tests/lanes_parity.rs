//! The lane encoder and MapNet against PyTorch: `tests/fixtures/tiny/` (a `tiny` network with
//! random weights) and `tests/fixtures/lanes_tiny.safetensors` (a real scene's lane inputs and
//! PyTorch's outputs), written by `tools/infer_fixtures.py`.

use infer::encoder::NodeEncoder;
use infer::export::Export;
use infer::lane_conv::{LaneConvBlock, LaneConvScratch, Relations};
use safetensors::SafeTensors;

mod common;
use common::{assert_close, f32s, i64s, read_fixture, FIXTURES};

#[test]
fn lane_encoder_and_mapnet_match_pytorch_within_1e_4_relative() {
    let export = Export::open(format!("{FIXTURES}/tiny")).unwrap();
    let bytes = read_fixture("lanes_tiny.safetensors");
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
        .map(|r| i64s(&st, &format!("input.lane_{r}")).1)
        .collect();
    assert!(
        edges[0].len() > 100 && edges[12].len() > 10,
        "pre0 and left have edges"
    );
    let refs: Vec<&[i64]> = edges.iter().map(|e| e.as_slice()).collect();
    let relations = Relations::new(&refs, n).unwrap();
    let mapnet = LaneConvBlock::from_export(&export, "mapnet", &names, arch.lane_layers).unwrap();
    // MapNet runs on PyTorch's encoder output, so that this compares MapNet alone.
    let mut scratch = LaneConvScratch::default();
    let mut x = f32s(&st, "output.lane_enc").1;
    mapnet.apply(&mut x, &relations, &mut scratch).unwrap();
    assert_close(&x, &f32s(&st, "output.mapnet").1, "mapnet");
    // Reused buffers give the same bits.
    let mut again = f32s(&st, "output.lane_enc").1;
    mapnet.apply(&mut again, &relations, &mut scratch).unwrap();
    assert_eq!(again, x);

    // Bad edges are named, never a panic.
    let bad: Vec<i64> = vec![0, n as i64, 1, 2];
    let mut refs_bad = refs.clone();
    refs_bad[0] = &bad;
    assert!(Relations::new(&refs_bad, n)
        .unwrap_err()
        .to_string()
        .contains("edges"));
    assert!(mapnet
        .apply(&mut x[..10].to_vec(), &relations, &mut scratch)
        .is_err());
}
