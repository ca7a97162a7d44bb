//! Lane graph (hand-computed).

use super::*;

#[test]
fn hand_lane_graph() {
    use graph_build::graph::lanes::build_lane_graph;
    let map = hand_map();
    let scene = read_scene(&fixtures().join("hand/forecasting/hand.csv")).unwrap();
    let frame = normalize(&scene).unwrap().frame;
    let crop = map.crop(&frame);
    let g = build_lane_graph(&map, &frame, &crop);
    // Lanes 100 (nodes 0, 1), 101 (2, 3), 102 (4, 5), 110 (6), 301 (7, 8).
    assert_eq!(g.num_nodes(), 9);
    assert_eq!(g.lane_of_node, [0, 0, 1, 1, 2, 2, 3, 4, 4]);
    assert_eq!(g.ctr[0], [5.0, 0.0]);
    assert_eq!(g.vec[4], [5.0, 2.0]);
    assert_eq!(g.ctr[5], [26.0, 4.5]);
    assert_eq!(g.turn[4], [1.0, 0.0]);
    assert_eq!(
        (g.control[4], g.intersect[4], g.control[0]),
        (1.0, 1.0, 0.0)
    );
    // pre (u <- v): along lanes, plus 101's and 102's first nodes from 100's last node.
    let pre: Vec<(u32, u32)> = g.pre[0].pairs().collect();
    assert_eq!(pre, [(1, 0), (2, 1), (3, 2), (4, 1), (5, 4), (8, 7)]);
    let suc: Vec<(u32, u32)> = g.suc[0].pairs().collect();
    assert_eq!(suc, [(0, 1), (1, 2), (1, 4), (2, 3), (4, 5), (7, 8)]);
    // Two steps back: 3 <- 1, 5 <- 1, 2 <- 0, 4 <- 0.
    assert_eq!(
        g.pre[1].pairs().collect::<Vec<_>>(),
        [(2, 0), (3, 1), (4, 0), (5, 1)]
    );
    assert_eq!(g.pre.len(), 6);
    assert_eq!(g.pre[5].pairs().count(), 0);

    // A crop with no lane builds an empty graph.
    let empty = build_lane_graph(&map, &frame, &[]);
    assert_eq!(empty.num_nodes(), 0);
    assert!(empty.pre.iter().all(|m| m.pairs().count() == 0));
}
