//! One GATv2Conv attention (PyG's `GATv2Conv((d, d) -> C, heads = H, concat, edge_dim, no self
//! loops)`): for an edge `j -> i`, `z = LeakyReLU_0.2(lin_l x_j + lin_r x_i + lin_edge e_ji)` per
//! head, score `s = att . z`; per target and head, `alpha = exp(s - max) / (sum exp(s - max) +
//! 1e-16)` over its incoming edges; `a_i = sum alpha lin_l x_j + bias`. A target with no incoming
//! edge gets `a = bias`.

use super::edges::FusionEdges;
use super::exp::exp_or_zero;
use crate::dense::Linear;
use crate::weights::Weights;

/// LeakyReLU slope of GATv2Conv.
const NEGATIVE_SLOPE: f32 = 0.2;
/// PyG's softmax adds this to each denominator.
const SOFTMAX_EPS: f32 = 1e-16;

/// One GATv2Conv.
#[derive(Debug, Clone)]
pub(super) struct Attention {
    pub(super) lin_l: Linear,
    pub(super) lin_r: Linear,
    pub(super) lin_edge: Linear,
    /// `[H, C]`.
    pub(super) att: Weights,
    /// `[H * C]`.
    pub(super) bias: Weights,
}

impl Attention {
    /// Adds the attention's weighted sums (without its bias) to `h` (`[N_dst, d]`), target by
    /// target, from the projected sources `xl` (`[sources, d]`), targets `xr` (`[targets, d]`)
    /// and edge features `xe` (`[E, d]`); `heads` divides `d`.
    pub(super) fn attend(
        &self,
        (d, heads): (usize, usize),
        edges: &FusionEdges,
        (xl, xr, xe): (&[f32], &[f32], &[f32]),
        h: &mut [f32],
        scores: &mut Vec<f32>,
        z_buf: &mut Vec<f32>,
    ) {
        let c = d / heads;
        let a = self.att.as_slice();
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
