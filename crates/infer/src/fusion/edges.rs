//! The edges of a fusion module, grouped by target and indexed by the sources and targets they
//! touch.

use crate::csr::{csr_from_pairs, Csr};
use crate::error::{Error, Result};

/// The edges of a fusion module grouped by target: built once per graph, shared by its layers.
#[derive(Debug, Clone)]
pub struct FusionEdges {
    pub(super) n_src: usize,
    pub(super) n_dst: usize,
    /// Rows = targets; entries = edge numbers, in input order.
    pub(super) by_target: Csr,
    /// Source node of each edge.
    pub(super) src: Vec<i64>,
    /// `[E, edge_dim]` edge features.
    pub(super) attr: Vec<f32>,
    /// The sources with an edge, increasing: only their `lin_l` is computed.
    pub(super) sources: Vec<u32>,
    /// Per edge, the position of its source in `sources`.
    pub(super) src_slot: Vec<u32>,
    /// The targets with an edge, increasing: only their `lin_r` is computed.
    pub(super) targets: Vec<u32>,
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
