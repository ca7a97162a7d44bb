//! Path nodes (SPEC section 3): the 2 m points of each path actor's transmitted path, with
//! pre/suc edges along the path at dilations 1, 2, 4, 8. Paths of different actors never connect.

use super::dilate::{dilations, Csr};
use super::edges::Edges;
use super::scene_graph::Paths;
use crate::coop::path::resample_path;

/// Number of path pre/suc dilation levels: 1, 2, 4, 8.
pub const PATH_DILATIONS: usize = 4;

/// Builds the path graph. `owners` lists, in actor order, each path actor with `p(0)` (its
/// step-19 position) and its re-timed future `q(1..=H)`, local frame, f64 metres.
pub fn build_paths<'a>(owners: impl Iterator<Item = (usize, [f64; 2], &'a [[f64; 2]])>) -> Paths {
    let mut g = Paths::default();
    let (mut pre, mut suc) = (Vec::new(), Vec::new());
    let mut polyline = Vec::new();
    for (actor, p0, q) in owners {
        polyline.clear();
        polyline.push(p0);
        polyline.extend_from_slice(q);
        let points = resample_path(&polyline);
        let first = g.pos.len() as u32;
        for (i, &p) in points.iter().enumerate() {
            let v = if points.len() == 1 {
                [p[0] - p0[0], p[1] - p0[1]]
            } else if i + 1 < points.len() {
                [points[i + 1][0] - p[0], points[i + 1][1] - p[1]]
            } else {
                [p[0] - points[i - 1][0], p[1] - points[i - 1][1]]
            };
            g.pos.push([p[0] as f32, p[1] as f32]);
            g.vec.push([v[0] as f32, v[1] as f32]);
            g.owner.push(actor as i64);
        }
        for u in first..g.pos.len() as u32 - 1 {
            pre.push((u + 1, u));
            suc.push((u, u + 1));
        }
    }
    let n = g.pos.len();
    let to_edges = |adj: Vec<Csr>| adj.iter().map(Edges::from_csr).collect();
    g.pre = to_edges(dilations(Csr::from_pairs(n, pre), PATH_DILATIONS));
    g.suc = to_edges(dilations(Csr::from_pairs(n, suc), PATH_DILATIONS));
    g
}
