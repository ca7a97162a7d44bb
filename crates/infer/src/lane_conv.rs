//! A LaneConv block (SPEC 4.3): `layers` times
//! `t = W_ctr x + sum_r A_r x W_r^T` (aggregate first: [`crate::csr::sum_rows`] per relation,
//! then one matmul over the rows that receive an edge of that relation), `y = ReLU(GN(t))`,
//! `y = GN(W_2 y)`, `x = ReLU(y + x)`.
//!
//! Each layer runs over a [`LayerRows`] plan: the nodes whose output is needed. With every node
//! the block is the network's; with fewer, the other rows of `x` are left as they were, which is
//! exact for a caller that never reads them ([`Relations::expand`] gives the rows a layer must
//! read to produce a set of rows, so plans are built backwards from what the network reads).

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

/// Reusable buffers of [`LaneConvBlock::apply`], grown on demand, so that steady-state inference
/// allocates nothing per layer.
#[derive(Debug, Default)]
pub struct LaneConvScratch {
    xg: Vec<f32>,
    t: Vec<f32>,
    agg: Vec<f32>,
    prod: Vec<f32>,
    y: Vec<f32>,
}

/// The relations of a block as CSR patterns over the target nodes (`rows = targets`,
/// `cols = sources`), built once per graph and shared by every layer (and by MapNet and L2L).
#[derive(Debug, Clone)]
pub struct Relations {
    nodes: usize,
    csr: Vec<Csr>,
}

/// The rows one layer computes, and per relation the part of them that receives an edge of it.
#[derive(Debug, Clone, Default)]
pub struct LayerRows {
    /// Node ids, increasing.
    rows: Vec<u32>,
    /// Per relation: positions in `rows` with at least one incoming edge, and their CSR.
    rel: Vec<(Vec<u32>, Csr)>,
}

impl LayerRows {
    /// Number of rows computed.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether no row is computed.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Rows multiplied by a `d x d` weight in the layer: the centre and output products over
    /// every row, each relation's over its rows with an edge.
    pub fn product_rows(&self) -> usize {
        2 * self.rows.len() + self.rel.iter().map(|(p, _)| p.len()).sum::<usize>()
    }

    /// Edges aggregated in the layer.
    pub fn edges(&self) -> usize {
        self.rel.iter().map(|(_, c)| c.cols.len()).sum()
    }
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

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// The plan of a layer computing the rows marked in `needed` (`None`: every node).
    pub fn rows(&self, needed: Option<&[bool]>) -> LayerRows {
        let mut out = LayerRows::default();
        self.rows_into(needed, &mut out);
        out
    }

    /// [`Relations::rows`] into `out`, reusing its buffers (no allocation once they are large
    /// enough).
    pub fn rows_into(&self, needed: Option<&[bool]>, out: &mut LayerRows) {
        out.rows.clear();
        match needed {
            Some(m) => out
                .rows
                .extend((0..self.nodes as u32).filter(|&i| m[i as usize])),
            None => out.rows.extend(0..self.nodes as u32),
        }
        out.rel.resize_with(self.csr.len(), Default::default);
        for (csr, (pos, sub)) in self.csr.iter().zip(&mut out.rel) {
            pos.clear();
            sub.ptr.clear();
            sub.cols.clear();
            sub.ptr.push(0);
            for (i, &u) in out.rows.iter().enumerate() {
                let (a, z) = (
                    csr.ptr[u as usize] as usize,
                    csr.ptr[u as usize + 1] as usize,
                );
                if a < z {
                    pos.push(i as u32);
                    sub.cols.extend_from_slice(&csr.cols[a..z]);
                    sub.ptr.push(sub.cols.len() as i64);
                }
            }
        }
    }

    /// The rows a layer reads to compute the rows marked in `needed`: those and their sources
    /// over every relation, into `out`.
    pub fn expand(&self, needed: &[bool], out: &mut Vec<bool>) {
        out.clear();
        out.extend_from_slice(needed);
        for csr in &self.csr {
            for (u, w) in csr.ptr.windows(2).enumerate() {
                if needed[u] {
                    for &v in &csr.cols[w[0] as usize..w[1] as usize] {
                        out[v as usize] = true;
                    }
                }
            }
        }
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

    /// Number of layers.
    pub fn layers(&self) -> usize {
        self.layers.len()
    }

    /// Runs the block on `x` (`[N, d]`, in place) over `relations` (one per weight, in order),
    /// every row of every layer.
    pub fn apply(
        &self,
        x: &mut [f32],
        relations: &Relations,
        scratch: &mut LaneConvScratch,
    ) -> Result<()> {
        let all = relations.rows(None);
        let plans = vec![all; self.layers.len()];
        self.apply_rows(x, relations, &plans, scratch)
    }

    /// [`LaneConvBlock::apply`] computing in layer `k` only the rows of `plans[k]` (built by
    /// [`Relations::rows`] from these `relations`); the other rows of `x` keep their values.
    pub fn apply_rows(
        &self,
        x: &mut [f32],
        relations: &Relations,
        plans: &[LayerRows],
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
        if plans.len() != self.layers.len()
            || plans.iter().any(|p| p.rel.len() != relations.csr.len())
        {
            return Err(Error::invalid(
                "plans",
                "one plan per layer, of these relations",
            ));
        }
        let LaneConvScratch {
            xg,
            t,
            agg,
            prod,
            y,
        } = scratch;
        for (l, plan) in self.layers.iter().zip(plans) {
            let r = plan.rows.len();
            if r == 0 {
                continue;
            }
            xg.clear();
            for &u in &plan.rows {
                xg.extend_from_slice(&x[u as usize * d..][..d]);
            }
            t.resize(r * d, 0.0);
            y.resize(r * d, 0.0);
            l.ctr.apply(xg, r, t, false);
            for (w, (pos, csr)) in l.rel.iter().zip(&plan.rel) {
                let rr = pos.len();
                if rr == 0 {
                    continue;
                }
                agg.resize(rr * d, 0.0);
                sum_rows(&csr.ptr, &csr.cols, x, d, agg, 1)?;
                if rr == r {
                    w.apply(agg, rr, t, true);
                    continue;
                }
                prod.resize(rr * d, 0.0);
                w.apply(agg, rr, prod, false);
                for (&p, v) in pos.iter().zip(prod.chunks_exact(d)) {
                    for (o, &a) in t[p as usize * d..][..d].iter_mut().zip(v) {
                        *o += a;
                    }
                }
            }
            l.norm1.apply_rows(t);
            relu(t);
            l.out.apply(t, r, y, false);
            l.norm2.apply_rows(y);
            for ((&u, yv), xv) in plan
                .rows
                .iter()
                .zip(y.chunks_exact(d))
                .zip(xg.chunks_exact(d))
            {
                for ((o, &a), &b) in x[u as usize * d..][..d].iter_mut().zip(yv).zip(xv) {
                    *o = (a + b).max(0.0);
                }
            }
        }
        Ok(())
    }
}
