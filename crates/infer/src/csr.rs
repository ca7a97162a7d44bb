//! Row sums over a 0/1 sparse pattern in CSR form: the aggregation of a LaneConv layer
//! (SPEC 4.3), `out[r] = sum of x[c] over the columns c of row r`.
//!
//! The trainer's fast LaneConv calls [`sum_rows`] (through `cooptraj._native`) for its forward
//! and backward aggregations, where torch's `sparse.mm` zero-fills and reduces far slower; the
//! inference engine uses the same kernel. Each output row is one independent sum in column
//! order, so the result is the same bit for bit whatever `threads` is.

use crate::error::{Error, Result};

/// A CSR pattern with `rows` rows and entries in columns `< n_cols`, all values 1.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Csr {
    /// Row pointers, `[rows + 1]`: non-decreasing, from 0 to `cols.len()`.
    pub ptr: Vec<i64>,
    /// Column index of each entry, row by row.
    pub cols: Vec<i64>,
}

/// The most rows a pattern may have ([`csr_from_pairs`]): 2^26 = 67,108,864 nodes, 200 times
/// the lane nodes of a paper batch of 64 of the largest real scenes; its row pointers take
/// 512 MiB.
pub const MAX_ROWS: usize = 1 << 26;

/// The CSR of the entries `(rows[i], cols[i])` of a `n_rows`-row pattern, by a stable counting
/// sort: within a row, entries keep their input order (and so the order of their sums in
/// [`sum_rows`]). Preconditions: `rows.len() == cols.len()`, `n_rows <= MAX_ROWS` and every row
/// in `[0, n_rows)`; each is an [`Error::InvalidArgument`] otherwise.
pub fn csr_from_pairs(rows: &[i64], cols: &[i64], n_rows: usize) -> Result<Csr> {
    if n_rows > MAX_ROWS {
        return Err(Error::invalid(
            "n_rows",
            format!("{n_rows} is outside 0..={MAX_ROWS}"),
        ));
    }
    if rows.len() != cols.len() {
        return Err(Error::invalid(
            "cols",
            format!("{} entries for {} rows", cols.len(), rows.len()),
        ));
    }
    let mut ptr = vec![0i64; n_rows + 1];
    for (i, &r) in rows.iter().enumerate() {
        let r = usize::try_from(r)
            .ok()
            .filter(|&r| r < n_rows)
            .ok_or_else(|| {
                Error::invalid(
                    "rows",
                    format!("entry {i} is row {r}, outside [0, {n_rows})"),
                )
            })?;
        ptr[r + 1] += 1;
    }
    for r in 0..n_rows {
        ptr[r + 1] += ptr[r];
    }
    let mut next: Vec<i64> = ptr[..n_rows].to_vec();
    let mut sorted = vec![0i64; cols.len()];
    for (&r, &c) in rows.iter().zip(cols) {
        let slot = &mut next[r as usize];
        sorted[*slot as usize] = c;
        *slot += 1;
    }
    Ok(Csr { ptr, cols: sorted })
}

/// Checks that `ptr` and `cols` form a CSR of `rows` rows over `n_cols` columns.
pub(crate) fn check_pattern(ptr: &[i64], cols: &[i64], rows: usize, n_cols: usize) -> Result<()> {
    if ptr.len() != rows + 1 {
        return Err(Error::invalid(
            "ptr",
            format!(
                "{} row pointers for {rows} output rows (want rows + 1)",
                ptr.len()
            ),
        ));
    }
    if ptr[0] != 0 || ptr[rows] != cols.len() as i64 {
        return Err(Error::invalid(
            "ptr",
            format!(
                "must run from 0 to {} (the number of columns given), runs from {} to {}",
                cols.len(),
                ptr[0],
                ptr[rows]
            ),
        ));
    }
    if let Some(r) = ptr.windows(2).position(|w| w[1] < w[0]) {
        return Err(Error::invalid("ptr", format!("decreases at row {r}")));
    }
    // Branch-free range check: the sign bit of `!c & (c - n)` is set exactly when 0 <= c < n.
    let n = n_cols as i64;
    if cols.iter().fold(i64::MIN, |acc, &c| acc & (!c & (c - n))) >= 0 {
        let (i, c) = cols
            .iter()
            .enumerate()
            .find(|(_, &c)| !(0..n).contains(&c))
            .expect("an entry is out of range");
        return Err(Error::invalid(
            "cols",
            format!("entry {i} is column {c}, outside [0, {n_cols})"),
        ));
    }
    Ok(())
}

