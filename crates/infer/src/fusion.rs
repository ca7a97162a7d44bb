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

/// `e^x` for `x <= 0` (a softmax's shifted scores), within 2 ulp of the exact value (Cephes'
/// `expf`: `x = n ln 2 + r`, a degree-6 polynomial in `r`, times `2^n`), and 0 below the
/// smallest normal result, where a weight under 1e-38 changes no sum at f32 precision.
///
/// Written out rather than calling the C library's `expf`: this crate's loops are compiled for
/// SSE2 and the library's AVX-512 `expf` costs a register-state transition on every return
/// (measured: 60 % of the attention's time went to the instruction after the call).
fn exp_or_zero(x: f32) -> f32 {
    if x < MIN_EXP_ARG {
        return 0.0;
    }
    let n = (x * std::f32::consts::LOG2_E + 0.5).floor();
    let r = x - n * 0.693_359_4 - n * -2.121_944_4e-4;
    let p = 1.987_569_2e-4;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 0.166_666_65;
    let p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    y * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

/// `ln` of the smallest normal f32 (about -87.34).
const MIN_EXP_ARG: f32 = -87.33;

/// `sum a_i b_i` in eight interleaved partial sums (vectorisable, unlike one running sum).
fn dot8(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f32>() + tail
}

/// `out = x[rows]` for rows of width `d`.
fn gather(x: &[f32], rows: &[u32], d: usize, out: &mut Vec<f32>) {
    out.clear();
    for &u in rows {
        out.extend_from_slice(&x[u as usize * d..][..d]);
    }
}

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
    /// The sources with an edge, increasing: only their `lin_l` is computed.
    sources: Vec<u32>,
    /// Per edge, the position of its source in `sources`.
    src_slot: Vec<u32>,
    /// The targets with an edge, increasing: only their `lin_r` is computed.
    targets: Vec<u32>,
}

impl FusionEdges {
    /// `sources`, `src_slot` and `targets` of the edges held.
    fn indexed(mut self) -> Self {
        let mut slot = vec![u32::MAX; self.n_src];
        let mut used: Vec<u32> = self.src.iter().map(|&s| s as u32).collect();
        used.sort_unstable();
        used.dedup();
        for (i, &u) in used.iter().enumerate() {
            slot[u as usize] = i as u32;
        }
        self.src_slot = self.src.iter().map(|&s| slot[s as usize]).collect();
        self.sources = used;
        let ptr = &self.by_target.ptr;
        let with_edges = |u: &u32| ptr[*u as usize] < ptr[*u as usize + 1];
        let count = (0..self.n_dst as u32).filter(with_edges).count();
        let mut targets = Vec::with_capacity(count);
        targets.extend((0..self.n_dst as u32).filter(with_edges));
        self.targets = targets;
        self
    }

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
            sources: Vec::new(),
            src_slot: Vec::new(),
            targets: Vec::new(),
        }
        .indexed())
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.src.len()
    }

    /// The edges into the targets `rows` (increasing node ids), renumbered so that target
    /// `rows[i]` is target `i`.
    pub fn restrict(&self, rows: &[u32]) -> FusionEdges {
        let ptr = &self.by_target.ptr;
        let dim = self.attr.len() / self.src.len().max(1);
        let kept: usize = rows
            .iter()
            .map(|&u| (ptr[u as usize + 1] - ptr[u as usize]) as usize)
            .sum();
        let mut src = Vec::with_capacity(kept);
        let mut attr = Vec::with_capacity(kept * dim);
        let mut new_ptr = Vec::with_capacity(rows.len() + 1);
        new_ptr.push(0i64);
        for &u in rows {
            for &k in &self.by_target.cols[ptr[u as usize] as usize..ptr[u as usize + 1] as usize] {
                src.push(self.src[k as usize]);
                attr.extend_from_slice(&self.attr[k as usize * dim..][..dim]);
            }
            new_ptr.push(src.len() as i64);
        }
        FusionEdges {
            n_src: self.n_src,
            n_dst: rows.len(),
            by_target: Csr {
                ptr: new_ptr,
                cols: (0..src.len() as i64).collect(),
            },
            src,
            attr,
            sources: Vec::new(),
            src_slot: Vec::new(),
            targets: Vec::new(),
        }
        .indexed()
    }

    /// Whether there is no edge.
    pub fn is_empty(&self) -> bool {
        self.src.is_empty()
    }
}

