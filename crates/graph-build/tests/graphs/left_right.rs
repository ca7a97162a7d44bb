//! Left/right (hand-computed).

use super::*;

fn lane(
    id: u64,
    pts: &[[f64; 2]],
    left: Option<u64>,
    right: Option<u64>,
    pre: &[u64],
    suc: &[u64],
) -> LaneRecord {
    LaneRecord {
        id,
        centerline_m: pts.to_vec(),
        turn: TurnDirection::None,
        has_traffic_control: false,
        is_intersection: false,
        left,
        right,
        predecessors: pre.to_vec(),
        successors: suc.to_vec(),
    }
}

/// A crafted map, local frame = city frame (origin 0, theta 0). Node numbers in comments.
fn crafted_map() -> LaneMap {
    let t44 = 44f64.to_radians().tan() * 4.0;
    let t46 = 46f64.to_radians().tan() * 4.0;
    let lanes = [
        // 1: nodes 0 (5, 0), 1 (15, 0). Left: lane 2 and its successor 3. Right: lane 4,
        // which runs the other way.
        lane(
            1,
            &[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]],
            Some(2),
            Some(4),
            &[],
            &[],
        ),
        // 2: node 2 (5, 3.5). Its right neighbour is lane 1.
        lane(2, &[[0.0, 3.5], [10.0, 3.5]], None, Some(1), &[], &[3]),
        // 3: node 3 (15, 3.5).
        lane(3, &[[10.0, 3.5], [20.0, 3.5]], None, None, &[2], &[]),
        // 4: nodes 4 (15, -3.5), 5 (5, -3.5), heading pi.
        lane(
            4,
            &[[20.0, -3.5], [10.0, -3.5], [0.0, -3.5]],
            None,
            None,
            &[],
            &[],
        ),
        // 6: node 6 (5, 10); left lane 7 turns 44 degrees: kept.
        lane(6, &[[0.0, 10.0], [10.0, 10.0]], Some(7), None, &[], &[]),
        // 7: node 7 (2, 12 + t44 / 2).
        lane(7, &[[0.0, 12.0], [4.0, 12.0 + t44]], None, None, &[], &[]),
        // 8: node 8 (5, 20); left lane 9 turns 46 degrees: rejected.
        lane(8, &[[0.0, 20.0], [10.0, 20.0]], Some(9), None, &[], &[]),
        // 9: node 9.
        lane(9, &[[0.0, 22.0], [4.0, 22.0 + t46]], None, None, &[], &[]),
        // 10: node 10 (105, 0); left lane 11 (node 11 at (105, 3)) and 11's successor 12 (node
        // 12 at (105, -3)) tie at 3 m: the lower node index wins.
        lane(10, &[[100.0, 0.0], [110.0, 0.0]], Some(11), None, &[], &[]),
        lane(11, &[[100.0, 3.0], [110.0, 3.0]], None, None, &[], &[12]),
        lane(12, &[[100.0, -3.0], [110.0, -3.0]], None, None, &[11], &[]),
        // 13: node 13 (5, 40); left lane 14 at 6 m exactly: not below 6 m, rejected.
        lane(13, &[[0.0, 40.0], [10.0, 40.0]], Some(14), None, &[], &[]),
        lane(14, &[[0.0, 46.0], [10.0, 46.0]], None, None, &[], &[]),
    ];
    LaneMap::from_lanes(City("CRF".into()), PathBuf::from("crafted.xml"), &lanes)
}

#[test]
fn left_right_rule_on_a_crafted_map() {
    let map = crafted_map();
    let frame = Frame::new([0.0, 0.0], 0.0);
    let crop: Vec<u32> = (0..map.num_lanes() as u32).collect();
    let g = build_lane_graph(&map, &frame, &crop);
    assert_eq!(g.num_nodes(), 15);
    let left: Vec<(u32, u32)> = g.left.pairs().collect();
    // 0 <- 2 (3.5 m); 1 <- 3 through lane 2's successor (lane 2's own node is 10.6 m away);
    // 6 <- 7 (44 deg); 10 <- 11 (tie with 12, lower index).
    assert_eq!(left, [(0, 2), (1, 3), (6, 7), (10, 11)]);
    let right: Vec<(u32, u32)> = g.right.pairs().collect();
    // Lane 1's right neighbour runs the other way: nothing. Lane 2's right: node 0.
    assert_eq!(right, [(2, 0)]);

    // Without lane 3 in the crop, node 1 has no candidate within 6 m.
    let crop: Vec<u32> = crop.into_iter().filter(|&l| l != 2).collect();
    let g = build_lane_graph(&map, &frame, &crop);
    let left: Vec<(u32, u32)> = g.left.pairs().collect();
    assert_eq!(left[..1], [(0, 2)]);
    assert!(!left.contains(&(1, 2)), "lane 2's own node is 10.6 m away");
}
