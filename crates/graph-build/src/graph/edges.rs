//! One edge set: an int64 `[2, E]` index (row 0 = source, row 1 = target) and an f32 `[E, D]`
//! feature matrix, as every edge array of `docs/graph-format.md` is stored.

use super::dilate::Csr;

/// One edge set: int64 `[2, E]` row-major index (sources, then targets) and f32 `[E, attr_dim]`
/// features (`attr_dim = 0` for edges without features).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Edges {
    /// `[2, E]`: `index[..E]` are the sources, `index[E..]` the targets.
    pub index: Vec<i64>,
    /// `[E, attr_dim]` edge features.
    pub attr: Vec<f32>,
    /// Features per edge.
    pub attr_dim: usize,
}

impl Edges {
    /// An empty edge set with `attr_dim` features per edge.
    pub fn empty(attr_dim: usize) -> Self {
        Edges {
            attr_dim,
            ..Edges::default()
        }
    }

    /// From `(source, target)` pairs without features.
    pub fn from_pairs(pairs: &[(u32, u32)]) -> Self {
        let mut index = Vec::with_capacity(2 * pairs.len());
        index.extend(pairs.iter().map(|p| p.0 as i64));
        index.extend(pairs.iter().map(|p| p.1 as i64));
        Edges {
            index,
            ..Edges::default()
        }
    }

    /// From an adjacency whose row `u` lists the nodes `v` it receives from: source `v`,
    /// target `u`, ordered by target then source.
    pub fn from_csr(csr: &Csr) -> Self {
        let e = csr.cols.len();
        let mut index = Vec::with_capacity(2 * e);
        index.extend(csr.cols.iter().map(|&v| v as i64));
        for u in 0..csr.num_nodes() {
            let n = (csr.offsets[u + 1] - csr.offsets[u]) as usize;
            index.extend(std::iter::repeat_n(u as i64, n));
        }
        Edges {
            index,
            ..Edges::default()
        }
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.index.len() / 2
    }

    /// Whether there is no edge.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Source node of each edge.
    pub fn sources(&self) -> &[i64] {
        &self.index[..self.len()]
    }

    /// Target node of each edge.
    pub fn targets(&self) -> &[i64] {
        &self.index[self.len()..]
    }

    /// Concatenates edge sets, adding `(source offset, target offset)` to each part's indices.
    /// Precondition: every part has `attr_dim` features per edge (no parts: an empty set).
    pub fn concat<'a>(
        parts: impl Iterator<Item = (&'a Edges, i64, i64)> + Clone,
        attr_dim: usize,
    ) -> Edges {
        debug_assert!(parts.clone().all(|(e, _, _)| e.attr_dim == attr_dim));
        let total: usize = parts.clone().map(|(e, _, _)| e.len()).sum();
        let mut out = Edges {
            index: Vec::with_capacity(2 * total),
            attr: Vec::with_capacity(total * attr_dim),
            attr_dim,
        };
        for (e, so, _) in parts.clone() {
            out.index.extend(e.sources().iter().map(|&s| s + so));
        }
        for (e, _, to) in parts {
            out.index.extend(e.targets().iter().map(|&t| t + to));
            out.attr.extend_from_slice(&e.attr);
        }
        out
    }
}
