//! A fusion module (SPEC 4.4: L2P, P2A, A2L, T2L, L2A, A2A, T2A): `layers` times
//! `a = GATv2(x_src, x_dst)`, `h = W_self x_dst + a`, `h = ReLU(GN(h))`, `h = GN(W_2 h)`,
//! `x_dst = ReLU(h + x_dst)`.
//!
//! The attention is PyG's `GATv2Conv((d, d) -> C, heads = H, concat, edge_dim, no self loops)`:
//! for an edge `j -> i`, `z = LeakyReLU_0.2(lin_l x_j + lin_r x_i + lin_edge e_ji)` per head,
//! score `s = att . z`; per target and head, `alpha = exp(s - max) / (sum exp(s - max) + 1e-16)`
//! over its incoming edges; `a_i = sum alpha lin_l x_j + bias`. A target with no incoming edge
//! gets `a = bias`.

use crate::csr::{csr_from_pairs, Csr};
use crate::dense::{relu, GroupNorm, Linear};
use crate::error::{Error, Result};
use crate::export::Export;
use crate::weights::Weights;

/// LeakyReLU slope of GATv2Conv.
const NEGATIVE_SLOPE: f32 = 0.2;
/// PyG's softmax adds this to each denominator.
const SOFTMAX_EPS: f32 = 1e-16;

/// One GATv2Conv.
#[derive(Debug, Clone)]
struct Attention {
    lin_l: Linear,
    lin_r: Linear,
    lin_edge: Linear,
    /// `[H, C]`.
    att: Weights,
    /// `[H * C]`.
    bias: Weights,
}

/// One fusion layer.
#[derive(Debug, Clone)]
struct Layer {
    att: Attention,
    self_proj: Linear,
    norm1: GroupNorm,
    out: Linear,
    norm2: GroupNorm,
}

/// The weights of a fusion module.
#[derive(Debug, Clone)]
pub struct FusionModule {
    layers: Vec<Layer>,
    d: usize,
    heads: usize,
    edge_dim: usize,
}

/// The edges of a fusion module grouped by target: built once per graph, shared by its layers.
#[derive(Debug, Clone)]
pub struct FusionEdges {
    n_src: usize,
    n_dst: usize,
    /// Rows = targets; entries = edge numbers, in input order.
    by_target: Csr,
    /// Source node of each edge.
    src: Vec<i64>,
    /// `[E, edge_dim]` edge features.
    attr: Vec<f32>,
}

impl FusionEdges {
    /// From a `[2, E]` edge index (row 0 source, row 1 target) over `n_src` source and `n_dst`
    /// target nodes, and the `[E, edge_dim]` features; every index is checked.
    pub fn new(
        index: &[i64],
        attr: &[f32],
        edge_dim: usize,
        n_src: usize,
        n_dst: usize,
    ) -> Result<Self> {
        if !index.len().is_multiple_of(2) {
            return Err(Error::invalid("edge_index", "is not [2, E]"));
        }
        let (src, dst) = index.split_at(index.len() / 2);
        if attr.len() != src.len() * edge_dim {
            return Err(Error::invalid(
                "edge_attr",
                format!(
                    "{} values for {} edges of {edge_dim} features",
                    attr.len(),
                    src.len()
                ),
            ));
        }
        if let Some(i) = src.iter().position(|&s| s < 0 || s as usize >= n_src) {
            return Err(Error::invalid(
                "edge_index",
                format!("edge {i} has source {}, outside [0, {n_src})", src[i]),
            ));
        }
        let ids: Vec<i64> = (0..src.len() as i64).collect();
        let by_target = csr_from_pairs(dst, &ids, n_dst)
            .map_err(|e| Error::invalid("edge_index", format!("targets: {e}")))?;
        Ok(FusionEdges {
            n_src,
            n_dst,
            by_target,
            src: src.to_vec(),
            attr: attr.to_vec(),
        })
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.src.len()
    }

    /// Whether there is no edge.
    pub fn is_empty(&self) -> bool {
        self.src.is_empty()
    }
}

/// Reusable buffers of [`FusionModule::apply`], grown on demand.
#[derive(Debug, Default)]
pub struct FusionScratch {
    xl: Vec<f32>,
    xr: Vec<f32>,
    xe: Vec<f32>,
    h: Vec<f32>,
    y: Vec<f32>,
    scores: Vec<f32>,
}

impl FusionModule {
    /// The module `name` (`l2p`, ...) of an export: `layers` layers over edges with `edge_dim`
    /// features.
    pub fn from_export(
        export: &Export,
        name: &str,
        edge_dim: usize,
        layers: usize,
    ) -> Result<Self> {
        let arch = &export.architecture;
        let d = arch.d;
        let layers = (0..layers)
            .map(|i| {
                let p = format!("{name}.att.{i}");
                let lin = |part: &str, n_in: usize, bias: bool| {
                    Linear::from_export(export, &format!("{p}.{part}"), n_in, d, bias)
                };
                Ok(Layer {
                    att: Attention {
                        lin_l: lin("lin_l", d, true)?,
                        lin_r: lin("lin_r", d, true)?,
                        lin_edge: lin("lin_edge", edge_dim, false)?,
                        att: export.weights(&format!("{p}.att"))?,
                        bias: export.weights(&format!("{p}.bias"))?,
                    },
                    self_proj: Linear::from_export(
                        export,
                        &format!("{name}.self_proj.{i}"),
                        d,
                        d,
                        false,
                    )?,
                    norm1: GroupNorm::from_export(export, &format!("{name}.norm1.{i}"))?,
                    out: Linear::from_export(export, &format!("{name}.out.{i}"), d, d, false)?,
                    norm2: GroupNorm::from_export(export, &format!("{name}.norm2.{i}"))?,
                })
            })
            .collect::<Result<_>>()?;
        Ok(FusionModule {
            layers,
            d,
            heads: arch.heads,
            edge_dim,
        })
    }

