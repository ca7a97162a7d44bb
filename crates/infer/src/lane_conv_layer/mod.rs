//! One whole LaneConv layer of training (SPEC 4.3) as one fused kernel, forward and backward:
//!
//! ```text
//! t = [x | A_1 x | ... | A_R x] @ W_t      (the product of crate::stacked_lane_conv)
//! u = ReLU(GN_1(t))
//! v = u @ W_2^T
//! y = ReLU(GN_2(v) + x)
//! ```
//!
//! GN is `GroupNorm(1, d)` of one node's row: a layer norm over its `d` values (biased variance,
//! `eps` inside the root) with a per-channel gain and bias.
//!
//! The forward runs the rest of the layer on each block of rows right after the block's product,
//! while the block is in cache, and keeps `t`, `v` and each row's two means and inverse standard
//! deviations ([`Kept`]) for the backward. The backward makes two passes: row by row from `dL/dy`
//! to `dL/dt` (with the residual's share of `dL/dx`, and the gradients of `W_2` and of the norms'
//! gains and biases as one partial per chunk), then the product's backward from `dL/dt`, added
//! into `dL/dx`. Chunks and their order are those of the product, so the results are the same bit
//! for bit for any thread count.

use faer::{Accum, MatMut, MatRef};

use crate::error::{Error, Result};
use crate::stacked_lane_conv::{
    backward_into, check_len, chunk_rows, each_chunk, product_seq, transpose_into, Real, Stacked,
};

/// The layer's parameters after the product.
#[derive(Debug, Clone, Copy)]
pub struct Tail<'a, T> {
    /// `W_2`, `[d, d]` row-major as `nn.Linear` stores it (output by input).
    pub w2: &'a [T],
    /// `[4, d]`: GN_1's gain, GN_1's bias, GN_2's gain, GN_2's bias.
    pub norms: &'a [T],
    /// The norms' epsilon, added to the variance (1e-5 in SPEC 4); finite and positive.
    pub eps: T,
}

/// What the forward keeps for the backward, `S` a `&mut [T]` (written by [`forward`]) or a
/// `&[T]` (read by [`backward`]).
#[derive(Debug)]
pub struct Kept<S> {
    /// `t`, the product, `[N, d]`.
    pub t: S,
    /// `v = u @ W_2^T`, `[N, d]`.
    pub v: S,
    /// Per node `[mean of t, 1 / std of t, mean of v, 1 / std of v]`, `[N, 4]`.
    pub stats: S,
}

/// The gradients [`backward`] writes (each overwritten).
#[derive(Debug)]
pub struct Grads<'a, T> {
    /// `dL/dx`, `[N, d]`, when asked for.
    pub x: Option<&'a mut [T]>,
    /// `dL/dW_t` transposed, `[d, slots * d]` (as [`crate::stacked_lane_conv::backward`]), when
    /// asked for.
    pub w_t: Option<&'a mut [T]>,
    /// `dL/dW_2`, `[d, d]` (output by input).
    pub w2: &'a mut [T],
    /// `[4, d]`, in the order of [`Tail::norms`].
    pub norms: &'a mut [T],
}

/// Bytes of the `[rows, d]` arrays one block of the layer's tail walks (about six of them: `t`,
/// `u`, `v`, `y` and `x` forward, as many backward): half of a core's L2 cache.
const TAIL_BLOCK_BYTES: usize = 512 << 10;

/// Nodes per block of the layer: the product's block ([`Stacked`]'s), or fewer, so that the
/// tail's arrays stay in L2 (at least 16).
fn layer_block_rows<T>(op: Stacked<'_>, d: usize) -> usize {
    let tail = TAIL_BLOCK_BYTES / (6 * d * std::mem::size_of::<T>()).max(1);
    op.block_rows::<T>(d).min(tail.max(16))
}

/// Checks the tail's shapes for width `d` and its epsilon.
fn check_tail<T: Real>(tail: &Tail<'_, T>, d: usize) -> Result<()> {
    check_len("w2", tail.w2.len(), d, d)?;
    check_len("norms", tail.norms.len(), 4, d)?;
    if !tail.eps.finite() || tail.eps <= T::default() {
        return Err(Error::invalid("eps", "must be finite and positive"));
    }
    Ok(())
}