/// Reusable buffers of [`FusionModule::apply`], grown on demand.
#[derive(Debug, Default)]
pub struct FusionScratch {
    rows: Vec<f32>,
    z: Vec<f32>,
    part: Vec<f32>,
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
            rows,
            z,
            part: _,
            xl,
            xr,
            xe,
            h,
            y,
            scores,
        } = scratch;
        let e = edges.len();
        let (us, ut) = (edges.sources.len(), edges.targets.len());
        xl.resize(us * d, 0.0);
        xr.resize(ut * d, 0.0);
        xe.resize(e * d, 0.0);
        h.resize(nd * d, 0.0);
        y.resize(nd * d, 0.0);
        for l in &self.layers {
            l.self_proj.apply(x_dst, nd, h, false);
            if e > 0 {
                gather(x_src, &edges.sources, d, rows);
                l.att.lin_l.apply(rows, us, xl, false);
                gather(x_dst, &edges.targets, d, rows);
                l.att.lin_r.apply(rows, ut, xr, false);
                l.att.lin_edge.apply(&edges.attr, e, xe, false);
                self.attend(&l.att, edges, (xl, xr, xe), h, scores, z);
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

    /// [`FusionModule::apply`] updating only the targets `rows` (increasing node ids) of the
    /// full `x_dst`; the other rows keep their values.
    pub fn apply_rows(
        &self,
        x_src: &[f32],
        x_dst: &mut [f32],
        edges: &FusionEdges,
        rows: &[u32],
        scratch: &mut FusionScratch,
    ) -> Result<()> {
        let d = self.d;
        if x_dst.len() != edges.n_dst * d || rows.iter().any(|&u| u as usize >= edges.n_dst) {
            return Err(Error::invalid(
                "rows",
                format!("target rows outside [0, {})", edges.n_dst),
            ));
        }
        let mut part = std::mem::take(&mut scratch.part);
        gather(x_dst, rows, d, &mut part);
        let result = self.apply(x_src, &mut part, &edges.restrict(rows), scratch);
        scratch.part = part;
        result?;
        let part = &scratch.part;
        for (&u, v) in rows.iter().zip(part.chunks_exact(d)) {
            x_dst[u as usize * d..][..d].copy_from_slice(v);
        }
        Ok(())
    }

    /// Adds the attention's weighted sums (without its bias) to `h`, target by target.
    fn attend(
        &self,
        att: &Attention,
        edges: &FusionEdges,
        (xl, xr, xe): (&[f32], &[f32], &[f32]),
        h: &mut [f32],
        scores: &mut Vec<f32>,
        z_buf: &mut Vec<f32>,
    ) {
        let (d, heads) = (self.d, self.heads);
        let c = d / heads;
        let a = att.att.as_slice();
        z_buf.resize(d, 0.0);
        let ptr = &edges.by_target.ptr;
        for (ti, &i) in edges.targets.iter().enumerate() {
            let i = i as usize;
            let (lo, hi) = (ptr[i] as usize, ptr[i + 1] as usize);
            let out = &mut h[i * d..][..d];
            let ids = &edges.by_target.cols[lo..hi];
            let xr_i = &xr[ti * d..][..d];
            scores.clear();
            for &k in ids {
                let k = k as usize;
                let xl_j = &xl[edges.src_slot[k] as usize * d..][..d];
                let xe_k = &xe[k * d..][..d];
                // z = LeakyReLU(x_l + x_r + e) over all channels, then one dot per head.
                for (((z, &l), &r), &e) in z_buf.iter_mut().zip(xl_j).zip(xr_i).zip(xe_k) {
                    let v = l + r + e;
                    *z = if v > 0.0 { v } else { v * NEGATIVE_SLOPE };
                }
                for (zh, ah) in z_buf.chunks_exact(c).zip(a.chunks_exact(c)) {
                    scores.push(dot8(zh, ah));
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
                    let v = exp_or_zero(scores[k * heads + hd] - max);
                    scores[k * heads + hd] = v;
                    sum += v;
                }
                let denom = sum + SOFTMAX_EPS;
                for k in 0..deg {
                    scores[k * heads + hd] /= denom;
                }
            }
            for (k, &id) in ids.iter().enumerate() {
                let xl_j = &xl[edges.src_slot[id as usize] as usize * d..][..d];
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_within_2_ulp_of_f64_exp() {
        let mut x = -87.3f32;
        while x <= 0.0 {
            let want = (x as f64).exp();
            let got = exp_or_zero(x) as f64;
            assert!(
                ((got - want) / want).abs() < 2.5e-7,
                "exp({x}) = {got}, want {want}"
            );
            x += 0.013;
        }
        assert_eq!(exp_or_zero(0.0), 1.0);
        assert_eq!(exp_or_zero(-100.0), 0.0);
    }
}
