//! The LaneConv product of training (SPEC 4.3) as one fused kernel, forward and backward:
//! `t = [x | A_1 x | ... | A_R x] @ W_t`, the aggregation and the product done together in
//! cache-sized blocks of rows, so that the `[N, S * d]` aggregate is never whole in memory.
//!
//! The operator is stacked: one 0/1 CSR pattern ([`Stacked`]) whose row `u * S + s` holds the
//! sources of node `u` in slot `s` (slot 0 the centre, `u` itself; slot `1 + r` relation `r`), so
//! that the rows of nodes `first..end` aggregate into the `[end - first, S * d]` block that one
//! matmul multiplies by the stacked weights. The backward runs over the transposed pattern (row
//! `v * S + s` holds the targets `u` of `v`'s edges in slot `s`): with `P = A^T g`,
//! `dL/dx = P @ W` and `dL/dW_t = x^T P`.
//!
//! Work is split into equal chunks of nodes whose number depends on the node count only
//! ([`chunk_rows`]), whatever the thread count: each thread takes a contiguous run of chunks, a
//! chunk's blocks run in order with single-threaded matmuls, and the weight gradient is the sum of
//! one partial per chunk, added in chunk order. So the results are the same bit for bit for any
//! `threads`.

use faer::linalg::matmul::matmul;
use faer::traits::ComplexField;
use faer::{Accum, MatMut, MatRef, Par};

use crate::csr::check_pattern;
use crate::error::{Error, Result};

/// Bytes of one block's aggregate, `[B, S * d]`: 512 KiB, half of a core's L2 cache on the
/// machines measured (BENCHMARKS.md, "Training step": 256 KiB to 16 MiB were tried).
pub const BLOCK_BYTES: usize = 512 << 10;
/// The fewest nodes of a block: wide rows (d = 256) still get blocks of 256 nodes, so that each
/// block's matmul reads the stacked weights once for enough rows to stay compute-bound.
pub const MIN_BLOCK_ROWS: usize = 256;
/// The fewest nodes of a chunk (the unit of a thread's work and of the weight gradient's partial
/// sums) when a product has several.
pub const MIN_CHUNK_ROWS: usize = 1024;
/// The most chunks of one product: this bounds the threads one product uses and the memory of the
/// weight gradient's partials (`MAX_CHUNKS * d_in * slots * d_out` values).
pub const MAX_CHUNKS: usize = 16;

/// Nodes per chunk for a product over `nodes` nodes (at least 1): the nodes split into a power of
/// two of equal chunks (the last one shorter by the rounding), as many as [`MIN_CHUNK_ROWS`]
/// allows and at most [`MAX_CHUNKS`]. A power of two, so that 2, 4 or 8 threads get the same
/// number of chunks each; a function of `nodes` alone, so that the sums do not depend on the
/// thread count.
pub fn chunk_rows(nodes: usize) -> usize {
    let most = (nodes / MIN_CHUNK_ROWS).clamp(1, MAX_CHUNKS);
    let chunks = 1usize << most.ilog2();
    nodes.div_ceil(chunks).max(1)
}

/// A real scalar the kernels run on: `f32` or `f64`.
pub trait Real:
    ComplexField
    + Copy
    + Default
    + PartialOrd
    + std::ops::AddAssign
    + std::ops::MulAssign
    + std::ops::SubAssign
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + Send
    + Sync
{
    /// 1.
    const ONE: Self;
    /// `n` as this type.
    fn of_count(n: usize) -> Self;
    /// `1 / sqrt(self)`.
    fn inv_sqrt(self) -> Self;
    /// Neither NaN nor infinite.
    fn finite(self) -> bool;
}

/// [`Real`] for the primitive float types.
macro_rules! impl_real {
    ($($t:ty),*) => {$(
        impl Real for $t {
            const ONE: Self = 1.0;
            fn of_count(n: usize) -> Self {
                n as $t
            }
            fn inv_sqrt(self) -> Self {
                1.0 / self.sqrt()
            }
            fn finite(self) -> bool {
                self.is_finite()
            }
        }
    )*};
}

impl_real!(f32, f64);

