//! Dilated adjacency: the edge set of exact walks of `2^k` steps, by repeated boolean squaring
//! of a sparse adjacency (LaneGCN's `dilated_nbrs`: `mat = mat * mat` on a boolean CSR matrix).

/// A sparse boolean matrix in CSR form: row `u` holds the sorted, unique columns `v` with an
/// edge `u <- v` (u receives from v).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Csr {
    /// Row offsets, length `n + 1`.
    pub offsets: Vec<u32>,
    /// Column indices.
    pub cols: Vec<u32>,
}

impl Csr {
    /// Builds the matrix of `n` nodes from (u, v) pairs (duplicates allowed). Counting sort by
    /// row, then each row sorted and deduplicated in place: no allocation per row.
    ///
    /// Precondition: every `u` and `v` is below `n`.
    pub fn from_pairs(n: usize, pairs: impl IntoIterator<Item = (u32, u32)>) -> Self {
        let pairs: Vec<(u32, u32)> = pairs.into_iter().collect();
        let mut offsets = vec![0u32; n + 1];
        for &(u, _) in &pairs {
            offsets[u as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut cols = vec![0u32; pairs.len()];
        for &(u, v) in &pairs {
            cols[fill[u as usize] as usize] = v;
            fill[u as usize] += 1;
        }
        // Sort and deduplicate each row, compacting towards the front.
        let mut write = 0usize;
        let mut start = 0usize;
        for u in 0..n {
            let end = offsets[u + 1] as usize;
            let row = &mut cols[start..end];
            row.sort_unstable();
            let mut last = None;
            let row_start = write;
            for k in start..end {
                let v = cols[k];
                if last != Some(v) {
                    cols[write] = v;
                    write += 1;
                    last = Some(v);
                }
            }
            offsets[u] = row_start as u32;
            start = end;
        }
        offsets[n] = write as u32;
        cols.truncate(write);
        Csr { offsets, cols }
    }

    /// Number of rows (nodes).
    pub fn num_nodes(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Columns of row `u`.
    pub fn row(&self, u: usize) -> &[u32] {
        &self.cols[self.offsets[u] as usize..self.offsets[u + 1] as usize]
    }

    /// The boolean square: `(u, w)` is an edge when some `v` has `(u, v)` and `(v, w)`.
    pub fn square(&self) -> Csr {
        let n = self.num_nodes();
        let mut mark = vec![u32::MAX; n];
        let mut out = Csr {
            offsets: Vec::with_capacity(n + 1),
            cols: Vec::with_capacity(self.cols.len()),
        };
        out.offsets.push(0);
        for u in 0..n {
            let start = out.cols.len();
            for &v in self.row(u) {
                for &w in self.row(v as usize) {
                    if mark[w as usize] != u as u32 {
                        mark[w as usize] = u as u32;
                        out.cols.push(w);
                    }
                }
            }
            out.cols[start..].sort_unstable();
            out.offsets.push(out.cols.len() as u32);
        }
        out
    }

    /// The edges as (u, v) pairs, row-major.
    pub fn pairs(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.num_nodes()).flat_map(move |u| self.row(u).iter().map(move |&v| (u as u32, v)))
    }
}

/// `levels` matrices: `A`, `A^2`, `A^4`, ..., `A^(2^(levels-1))` (boolean powers).
pub fn dilations(adjacency: Csr, levels: usize) -> Vec<Csr> {
    let mut out = Vec::with_capacity(levels);
    if levels == 0 {
        return out;
    }
    out.push(adjacency);
    while out.len() < levels {
        let next = out.last().expect("non-empty").square();
        out.push(next);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Dense boolean matrix power by repeated multiplication (the reference).
    fn dense_power(n: usize, pairs: &[(u32, u32)], power: usize) -> Vec<Vec<bool>> {
        let mut a = vec![vec![false; n]; n];
        for &(u, v) in pairs {
            a[u as usize][v as usize] = true;
        }
        let mut m = a.clone();
        for _ in 1..power {
            let mut next = vec![vec![false; n]; n];
            for i in 0..n {
                for k in 0..n {
                    if m[i][k] {
                        for j in 0..n {
                            next[i][j] |= a[k][j];
                        }
                    }
                }
            }
            m = next;
        }
        m
    }

    #[test]
    fn chain_hand_computed() {
        // 0 <- 1 <- 2 <- 3 <- 4 (u receives from v = u + 1).
        let a = Csr::from_pairs(5, (0..4).map(|u| (u, u + 1)));
        let d = dilations(a, 3);
        assert_eq!(d[1].pairs().collect::<Vec<_>>(), [(0, 2), (1, 3), (2, 4)]);
        assert_eq!(d[2].pairs().collect::<Vec<_>>(), [(0, 4)]);
    }

    proptest! {
        #[test]
        fn matches_dense_boolean_powers(
            n in 1usize..24,
            raw in proptest::collection::vec((0u32..24, 0u32..24), 0..60),
        ) {
            let pairs: Vec<(u32, u32)> = raw.into_iter().map(|(u, v)| (u % n as u32, v % n as u32)).collect();
            let d = dilations(Csr::from_pairs(n, pairs.iter().copied()), 4);
            for (k, m) in d.iter().enumerate() {
                let dense = dense_power(n, &pairs, 1 << k);
                let mut want: Vec<(u32, u32)> = Vec::new();
                for (u, row) in dense.iter().enumerate() {
                    for (v, &on) in row.iter().enumerate() {
                        if on {
                            want.push((u as u32, v as u32));
                        }
                    }
                }
                prop_assert_eq!(m.pairs().collect::<Vec<_>>(), want, "dilation {}", 1 << k);
            }
        }
    }
}