    /// Updates the target features `x_dst` (`[N_dst, d]`, in place) from the sources `x_src`
    /// (`[N_src, d]`) over `edges`.
    pub fn apply(
        &self,
        x_src: &[f32],
        x_dst: &mut [f32],
        edges: &FusionEdges,
        scratch: &mut FusionScratch,
    ) -> Result<()> {
        let d = self.d;
        let (ns, nd) = (edges.n_src, edges.n_dst);
        if x_src.len() != ns * d || x_dst.len() != nd * d {
            return Err(Error::invalid(
                "x_dst",
                format!(
                    "{} source and {} target values for {ns} sources and {nd} targets of width {d}",
                    x_src.len(),
                    x_dst.len()
                ),
            ));
        }
        if edges.attr.len() != edges.len() * self.edge_dim {
            return Err(Error::invalid(
                "edges",
                format!(
                    "features of width {}, not {}",
                    edges.attr.len() / edges.len().max(1),
                    self.edge_dim
                ),
            ));
        }
        if nd == 0 {
            return Ok(());
        }
        let FusionScratch {
            xl,
            xr,
            xe,
            h,
            y,
            scores,
        } = scratch;
        let e = edges.len();
        xl.resize(ns * d, 0.0);
        xr.resize(nd * d, 0.0);
        xe.resize(e * d, 0.0);
        h.resize(nd * d, 0.0);
        y.resize(nd * d, 0.0);
        for l in &self.layers {
            l.self_proj.apply(x_dst, nd, h, false);
            if e > 0 {
                l.att.lin_l.apply(x_src, ns, xl, false);
                l.att.lin_r.apply(x_dst, nd, xr, false);
                l.att.lin_edge.apply(&edges.attr, e, xe, false);
                self.attend(&l.att, edges, xl, xr, xe, h, scores);
            }
            for row in h.chunks_exact_mut(d) {
                for (v, b) in row.iter_mut().zip(l.att.bias.iter()) {
                    *v += b;
                }
            }
            l.norm1.apply_rows(h);
            relu(h);
            l.out.apply(h, nd, y, false);
            l.norm2.apply_rows(y);
            for (xv, yv) in x_dst.iter_mut().zip(y.iter()) {
                *xv = (*xv + yv).max(0.0);
            }
        }
        Ok(())
    }

    /// Adds the attention's weighted sums (without its bias) to `h`, target by target.
    #[allow(clippy::too_many_arguments)]
    fn attend(
        &self,
        att: &Attention,
        edges: &FusionEdges,
        xl: &[f32],
        xr: &[f32],
        xe: &[f32],
        h: &mut [f32],
        scores: &mut Vec<f32>,
    ) {
        let (d, heads) = (self.d, self.heads);
        let c = d / heads;
        let a = att.att.as_slice();
        let ptr = &edges.by_target.ptr;
        for (i, out) in h.chunks_exact_mut(d).enumerate() {
            let (lo, hi) = (ptr[i] as usize, ptr[i + 1] as usize);
            if lo == hi {
                continue;
            }
            let ids = &edges.by_target.cols[lo..hi];
            let xr_i = &xr[i * d..][..d];
            scores.clear();
            for &k in ids {
                let k = k as usize;
                let xl_j = &xl[edges.src[k] as usize * d..][..d];
                let xe_k = &xe[k * d..][..d];
                for hd in 0..heads {
                    let r = hd * c..(hd + 1) * c;
                    let mut s = 0f32;
                    for (((&l, &rr), &ev), &w) in xl_j[r.clone()]
                        .iter()
                        .zip(&xr_i[r.clone()])
                        .zip(&xe_k[r.clone()])
                        .zip(&a[r])
                    {
                        let z = l + rr + ev;
                        let z = if z > 0.0 { z } else { z * NEGATIVE_SLOPE };
                        s += z * w;
                    }
                    scores.push(s);
                }
            }
            // scores: [deg, heads]; softmax over the edges, per head.
            let deg = ids.len();
            for hd in 0..heads {
                let max = (0..deg)
                    .map(|k| scores[k * heads + hd])
                    .fold(f32::NEG_INFINITY, f32::max);
                let mut sum = 0f32;
                for k in 0..deg {
                    let v = (scores[k * heads + hd] - max).exp();
                    scores[k * heads + hd] = v;
                    sum += v;
                }
                let denom = sum + SOFTMAX_EPS;
                for k in 0..deg {
                    scores[k * heads + hd] /= denom;
                }
            }
            for (k, &id) in ids.iter().enumerate() {
                let xl_j = &xl[edges.src[id as usize] as usize * d..][..d];
                for hd in 0..heads {
                    let alpha = scores[k * heads + hd];
                    let r = hd * c..(hd + 1) * c;
                    for (o, &v) in out[r.clone()].iter_mut().zip(&xl_j[r]) {
                        *o += alpha * v;
                    }
                }
            }
        }
    }
}
