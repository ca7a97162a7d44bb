//! A LaneConv block (SPEC 4.3): `layers` times
//! `t = W_ctr x + sum_r A_r x W_r^T` (aggregate first: [`crate::csr::sum_rows`] per relation,
//! then one matmul), `y = ReLU(GN(t))`, `y = GN(W_2 y)`, `x = ReLU(y + x)`.

use crate::csr::{csr_from_pairs, sum_rows, Csr};
use crate::dense::{relu, GroupNorm, Linear};
use crate::error::{Error, Result};
use crate::export::Export;

/// One LaneConv layer.
#[derive(Debug, Clone)]
struct Layer {
    ctr: Linear,
    rel: Vec<Linear>,
    norm1: GroupNorm,
    out: Linear,
    norm2: GroupNorm,
}

/// The weights of a block (`mapnet`, `l2l` or `p2p`).
#[derive(Debug, Clone)]
pub struct LaneConvBlock {
    layers: Vec<Layer>,
    d: usize,
}

/// Reusable buffers of [`LaneConvBlock::apply`]: three `[N, d]` arrays, grown on demand, so that
/// steady-state inference allocates nothing per layer.
#[derive(Debug, Default)]
pub struct LaneConvScratch {
    t: Vec<f32>,
    agg: Vec<f32>,
    y: Vec<f32>,
}

/// The relations of a block as CSR patterns over the target nodes (`rows = targets`,
/// `cols = sources`), built once per graph and shared by every layer (and by MapNet and L2L).
#[derive(Debug, Clone)]
pub struct Relations {
    nodes: usize,
    csr: Vec<Csr>,
}

impl Relations {
    /// From edge index arrays `[2, E]` (row 0 source, row 1 target, as in the graph format), one
    /// per relation, over `nodes` nodes.
    pub fn new(edges: &[&[i64]], nodes: usize) -> Result<Self> {
        let csr = edges
            .iter()
            .map(|e| {
                if e.len() % 2 != 0 {
                    return Err(Error::invalid("edges", "an edge array is not [2, E]"));
                }
                let (src, tgt) = e.split_at(e.len() / 2);
                if src.iter().any(|&s| s < 0 || s as usize >= nodes) {
                    return Err(Error::invalid(
                        "edges",
                        format!("a source is outside [0, {nodes})"),
                    ));
                }
                csr_from_pairs(tgt, src, nodes)
            })
            .collect::<Result<_>>()?;
        Ok(Relations { nodes, csr })
    }
}

impl LaneConvBlock {
    /// The block `name` of an export with relations `relations` and `layers` layers.
    pub fn from_export(
        export: &Export,
        name: &str,
        relations: &[String],
        layers: usize,
    ) -> Result<Self> {
        let d = export.architecture.d;
        let layers = (0..layers)
            .map(|i| {
                Ok(Layer {
                    ctr: Linear::from_export(export, &format!("{name}.ctr.{i}"), d, d, false)?,
                    rel: relations
                        .iter()
                        .map(|r| {
                            Linear::from_export(export, &format!("{name}.rel.{i}.{r}"), d, d, false)
                        })
                        .collect::<Result<_>>()?,
                    norm1: GroupNorm::from_export(export, &format!("{name}.norm1.{i}"))?,
                    out: Linear::from_export(export, &format!("{name}.out.{i}"), d, d, false)?,
                    norm2: GroupNorm::from_export(export, &format!("{name}.norm2.{i}"))?,
                })
            })
            .collect::<Result<_>>()?;
        Ok(LaneConvBlock { layers, d })
    }

    /// Runs the block on `x` (`[N, d]`, in place) over `relations` (one per weight, in order).
    pub fn apply(
        &self,
        x: &mut [f32],
        relations: &Relations,
        scratch: &mut LaneConvScratch,
    ) -> Result<()> {
        let (n, d) = (relations.nodes, self.d);
        if x.len() != n * d {
            return Err(Error::invalid(
                "x",
                format!("{} values for {n} nodes of width {d}", x.len()),
            ));
        }
        if self
            .layers
            .first()
            .is_some_and(|l| l.rel.len() != relations.csr.len())
        {
            return Err(Error::invalid(
                "relations",
                "one edge set per relation weight",
            ));
        }
        let LaneConvScratch { t, agg, y } = scratch;
        for buf in [&mut *t, &mut *agg, &mut *y] {
            buf.resize(n * d, 0.0);
        }
        for l in &self.layers {
            l.ctr.apply(x, n, t, false);
            for (w, csr) in l.rel.iter().zip(&relations.csr) {
                if csr.cols.is_empty() {
                    continue;
                }
                sum_rows(&csr.ptr, &csr.cols, x, d, agg, 1)?;
                w.apply(agg, n, t, true);
            }
            l.norm1.apply_rows(t);
            relu(t);
            l.out.apply(t, n, y, false);
            l.norm2.apply_rows(y);
            for (xv, yv) in x.iter_mut().zip(y.iter()) {
                *xv = (*xv + yv).max(0.0);
            }
        }
        Ok(())
    }
}