/// A stacked 0/1 operator over `nodes` nodes and `slots` slots: row `u * slots + s`, columns
/// (node ids) `cols[ptr[row]..ptr[row + 1]]`.
#[derive(Debug, Clone, Copy)]
pub struct Stacked<'a> {
    /// Row pointers, `[nodes * slots + 1]`.
    pub ptr: &'a [i64],
    /// Column (node) of each entry.
    pub cols: &'a [i64],
    /// Number of nodes (the rows of `x` and of the output).
    pub nodes: usize,
    /// Slots per node, at least 1.
    pub slots: usize,
}

impl Stacked<'_> {
    /// Checks the pattern: `slots >= 1`, `nodes * slots` rows, columns in `[0, nodes)`.
    pub(crate) fn check(&self) -> Result<()> {
        if self.slots == 0 {
            return Err(Error::invalid("slots", "must be at least 1"));
        }
        let rows = self.nodes.checked_mul(self.slots).ok_or_else(|| {
            Error::invalid(
                "slots",
                format!("{} nodes x {} slots overflow", self.nodes, self.slots),
            )
        })?;
        check_pattern(self.ptr, self.cols, rows, self.nodes)
    }

    /// Nodes per block for rows of `width` values of `T`, at most a chunk's.
    pub(crate) fn block_rows<T>(&self, width: usize) -> usize {
        let row_bytes = self.slots * width * std::mem::size_of::<T>();
        (BLOCK_BYTES / row_bytes.max(1))
            .max(MIN_BLOCK_ROWS)
            .min(chunk_rows(self.nodes))
    }

    /// `z = ` the aggregate of nodes `first..first + z.len() / (slots * width)`: per row, the
    /// sum of the `x` rows its columns name, in column order (zero without columns).
    pub(crate) fn aggregate<T: Real>(&self, x: &[T], width: usize, first: usize, z: &mut [T]) {
        let row0 = first * self.slots;
        for (i, out) in z.chunks_exact_mut(width).enumerate() {
            let (a, b) = (self.ptr[row0 + i] as usize, self.ptr[row0 + i + 1] as usize);
            out.fill(T::default());
            for &c in &self.cols[a..b] {
                for (o, &v) in out.iter_mut().zip(&x[c as usize * width..][..width]) {
                    *o += v;
                }
            }
        }
    }
}

/// `dst = a @ b` (`Accum::Replace`) or `dst += a @ b` (`Accum::Add`) on the calling thread: the
/// kernels run their threads over chunks, never inside one product.
pub(crate) fn product_seq<T: Real>(
    dst: MatMut<'_, T>,
    accum: Accum,
    a: MatRef<'_, T>,
    b: MatRef<'_, T>,
) {
    matmul(dst, accum, a, b, T::ONE, Par::Seq);
}

/// `dst = src^T` for `src` row-major `[rows, cols]` (`rows = src.len() / cols`) and `dst`
/// `[cols, rows]`, in tiles of 16 x 16 so that neither side is walked with a long stride.
pub(crate) fn transpose_into<T: Copy>(src: &[T], cols: usize, dst: &mut [T]) {
    const TILE: usize = 16;
    let rows = src.len() / cols.max(1);
    for r0 in (0..rows).step_by(TILE) {
        let r1 = (r0 + TILE).min(rows);
        for c0 in (0..cols).step_by(TILE) {
            for c in c0..(c0 + TILE).min(cols) {
                let out = &mut dst[c * rows..][r0..r1];
                for (o, r) in out.iter_mut().zip(r0..r1) {
                    *o = src[r * cols + c];
                }
            }
        }
    }
}

impl Stacked<'_> {
    /// `dst = ` (the aggregate of the `dst.len() / d_out` nodes from `first`) `@ w_t`, through the
    /// scratch `z` (at least `rows * slots * d_in` values); `w_t` is `[slots * d_in, d_out]`.
    pub(crate) fn product_block<T: Real>(
        &self,
        x: &[T],
        w_t: MatRef<'_, T>,
        first: usize,
        z: &mut [T],
        dst: &mut [T],
    ) {
        let (k, d_out) = (w_t.nrows(), w_t.ncols());
        let rows = dst.len() / d_out.max(1);
        let z = &mut z[..rows * k];
        self.aggregate(x, k / self.slots, first, z);
        product_seq(
            MatMut::from_row_major_slice_mut(dst, rows, d_out),
            Accum::Replace,
            MatRef::from_row_major_slice(z, rows, k),
            w_t,
        );
    }
}