/// `out[r, :] = sum over k in ptr[r]..ptr[r + 1] of x[cols[k], :]`, rows of `width` values,
/// row-major; a row without entries is zero. `threads` (at least 1) split the output rows into
/// contiguous parts; the sums do not depend on it.
///
/// Preconditions, checked: `width >= 1`; `x.len()` and `out.len()` are multiples of `width`;
/// `ptr` has `out.len() / width + 1` non-decreasing entries from 0 to `cols.len()`; every
/// column is a row of `x`.
pub fn sum_rows<T>(
    ptr: &[i64],
    cols: &[i64],
    x: &[T],
    width: usize,
    out: &mut [T],
    threads: usize,
) -> Result<()>
where
    T: Copy + Default + std::ops::AddAssign + Send + Sync,
{
    if width == 0 || !x.len().is_multiple_of(width) || !out.len().is_multiple_of(width) {
        return Err(Error::invalid(
            "width",
            format!(
                "{width} does not divide x ({}) and out ({})",
                x.len(),
                out.len()
            ),
        ));
    }
    let rows = out.len() / width;
    check_pattern(ptr, cols, rows, x.len() / width)?;
    let parts = threads.clamp(1, rows.max(1));
    let per_part = rows.div_ceil(parts).max(1);
    let run = |first: usize, part: &mut [T]| {
        for (i, row) in part.chunks_exact_mut(width).enumerate() {
            let (a, z) = (ptr[first + i] as usize, ptr[first + i + 1] as usize);
            row.fill(T::default());
            for &c in &cols[a..z] {
                let src = &x[c as usize * width..][..width];
                for (o, &v) in row.iter_mut().zip(src) {
                    *o += v;
                }
            }
        }
    };
    if parts == 1 {
        run(0, out);
        return Ok(());
    }
    std::thread::scope(|s| {
        for (p, part) in out.chunks_mut(per_part * width).enumerate() {
            let run = &run;
            s.spawn(move || run(p * per_part, part));
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: a dense 0/1 matrix times x.
    fn dense_reference(rows: &[i64], cols: &[i64], n_rows: usize, x: &[f64], w: usize) -> Vec<f64> {
        let mut out = vec![0.0; n_rows * w];
        for (&r, &c) in rows.iter().zip(cols) {
            for j in 0..w {
                out[r as usize * w + j] += x[c as usize * w + j];
            }
        }
        out
    }

    #[test]
    fn a_hand_made_pattern() {
        // rows: 0 <- {2, 0}, 1 <- {}, 2 <- {1, 1}
        let csr = csr_from_pairs(&[2, 0, 2, 0], &[1, 2, 1, 0], 3).unwrap();
        assert_eq!(csr.ptr, vec![0, 2, 2, 4]);
        assert_eq!(csr.cols, vec![2, 0, 1, 1]);
        let x = [1.0f32, 10.0, 2.0, 20.0, 3.0, 30.0];
        let mut out = [f32::NAN; 6];
        sum_rows(&csr.ptr, &csr.cols, &x, 2, &mut out, 1).unwrap();
        assert_eq!(out, [4.0, 40.0, 0.0, 0.0, 4.0, 40.0]);
    }

    #[test]
    fn equals_the_dense_product_on_random_patterns_for_any_thread_count() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move |m: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % m
        };
        for case in 0..20 {
            let (n_rows, n_cols, w) =
                (1 + next(300) as usize, 1 + next(200) as usize, 1 + case % 5);
            let e = next(1000) as usize;
            let rows: Vec<i64> = (0..e).map(|_| next(n_rows as u64) as i64).collect();
            let cols: Vec<i64> = (0..e).map(|_| next(n_cols as u64) as i64).collect();
            let x: Vec<f64> = (0..n_cols * w).map(|_| next(1000) as f64 - 500.0).collect();
            let csr = csr_from_pairs(&rows, &cols, n_rows).unwrap();
            let want = dense_reference(&rows, &cols, n_rows, &x, w);
            for threads in [1, 2, 3, 8] {
                let mut out = vec![f64::NAN; n_rows * w];
                sum_rows(&csr.ptr, &csr.cols, &x, w, &mut out, threads).unwrap();
                assert_eq!(out, want, "case {case}, {threads} threads");
            }
        }
    }

    #[test]
    fn entries_keep_their_order_within_a_row() {
        // float sums are order-dependent: 1e8 + 1 - 1e8 differs from 1e8 - 1e8 + 1 in f32
        let csr = csr_from_pairs(&[0, 0, 0], &[0, 1, 2], 1).unwrap();
        let x = [1e8f32, 1.0, -1e8];
        let mut out = [0.0f32];
        sum_rows(&csr.ptr, &csr.cols, &x, 1, &mut out, 4).unwrap();
        assert_eq!(out[0], (1e8f32 + 1.0) - 1e8);
    }

    #[test]
    fn bad_patterns_are_named() {
        let err = |r: Result<()>| r.unwrap_err().to_string();
        let x = [0.0f32; 4];
        let mut out = [0.0f32; 4];
        assert!(err(sum_rows(&[0, 1], &[0], &x, 2, &mut out, 1)).contains("ptr"));
        assert!(err(sum_rows(&[0, 1, 2], &[0], &x, 2, &mut out, 1)).contains("ptr"));
        assert!(err(sum_rows(&[0, 3, 2], &[0, 1], &x, 2, &mut out, 1)).contains("decreases"));
        assert!(err(sum_rows(&[0, 1, 2], &[0, 2], &x, 2, &mut out, 1)).contains("column 2"));
        assert!(err(sum_rows(&[0, 1, 2], &[-1, 0], &x, 2, &mut out, 1)).contains("column -1"));
        assert!(err(sum_rows(&[0, 0, 0], &[], &x, 3, &mut out, 1)).contains("width"));
        assert!(err(sum_rows(&[0, 0, 0], &[], &x, 0, &mut out, 1)).contains("width"));
        let e = csr_from_pairs(&[0, 5], &[0, 0], 3).unwrap_err().to_string();
        assert!(e.contains("rows") && e.contains("row 5"), "{e}");
        assert!(csr_from_pairs(&[0], &[], 3).is_err());
    }

    #[test]
    fn empty_outputs_and_empty_rows() {
        let mut out: [f32; 0] = [];
        sum_rows(&[0], &[], &[1.0f32], 1, &mut out, 2).unwrap();
        let mut out = [5.0f32; 3];
        sum_rows(&[0, 0, 0, 0], &[], &[] as &[f32], 1, &mut out, 2).unwrap();
        assert_eq!(out, [0.0; 3]);
    }
}
