//! Left/right lane edges by LaneGCN's rule (SPEC section 3).
//!
//! For a node `u` of lane `i` whose left (right) neighbour lane `j` is cropped, the candidate
//! nodes are the nodes of `j` and of `j`'s cropped predecessors and successors. The edge `u <- v`
//! goes to the nearest candidate `v` (the lowest node index on ties), kept when the distance is
//! below 6 m and the headings of the two segments differ by less than pi/4. Each node has at most
//! one left and one right edge; these edges are never dilated.
//!
//! Arithmetic follows LaneGCN's float32 tensors: distances are `sqrt(dx^2 + dy^2)` over the f32
//! centres, headings `atan2` of the f32 segment vectors, and the constants are f32.

use super::dilate::Csr;
use crate::map::{cropped_index, LaneMap, NO_LANE};

/// Left/right search distance, metres (strict `<`; the paper's "6 m for L2L").
pub const CROSS_DIST_M: f32 = 6.0;
/// Largest heading difference of a left/right edge, radians (strict `<`).
pub const CROSS_HEADING_RAD: f32 = 0.25 * std::f32::consts::PI;

/// Which neighbour a search follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The map's `l_neighbor_id`.
    Left,
    /// The map's `r_neighbor_id`.
    Right,
}

/// The left or right edges of lane nodes, as a CSR with at most one column per row.
///
/// `lanes` are the cropped map lanes, ascending; the nodes of `lanes[i]` are
/// `first_node[i]..first_node[i + 1]`, with segment midpoints `ctr` and vectors `vec` (the
/// fields of [`super::lanes::LaneGraph`]).
pub fn side_edges(
    map: &LaneMap,
    lanes: &[u32],
    first_node: &[u32],
    ctr: &[[f32; 2]],
    vec: &[[f32; 2]],
    side: Side,
) -> Csr {
    debug_assert_eq!(first_node.len(), lanes.len() + 1);
    let cropped = |lane: u32| cropped_index(lanes, lane).map(|i| i as u32);
    let n = ctr.len();
    let mut pairs = Vec::new();
    let mut region: Vec<u32> = Vec::new();
    for (i, &lane) in lanes.iter().enumerate() {
        let nbr = match side {
            Side::Left => map.left[lane as usize],
            Side::Right => map.right[lane as usize],
        };
        if nbr == NO_LANE {
            continue;
        }
        let Some(j) = cropped(nbr) else { continue };
        // The neighbour lane and its cropped predecessors and successors, ascending, so that
        // scanning their nodes visits node indices in ascending order (first minimum wins).
        region.clear();
        region.push(j);
        let nbr_lane = lanes[j as usize] as usize;
        for &k in map
            .predecessors_of(nbr_lane)
            .iter()
            .chain(map.successors_of(nbr_lane))
        {
            region.extend(cropped(k));
        }
        region.sort_unstable();
        region.dedup();
        for u in first_node[i]..first_node[i + 1] {
            let cu = ctr[u as usize];
            let mut best = (f32::INFINITY, u32::MAX);
            for &r in &region {
                for v in first_node[r as usize]..first_node[r as usize + 1] {
                    let cv = ctr[v as usize];
                    let (dx, dy) = (cu[0] - cv[0], cu[1] - cv[1]);
                    let d = (dx * dx + dy * dy).sqrt();
                    if d < best.0 {
                        best = (d, v);
                    }
                }
            }
            let (d, v) = best;
            if d < CROSS_DIST_M
                && heading_difference(vec[u as usize], vec[v as usize]) < CROSS_HEADING_RAD
            {
                pairs.push((u, v));
            }
        }
    }
    Csr::from_pairs(n, pairs)
}

/// The absolute difference of two segment headings folded into `[0, pi]`, f32 as LaneGCN does it:
/// `|t1 - t2|`, and `|dt - 2 pi|` where that exceeds pi.
fn heading_difference(a: [f32; 2], b: [f32; 2]) -> f32 {
    let pi = std::f32::consts::PI;
    let dt = (a[1].atan2(a[0]) - b[1].atan2(b[0])).abs();
    if dt > pi {
        (dt - 2.0 * pi).abs()
    } else {
        dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_difference_folds() {
        let d = heading_difference([1.0, 0.0], [0.0, 1.0]);
        assert!((d - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        // 170 deg and -170 deg differ by 20 deg, not 340.
        let (a, b) = (170f32.to_radians(), (-170f32).to_radians());
        let d = heading_difference([a.cos(), a.sin()], [b.cos(), b.sin()]);
        assert!((d - 20f32.to_radians()).abs() < 1e-5, "{d}");
    }
}