/// The width `d` of `x` over `nodes` nodes (`x` non-empty, a multiple of `nodes`).
fn width_of<T>(x: &[T], nodes: usize) -> Result<usize> {
    if nodes == 0 || x.is_empty() || !x.len().is_multiple_of(nodes) {
        return Err(Error::invalid(
            "x",
            format!("{} values for {nodes} nodes", x.len()),
        ));
    }
    Ok(x.len() / nodes)
}

/// `sum_i a[i] * b[i]` in eight interleaved partial sums added in a fixed order: a float sum
/// in one chain does not vectorise (each add waits for the last), which made the norms the
/// slowest part of the layer.
fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::default(); 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: T = {
        let mut t = T::default();
        for (&x, &y) in ca.remainder().iter().zip(cb.remainder()) {
            t += x * y;
        }
        t
    };
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `sum_i a[i]`, as [`dot`] does it.
fn sum_of<T: Real>(a: &[T]) -> T {
    let mut acc = [T::default(); 8];
    let chunks = a.chunks_exact(8);
    let mut tail = T::default();
    for &x in chunks.remainder() {
        tail += x;
    }
    for x in chunks {
        for k in 0..8 {
            acc[k] += x[k];
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// Normalises `row` in place to `(row - mean) / std` and returns `(mean, 1 / std)`.
fn normalise<T: Real>(row: &mut [T], eps: T) -> (T, T) {
    let n = T::of_count(row.len());
    let mean = sum_of(row) / n;
    for v in row.iter_mut() {
        *v -= mean;
    }
    let inv = (dot(row, row) / n + eps).inv_sqrt();
    for v in row.iter_mut() {
        *v *= inv;
    }
    (mean, inv)
}

/// `max(v, 0)`.
fn relu<T: Real>(v: T) -> T {
    if v > T::default() {
        v
    } else {
        T::default()
    }
}

/// The layer forward: `y` `[N, d]` from `x` `[N, d]`, the stacked transposed weights `w_t`
/// `[slots * d, d]` (as [`crate::stacked_lane_conv::forward`]) and `tail`, on `threads` threads;
/// `kept` receives what [`backward`] needs. Every shape is checked
/// ([`Error::InvalidArgument`] naming the argument).
pub fn forward<T: Real>(
    op: Stacked<'_>,
    x: &[T],
    w_t: &[T],
    tail: Tail<'_, T>,
    y: &mut [T],
    kept: Kept<&mut [T]>,
    threads: usize,
) -> Result<()> {
    let n = op.nodes;
    let d = width_of(x, n)?;
    check_tail(&tail, d)?;
    check_len("w_t", w_t.len(), op.slots * d, d)?;
    for (name, a, cols) in [
        ("y", y.len(), d),
        ("t", kept.t.len(), d),
        ("v", kept.v.len(), d),
    ] {
        check_len(name, a, n, cols)?;
    }
    check_len("stats", kept.stats.len(), n, 4)?;
    op.check()?;
    let chunk = chunk_rows(n);
    let items: Vec<_> = y
        .chunks_mut(chunk * d)
        .zip(kept.t.chunks_mut(chunk * d))
        .zip(kept.v.chunks_mut(chunk * d))
        .zip(kept.stats.chunks_mut(chunk * 4))
        .enumerate()
        .collect();
    let w2_t = MatRef::from_row_major_slice(tail.w2, d, d).transpose();
    let (g1, b1) = (&tail.norms[..d], &tail.norms[d..2 * d]);
    let (g2, b2) = (&tail.norms[2 * d..3 * d], &tail.norms[3 * d..]);
    let block = layer_block_rows::<T>(op, d);
    let w_t = MatRef::from_row_major_slice(w_t, op.slots * d, d);
    // Per thread: the block's aggregate and `u`.
    let scratch = || {
        (
            vec![T::default(); block * op.slots * d],
            vec![T::default(); block * d],
        )
    };
    each_chunk(
        items,
        threads,
        scratch,
        |(z, u), c, (((y, t), v), stats)| {
            let first_node = c * chunk;
            for first in (0..y.len() / d).step_by(block) {
                let rows = block.min(y.len() / d - first);
                let u = &mut u[..rows * d];
                let at = first * d..(first + rows) * d;
                // The block's product, then the rest of the layer on it while it is in cache.
                op.product_block(x, w_t, first_node + first, z, &mut t[at.clone()]);
                u.copy_from_slice(&t[at.clone()]);
                for (r, row) in u.chunks_exact_mut(d).enumerate() {
                    let (mean, inv) = normalise(row, tail.eps);
                    stats[(first + r) * 4] = mean;
                    stats[(first + r) * 4 + 1] = inv;
                    for ((o, &g), &b) in row.iter_mut().zip(g1).zip(b1) {
                        *o = relu(*o * g + b);
                    }
                }
                let v = &mut v[at.clone()];
                product_seq(
                    MatMut::from_row_major_slice_mut(v, rows, d),
                    Accum::Replace,
                    MatRef::from_row_major_slice(u, rows, d),
                    w2_t,
                );
                let x = &x[(first_node + first) * d..][..rows * d];
                let y = &mut y[at];
                for (r, ((out, v), x)) in y
                    .chunks_exact_mut(d)
                    .zip(v.chunks_exact(d))
                    .zip(x.chunks_exact(d))
                    .enumerate()
                {
                    out.copy_from_slice(v);
                    let (mean, inv) = normalise(out, tail.eps);
                    stats[(first + r) * 4 + 2] = mean;
                    stats[(first + r) * 4 + 3] = inv;
                    for (((o, &g), &b), &xi) in out.iter_mut().zip(g2).zip(b2).zip(x) {
                        *o = relu(*o * g + b + xi);
                    }
                }
            }
        },
    );
    Ok(())
}

/// The backward of a layer norm with gain `gain` from `g` (`dL/d(output)`) over the normalised
/// row `n`, in place: `g` becomes `dL/d(input) = inv * (h - mean(h) - n * mean(h * n))` with
/// `h = g * gain`; `gain_grad += g * n` and `bias_grad += g` first.
fn norm_backward<T: Real>(
    g: &mut [T],
    n: &[T],
    inv: T,
    gain: &[T],
    (gain_grad, bias_grad): (&mut [T], &mut [T]),
) {
    let count = T::of_count(g.len());
    for ((((gi, &ni), &wi), gw), gb) in g
        .iter_mut()
        .zip(n)
        .zip(gain)
        .zip(gain_grad.iter_mut())
        .zip(bias_grad.iter_mut())
    {
        *gw += *gi * ni;
        *gb += *gi;
        *gi *= wi;
    }
    let (mean_h, mean_hn) = (sum_of(g) / count, dot(g, n) / count);
    for (gi, &ni) in g.iter_mut().zip(n) {
        *gi = inv * (*gi - mean_h - ni * mean_hn);
    }
}

/// The layer backward from `grad` (`dL/dy`, `[N, d]`), the forward's `x`, `y` and `kept`, over
/// the transposed operator `op_t`, the stacked weights `w` (`[slots * d, d]`, as
/// [`crate::stacked_lane_conv::backward`]) and `tail`, on `threads` threads, into `grads`. Shapes
/// are checked as in [`forward`].
#[allow(clippy::too_many_arguments)]
pub fn backward<T: Real>(
    op_t: Stacked<'_>,
    grad: &[T],
    (x, y): (&[T], &[T]),
    kept: Kept<&[T]>,
    w: &[T],
    tail: Tail<'_, T>,
    mut grads: Grads<'_, T>,
    threads: usize,
) -> Result<()> {
    let n = op_t.nodes;
    let d = width_of(x, n)?;
    check_tail(&tail, d)?;
    for (name, a) in [("grad", grad.len()), ("y", y.len()), ("t", kept.t.len())] {
        check_len(name, a, n, d)?;
    }
    check_len("v", kept.v.len(), n, d)?;
    check_len("stats", kept.stats.len(), n, 4)?;
    check_len("gw2", grads.w2.len(), d, d)?;
    check_len("gnorms", grads.norms.len(), 4, d)?;
    if let Some(g) = &grads.x {
        check_len("gx", g.len(), n, d)?;
    }
    let chunk = chunk_rows(n);
    let chunks = n.div_ceil(chunk);
    // Per chunk: dL/dW_2 then the four norm gradients.
    let part = d * d + 4 * d;
    let mut partials = vec![T::default(); chunks * part];
    let mut gt = vec![T::default(); n * d];
    let gx_parts: Vec<Option<&mut [T]>> = match grads.x.as_deref_mut() {
        Some(g) => g.chunks_mut(chunk * d).map(Some).collect(),
        None => (0..chunks).map(|_| None).collect(),
    };
    let items: Vec<_> = gt
        .chunks_mut(chunk * d)
        .zip(partials.chunks_mut(part))
        .zip(gx_parts)
        .enumerate()
        .collect();
    let w2 = MatRef::from_row_major_slice(tail.w2, d, d);
    let block = layer_block_rows::<T>(op_t, d);
    // Per thread: the recomputed `u`, `dL/dv` and its transpose (`[d, rows]`, the row-major left
    // operand of dL/dW_2) and the normalised row.
    let scratch = || {
        let buf = || vec![T::default(); block * d];
        (buf(), buf(), buf(), vec![T::default(); d])
    };
    each_chunk(
        items,
        threads,
        scratch,
        |(u, gv, gv_t, normed), c, ((gt, partial), mut gx)| {
            let first_node = c * chunk;
            let (gw2, gnorms) = partial.split_at_mut(d * d);
            let (gg1, rest) = gnorms.split_at_mut(d);
            let (gb1, rest) = rest.split_at_mut(d);
            let (gg2, gb2) = rest.split_at_mut(d);
            let (g1, b1) = (&tail.norms[..d], &tail.norms[d..2 * d]);
            let g2 = &tail.norms[2 * d..3 * d];
            for first in (0..gt.len() / d).step_by(block) {
                let rows = block.min(gt.len() / d - first);
                let node0 = first_node + first;
                let at = node0 * d..(node0 + rows) * d;
                let (u, gv, gv_t) = (
                    &mut u[..rows * d],
                    &mut gv[..rows * d],
                    &mut gv_t[..rows * d],
                );
                // dL/dy -> the residual's dL/dx and dL/dv; `u` recomputed from `t`.
                for r in 0..rows {
                    let row = (node0 + r) * d..(node0 + r + 1) * d;
                    let s = &kept.stats[(node0 + r) * 4..][..4];
                    let gr = &mut gv[r * d..][..d];
                    for ((o, &gi), &yi) in
                        gr.iter_mut().zip(&grad[row.clone()]).zip(&y[row.clone()])
                    {
                        *o = if yi > T::default() { gi } else { T::default() };
                    }
                    if let Some(gx) = gx.as_deref_mut() {
                        gx[(first + r) * d..][..d].copy_from_slice(gr);
                    }
                    for (o, &vi) in normed.iter_mut().zip(&kept.v[row.clone()]) {
                        *o = (vi - s[2]) * s[3];
                    }
                    norm_backward(gr, normed, s[3], g2, (&mut *gg2, &mut *gb2));
                    let ur = &mut u[r * d..][..d];
                    for (((o, &ti), &g), &b) in ur.iter_mut().zip(&kept.t[row]).zip(g1).zip(b1) {
                        *o = relu((ti - s[0]) * s[1] * g + b);
                    }
                }
                transpose_into(gv, d, gv_t);
                // dL/dW_2 += dL/dv^T u; dL/du = dL/dv @ W_2 (into gt's rows).
                product_seq(
                    MatMut::from_row_major_slice_mut(gw2, d, d),
                    Accum::Add,
                    MatRef::from_row_major_slice(gv_t, d, rows),
                    MatRef::from_row_major_slice(u, rows, d),
                );
                let gu = &mut gt[first * d..][..rows * d];
                product_seq(
                    MatMut::from_row_major_slice_mut(gu, rows, d),
                    Accum::Replace,
                    MatRef::from_row_major_slice(gv, rows, d),
                    w2,
                );
                // dL/du -> dL/dt through the ReLU and GN_1.
                for (r, g) in gu.chunks_exact_mut(d).enumerate() {
                    let s = &kept.stats[(node0 + r) * 4..][..4];
                    for ((gi, &ui), (o, &ti)) in g
                        .iter_mut()
                        .zip(&u[r * d..][..d])
                        .zip(normed.iter_mut().zip(&kept.t[at.start + r * d..][..d]))
                    {
                        if ui <= T::default() {
                            *gi = T::default();
                        }
                        *o = (ti - s[0]) * s[1];
                    }
                    norm_backward(g, normed, s[1], g1, (&mut *gg1, &mut *gb1));
                }
            }
        },
    );
    backward_into(op_t, &gt, x, w, (grads.x, Accum::Add), grads.w_t, threads)?;
    let (gw2, gnorms) = (grads.w2, grads.norms);
    gw2.fill(T::default());
    gnorms.fill(T::default());
    for p in partials.chunks_exact(part) {
        for (o, &v) in gw2.iter_mut().chain(gnorms.iter_mut()).zip(p) {
            *o += v;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
