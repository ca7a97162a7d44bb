//! Where a forward pass spends its work: each module's floating-point operations on a graph
//! ([`Model::module_flops`]), its measured time ([`profile`]), and faer's own GEMM rate for a
//! shape on this machine ([`gemm_gflops`]), the yardstick of the engine's matmuls.

use std::time::Instant;

use graph_build::graph::fusion_kinds::Fusion;
use graph_build::SceneGraph;

use crate::dense::Linear;
use crate::error::Result;
use crate::lane_conv::LayerRows;
use crate::model::{Model, Workspace};

/// One module of a forward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct ModuleCost {
    /// The trace name (`tcn`, `lane_enc`, `mapnet`, ..., `head`).
    pub name: String,
    /// Floating-point operations (a multiply-add counts 2), matmuls and aggregation.
    pub flops: u64,
    /// Of which in matmuls.
    pub matmul_flops: u64,
    /// Median time over the runs, seconds (0 from [`Model::module_flops`]).
    pub seconds: f64,
}

impl Model {
    /// The operations of each module of a forward pass of [`Model::predict`] on `graph` (lane
    /// rows pruned as it does), in forward order, counted from the shapes the engine multiplies (2 per multiply-add; an aggregation's adds and the
    /// attention's per-edge work count 1 per operation).
    pub fn module_flops(&self, graph: &SceneGraph) -> Result<Vec<ModuleCost>> {
        let plan = self.lane_plan(graph)?;
        let a = &self.architecture;
        let (d, s) = (a.d as u64, 50u64);
        let c = graph.counts();
        let (na, nl, np) = (c.actor as u64, c.lane as u64, c.path as u64);
        let mut out = Vec::new();
        let mut push = |name: &str, matmul: u64, other: u64| {
            out.push(ModuleCost {
                name: name.to_string(),
                flops: matmul + other,
                matmul_flops: matmul,
                seconds: 0.0,
            })
        };
        let widths = [3, d / 2, d, d];
        let tcn: u64 = (0..3).map(|i| 2 * widths[i + 1] * widths[i] * 3 * s).sum();
        push("tcn", na * tcn, 0);
        let encoder = |n: u64, n_feat: u64| 2 * n * d * (2 + n_feat + 2 * d);
        push("lane_enc", encoder(nl, 6), 0);
        let planned = |layers: &[LayerRows]| {
            let rows: u64 = layers.iter().map(|l| l.product_rows() as u64).sum();
            let edges: u64 = layers.iter().map(|l| l.edges() as u64).sum();
            (2 * d * d * rows, edges * d)
        };
        let (m, o) = planned(&plan.mapnet);
        push("mapnet", m, o);
        if a.uses_paths() {
            push("path_enc", encoder(np, 2), 0);
        }
        for (position, name) in a.modules.iter().enumerate() {
            match name.as_str() {
                "l2l" => {
                    let (m, o) = planned(&plan.l2l);
                    push(name, m, o)
                }
                "p2p" => {
                    let p = &graph.paths;
                    let k = a.path_dilations;
                    let sets: Vec<_> = p.pre[..k.min(p.pre.len())]
                        .iter()
                        .chain(&p.suc[..k.min(p.suc.len())])
                        .collect();
                    let used = sets.iter().filter(|e| !e.is_empty()).count() as u64;
                    let edges: u64 = sets.iter().map(|e| e.len() as u64).sum();
                    let layers = a.path_layers as u64;
                    push(
                        name,
                        layers * 2 * np * d * d * (2 + used),
                        layers * edges * d,
                    )
                }
                other => {
                    let k = Fusion::KINDS
                        .iter()
                        .position(|(n, _, _)| *n == other)
                        .expect("the architecture was checked");
                    let (_, src, dst) = Fusion::KINDS[k];
                    let set = graph.fusion.sets()[k];
                    let (ns, edge_dim) = (c.get(src) as u64, Fusion::attr_dim(src) as u64);
                    let kept: Vec<bool> = match plan.fusion_rows(position) {
                        Some(rows) => {
                            let mut kept = vec![false; c.get(dst)];
                            rows.iter().for_each(|&u| kept[u as usize] = true);
                            kept
                        }
                        None => vec![true; c.get(dst)],
                    };
                    let nd = kept.iter().filter(|&&k| k).count() as u64;
                    // lin_l over the sources with an edge, lin_r over the targets with one
                    let (mut srcs, mut tgts) = (vec![false; ns as usize], vec![false; kept.len()]);
                    let mut e = 0u64;
                    for (&s, &t) in set.sources().iter().zip(set.targets()) {
                        if kept[t as usize] {
                            (srcs[s as usize], tgts[t as usize], e) = (true, true, e + 1);
                        }
                    }
                    let count = |v: &[bool]| v.iter().filter(|&&b| b).count() as u64;
                    let attn = if e > 0 {
                        2 * d * d * (count(&srcs) + count(&tgts)) + 2 * e * edge_dim * d
                    } else {
                        0
                    };
                    let matmul = a.fusion_layers as u64 * (2 * 2 * nd * d * d + attn);
                    // per edge: the score (3 adds, LeakyReLU, multiply-add per channel), the
                    // softmax, and the weighted sum (multiply-add per channel)
                    let per_edge = a.fusion_layers as u64 * e * 7 * d;
                    push(other, matmul, per_edge)
                }
            }
        }
        let (hw, ow) = (a.head_width as u64, a.output_width() as u64);
        push("head", 2 * na * (d * hw + hw * ow), 0);
        Ok(out)
    }
}

/// [`Model::module_flops`] with each module's median time over `runs` forward passes of
/// [`Model::predict_with`] (after one warm-up), on this thread with `ws`.
pub fn profile(
    model: &Model,
    graph: &SceneGraph,
    ws: &mut Workspace,
    runs: usize,
) -> Result<Vec<ModuleCost>> {
    let mut costs = model.module_flops(graph)?;
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); costs.len()];
    for run in 0..runs.max(1) + 1 {
        let mut i = 0;
        let mut last = Instant::now();
        model.forward(
            graph,
            ws,
            &mut |_, _| {
                let now = Instant::now();
                if run > 0 && i < times.len() {
                    times[i].push((now - last).as_secs_f64());
                }
                i += 1;
                last = Instant::now();
            },
            true,
        )?;
    }
    for (c, t) in costs.iter_mut().zip(&mut times) {
        t.sort_by(f64::total_cmp);
        c.seconds = t.get(t.len() / 2).copied().unwrap_or(0.0);
    }
    Ok(costs)
}

/// faer's rate for `C (m x n) = A (m x k) W^T` (`W` `[n, k]`), the product of the engine's
/// [`Linear`] layers, on this thread (`Par::Seq`), GFLOP/s: the median of `runs` products after
/// one warm-up.
pub fn gemm_gflops(m: usize, n: usize, k: usize, runs: usize) -> f64 {
    let x: Vec<f32> = (0..m * k).map(|i| ((i * 7) % 11) as f32 * 0.1).collect();
    let w: Vec<f32> = (0..n * k).map(|i| ((i * 5) % 13) as f32 * 0.1).collect();
    let layer = Linear::new(w.into(), None, k, n).expect("shapes fit");
    let mut out = vec![0f32; m * n];
    let mut times = Vec::new();
    for run in 0..runs.max(1) + 1 {
        let t0 = Instant::now();
        layer.apply(&x, m, &mut out, false);
        if run > 0 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    2.0 * (m * n * k) as f64 / times[times.len() / 2] / 1e9
}