/// Checks that `a` holds `rows x cols` values; `name` names it in the error.
pub(crate) fn check_len(name: &'static str, a: usize, rows: usize, cols: usize) -> Result<()> {
    match rows.checked_mul(cols) {
        Some(n) if n == a => Ok(()),
        _ => Err(Error::invalid(
            name,
            format!("{a} values, expected {rows} x {cols}"),
        )),
    }
}

/// Runs `work(scratch, chunk, item)` once for every `(chunk, item)` of `items` on up to `threads`
/// threads, the calling thread one of them, each thread taking the next chunk not yet taken; a
/// thread's `scratch` comes from `scratch()` and serves all its chunks. A thread slowed by others
/// (torch's OpenMP workers spin on a core for a while after each parallel region) takes fewer
/// chunks. Which thread computes a chunk does not change its result.
pub(crate) fn each_chunk<I: Send, S>(
    items: Vec<(usize, I)>,
    threads: usize,
    scratch: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize, I) + Sync,
) {
    let workers = threads.clamp(1, items.len().max(1));
    let queue = std::sync::Mutex::new(items.into_iter());
    let drain = || {
        let mut buf = scratch();
        loop {
            // A poisoned lock still holds a valid iterator: take it back rather than panic.
            let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
            match next {
                Some((c, item)) => work(&mut buf, c, item),
                None => break,
            }
        }
    };
    std::thread::scope(|s| {
        for _ in 1..workers {
            s.spawn(drain);
        }
        drain();
    });
}

/// The forward product: `out[u] = sum_s (A_s x)[u] @ w_t[s * d_in..][..d_in]`, for `x`
/// `[nodes, d_in]`, the stacked transposed weights `w_t` `[slots * d_in, d_out]` and `out`
/// `[nodes, d_out]`, all row-major, on `threads` threads (0 is taken as 1; at most one per chunk,
/// [`chunk_rows`]). Every shape and index is
/// checked ([`Error::InvalidArgument`] naming the argument).
pub fn forward<T: Real>(
    op: Stacked<'_>,
    x: &[T],
    w_t: &[T],
    d_out: usize,
    out: &mut [T],
    threads: usize,
) -> Result<()> {
    op.check()?;
    let n = op.nodes;
    if n == 0 {
        return check_len("out", out.len(), 0, d_out);
    }
    if !x.len().is_multiple_of(n) || x.is_empty() {
        return Err(Error::invalid(
            "x",
            format!("{} values for {n} nodes", x.len()),
        ));
    }
    let d_in = x.len() / n;
    let k = op.slots * d_in;
    check_len("w_t", w_t.len(), k, d_out)?;
    check_len("out", out.len(), n, d_out)?;
    let w_t = MatRef::from_row_major_slice(w_t, k, d_out);
    let block = op.block_rows::<T>(d_in);
    let chunk = chunk_rows(n);
    let items: Vec<_> = out.chunks_mut(chunk * d_out).enumerate().collect();
    let scratch = || vec![T::default(); block * k];
    each_chunk(items, threads, scratch, |z, c, part| {
        let first_node = c * chunk;
        let end_node = (first_node + chunk).min(n);
        for first in (first_node..end_node).step_by(block) {
            let rows = block.min(end_node - first);
            let dst = &mut part[(first - first_node) * d_out..][..rows * d_out];
            op.product_block(x, w_t, first, z, dst);
        }
    });
    Ok(())
}

/// The gradients of [`forward`] from `grad` (`dL/dt`, `[nodes, d_out]`), over the transposed
/// operator `op_t`: `gx = (A^T grad) @ w` (`w` the stacked weights `[slots * d_out, d_in]`,
/// `gx` `[nodes, d_in]`) and `gw_t = x^T (A^T grad)` (`[d_in, slots * d_out]`, overwritten),
/// each only when asked for. Shapes and indices are checked as in [`forward`].
pub fn backward<T: Real>(
    op_t: Stacked<'_>,
    grad: &[T],
    x: &[T],
    w: &[T],
    gx: Option<&mut [T]>,
    gw_t: Option<&mut [T]>,
    threads: usize,
) -> Result<()> {
    backward_into(op_t, grad, x, w, (gx, Accum::Replace), gw_t, threads)
}

