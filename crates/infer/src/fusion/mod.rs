//! A fusion module (SPEC 4.4: L2P, P2A, A2L, T2L, L2A, A2A, T2A): `layers` times
//! `a = GATv2(x_src, x_dst)`, `h = W_self x_dst + a`, `h = ReLU(GN(h))`, `h = GN(W_2 h)`,
//! `x_dst = ReLU(h + x_dst)`.
//!
//! The attention is PyG's GATv2Conv (`attention`); a target with no incoming edge gets its
//! bias. The edges are grouped by target once per graph ([`FusionEdges`], in `edges`) and
//! shared by the layers; the softmax's exponential is `exp`'s.

mod attention;
mod edges;
mod exp;

pub use edges::FusionEdges;

use crate::dense::{relu, GroupNorm, Linear};
use crate::error::{Error, Result};
use crate::export::Export;
use attention::Attention;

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
    /// (`[N_src, d]`) over `edges`; every layer reads the same `x_src`.
    pub fn apply(
        &self,
        x_src: &[f32],
        x_dst: &mut [f32],
        edges: &FusionEdges,
        scratch: &mut FusionScratch,
    ) -> Result<()> {
        self.run(Some(x_src), x_dst, edges, scratch)
    }

    /// Updates `x` (`[N, d]`, in place) from itself over `edges` whose sources and targets are
    /// both its rows (A2A): each layer reads the rows as the previous layer left them, for
    /// sources and targets alike (SPEC 4.4's decision, [`crate::architecture::A2aReads`]).
    pub fn apply_to_itself(
        &self,
        x: &mut [f32],
        edges: &FusionEdges,
        scratch: &mut FusionScratch,
    ) -> Result<()> {
        if edges.n_src != edges.n_dst {
            return Err(Error::invalid(
                "edges",
                format!(
                    "{} sources and {} targets: a module over one node set has as many of each",
                    edges.n_src, edges.n_dst
                ),
            ));
        }
        self.run(None, x, edges, scratch)
    }

    /// The layers, each reading its sources from `x_src`, or (`None`) from `x_dst` as the layer
    /// before left it.
    fn run(
        &self,
        x_src: Option<&[f32]>,
        x_dst: &mut [f32],
        edges: &FusionEdges,
        scratch: &mut FusionScratch,
    ) -> Result<()> {
        let d = self.d;
        let (ns, nd) = (edges.n_src, edges.n_dst);
        let src_len = x_src.map_or(x_dst.len(), <[f32]>::len);
        if src_len != ns * d || x_dst.len() != nd * d {
            return Err(Error::invalid(
                "x_dst",
                format!(
                    "{src_len} source and {} target values for {ns} sources and {nd} targets of \
                     width {d}",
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
                // The targets change only at the layer's end, after every read of them.
                gather(x_src.unwrap_or(x_dst), &edges.sources, d, rows);
                l.att.lin_l.apply(rows, us, xl, false);
                gather(x_dst, &edges.targets, d, rows);
                l.att.lin_r.apply(rows, ut, xr, false);
                l.att.lin_edge.apply(&edges.attr, e, xe, false);
                l.att
                    .attend((d, self.heads), edges, (xl, xr, xe), h, scores, z);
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
}

/// `out = x[rows]` for rows of width `d`.
fn gather(x: &[f32], rows: &[u32], d: usize, out: &mut Vec<f32>) {
    out.clear();
    for &u in rows {
        out.extend_from_slice(&x[u as usize * d..][..d]);
    }
}
