//! Lane nodes and their pre/suc edges, exactly as LaneGCN builds them (SPEC section 3): one node
//! per centerline segment of each cropped lane, `ctr` = segment midpoint, `vec` = segment vector,
//! both computed in f64 on the rotated centerline and stored as f32.

use super::dilate::{dilations, Csr};
use super::left_right::{side_edges, Side};
use crate::frame::Frame;
use crate::map::{cropped_index, LaneMap, TurnDirection};

/// Number of pre/suc dilation levels: 1, 2, 4, 8, 16, 32.
pub const LANE_DILATIONS: usize = 6;

/// The lane graph of one scene, struct of arrays over lane nodes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaneGraph {
    /// Map lane index of each cropped lane, ascending (crop order).
    pub lanes: Vec<u32>,
    /// Nodes of cropped lane `i` are `first_node[i]..first_node[i + 1]` (length `lanes + 1`).
    pub first_node: Vec<u32>,
    /// Cropped-lane index (into `lanes`) of each node.
    pub lane_of_node: Vec<u32>,
    /// Segment midpoint, local frame, metres.
    pub ctr: Vec<[f32; 2]>,
    /// Segment vector (end - start), local frame, metres.
    pub vec: Vec<[f32; 2]>,
    /// Turn one-hot `[left, right]`.
    pub turn: Vec<[f32; 2]>,
    /// `has_traffic_control` as 0/1.
    pub control: Vec<f32>,
    /// `is_intersection` as 0/1.
    pub intersect: Vec<f32>,
    /// pre edges (u receives from its previous node v), dilation `2^k` at index `k`.
    pub pre: Vec<Csr>,
    /// suc edges (u receives from its next node v), dilation `2^k` at index `k`.
    pub suc: Vec<Csr>,
    /// Left edges: `u` receives from the nearest node `v` of its left neighbourhood (at most one).
    pub left: Csr,
    /// Right edges, likewise.
    pub right: Csr,
}

impl LaneGraph {
    /// Number of lane nodes.
    pub fn num_nodes(&self) -> usize {
        self.ctr.len()
    }

    /// The cropped index (into `lanes`) of a map lane, if it is cropped.
    pub fn cropped_index(&self, map_lane: u32) -> Option<usize> {
        cropped_index(&self.lanes, map_lane)
    }
}

/// Builds the lane nodes, dilated pre/suc edges and left/right edges for the cropped `lanes`
/// (map indices, ascending, as [`LaneMap::crop`] returns them). Edges cross into
/// predecessor/successor lanes only when those are cropped too. An empty crop gives an empty
/// graph.
pub fn build_lane_graph(map: &LaneMap, frame: &Frame, lanes: &[u32]) -> LaneGraph {
    debug_assert!(
        lanes.windows(2).all(|w| w[0] < w[1]),
        "lanes must be ascending"
    );
    let mut g = LaneGraph {
        lanes: lanes.to_vec(),
        ..LaneGraph::default()
    };
    let mut first_node = Vec::with_capacity(lanes.len() + 1);
    for (i, &lane) in lanes.iter().enumerate() {
        first_node.push(g.ctr.len() as u32);
        let local: Vec<[f64; 2]> = map
            .centerline(lane as usize)
            .iter()
            .map(|&p| frame.to_local_f64(p))
            .collect();
        let turn = match map.turn[lane as usize] {
            TurnDirection::Left => [1.0, 0.0],
            TurnDirection::Right => [0.0, 1.0],
            TurnDirection::None => [0.0, 0.0],
        };
        for w in local.windows(2) {
            let (a, b) = (w[0], w[1]);
            g.ctr
                .push([((a[0] + b[0]) / 2.0) as f32, ((a[1] + b[1]) / 2.0) as f32]);
            g.vec.push([(b[0] - a[0]) as f32, (b[1] - a[1]) as f32]);
            g.turn.push(turn);
            g.control
                .push(map.has_traffic_control[lane as usize] as u8 as f32);
            g.intersect
                .push(map.is_intersection[lane as usize] as u8 as f32);
            g.lane_of_node.push(i as u32);
        }
    }
    first_node.push(g.ctr.len() as u32);
    let n = g.ctr.len();

    let (mut pre, mut suc) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (i, &lane) in lanes.iter().enumerate() {
        let (first, last) = (first_node[i], first_node[i + 1] - 1);
        for u in first..last {
            pre.push((u + 1, u));
            suc.push((u, u + 1));
        }
        for j in map.predecessors_of(lane as usize) {
            if let Some(j) = cropped_index(lanes, *j) {
                pre.push((first, first_node[j + 1] - 1));
            }
        }
        for j in map.successors_of(lane as usize) {
            if let Some(j) = cropped_index(lanes, *j) {
                suc.push((last, first_node[j]));
            }
        }
    }
    g.pre = dilations(Csr::from_pairs(n, pre), LANE_DILATIONS);
    g.suc = dilations(Csr::from_pairs(n, suc), LANE_DILATIONS);
    g.left = side_edges(map, lanes, &first_node, &g.ctr, &g.vec, Side::Left);
    g.right = side_edges(map, lanes, &first_node, &g.ctr, &g.vec, Side::Right);
    g.first_node = first_node;
    g
}