/// [`backward`], with `gx` overwritten (`Accum::Replace`) or added to (`Accum::Add`).
pub(crate) fn backward_into<T: Real>(
    op_t: Stacked<'_>,
    grad: &[T],
    x: &[T],
    w: &[T],
    (gx, gx_accum): (Option<&mut [T]>, Accum),
    gw_t: Option<&mut [T]>,
    threads: usize,
) -> Result<()> {
    op_t.check()?;
    let n = op_t.nodes;
    if n == 0 {
        if let Some(g) = gw_t {
            g.fill(T::default());
        }
        return Ok(());
    }
    let (d_out, d_in) = (grad.len() / n, x.len() / n);
    check_len("grad", grad.len(), n, d_out.max(1))?;
    check_len("x", x.len(), n, d_in.max(1))?;
    let k = op_t.slots * d_out;
    check_len("w", w.len(), k, d_in)?;
    if let Some(g) = &gx {
        check_len("gx", g.len(), n, d_in)?;
    }
    if let Some(g) = &gw_t {
        check_len("gw_t", g.len(), d_in, k)?;
    }
    let want_w = gw_t.is_some();
    let chunk = chunk_rows(n);
    let chunks = n.div_ceil(chunk);
    let wk = if want_w { d_in * k } else { 0 };
    // One partial weight gradient per chunk, summed in chunk order below.
    let mut partials = vec![T::default(); chunks * wk];
    let block = op_t.block_rows::<T>(d_out);
    let w = MatRef::from_row_major_slice(w, k, d_in);
    // Per chunk: its rows of `gx` (if asked for) and its partial.
    let gx_parts: Vec<Option<&mut [T]>> = match gx {
        Some(g) => g.chunks_mut(chunk * d_in).map(Some).collect(),
        None => (0..chunks).map(|_| None).collect(),
    };
    let gw_parts = partials
        .chunks_mut(wk.max(1))
        .map(Some)
        .chain(std::iter::repeat_with(|| None));
    let items: Vec<_> = gx_parts.into_iter().zip(gw_parts).enumerate().collect();
    // A thread's aggregate block and, for the weight gradient, its block of `x` transposed,
    // `[d_in, rows]` row-major: faer multiplies a row-major left operand faster here than the
    // transposed view of `x` (BENCHMARKS.md).
    let scratch = || {
        let xt = vec![T::default(); if want_w { block * d_in } else { 0 }];
        (vec![T::default(); block * k], xt)
    };
    each_chunk(
        items,
        threads,
        scratch,
        |(buf, xt), c, (mut gx_part, mut gw_part)| {
            let first_node = c * chunk;
            let end_node = (first_node + chunk).min(n);
            for first in (first_node..end_node).step_by(block) {
                let rows = block.min(end_node - first);
                let p = &mut buf[..rows * k];
                op_t.aggregate(grad, d_out, first, p);
                let p = MatRef::from_row_major_slice(p, rows, k);
                if let Some(g) = gx_part.as_deref_mut() {
                    let dst = &mut g[(first - first_node) * d_in..][..rows * d_in];
                    product_seq(
                        MatMut::from_row_major_slice_mut(dst, rows, d_in),
                        gx_accum,
                        p,
                        w,
                    );
                }
                if let Some(gw) = gw_part.as_deref_mut() {
                    let xt = &mut xt[..rows * d_in];
                    transpose_into(&x[first * d_in..][..rows * d_in], d_in, xt);
                    product_seq(
                        MatMut::from_row_major_slice_mut(gw, d_in, k),
                        Accum::Add,
                        MatRef::from_row_major_slice(xt, d_in, rows),
                        p,
                    );
                }
            }
        },
    );
    if let Some(g) = gw_t {
        g.fill(T::default());
        for part in partials.chunks_exact(wk) {
            for (o, &v) in g.iter_mut().zip(part) {
                *o += v;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests;
