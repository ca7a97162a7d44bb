//! Row-wise building blocks on `[N, C]` row-major arrays: `Linear` (a faer matmul),
//! GroupNorm(1, C) per row and ReLU.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use crate::error::{Error, Result};
use crate::export::Export;
use crate::weights::Weights;

thread_local! {
    /// How this thread's matmuls split: `Par::Seq` unless a caller chose otherwise with
    /// [`with_matmul_par`].
    static MATMUL_PAR: std::cell::Cell<Par> = const { std::cell::Cell::new(Par::Seq) };
}

/// The parallelism of this thread's matmuls.
pub(crate) fn matmul_par() -> Par {
    MATMUL_PAR.with(|p| p.get())
}

/// Runs `f` with this thread's matmuls split as `par` (each output block by one thread: the
/// same sums as `Par::Seq`), restoring the previous setting after.
pub(crate) fn with_matmul_par<R>(par: Par, f: impl FnOnce() -> R) -> R {
    let old = MATMUL_PAR.with(|p| p.replace(par));
    let result = f();
    MATMUL_PAR.with(|p| p.set(old));
    result
}

/// GroupNorm epsilon (SPEC 4).
pub const GN_EPS: f32 = 1e-5;

/// `y = x W^T (+ b)`, PyTorch's `nn.Linear`.
#[derive(Debug, Clone)]
pub struct Linear {
    /// `[n_out, n_in]` row-major.
    pub weight: Weights,
    /// `[n_out]`, if the layer has a bias.
    pub bias: Option<Weights>,
    /// Input width.
    pub n_in: usize,
    /// Output width.
    pub n_out: usize,
    /// For narrow inputs (`n_in <= SMALL_INPUT`), the weight transposed, `[n_in, n_out]`: such a
    /// product runs as `n_in` scaled row additions, which beats a GEMM's packing.
    narrow: Option<Vec<f32>>,
}

/// The widest input [`Linear::apply`] multiplies without a GEMM.
const SMALL_INPUT: usize = 8;

impl Linear {
    /// `name.weight` (and `name.bias` if `bias`) of an export, `[n_out, n_in]`.
    pub fn from_export(
        export: &Export,
        name: &str,
        n_in: usize,
        n_out: usize,
        bias: bool,
    ) -> Result<Self> {
        let weight = export.weights(&format!("{name}.weight"))?;
        let bias = if bias {
            Some(export.weights(&format!("{name}.bias"))?)
        } else {
            None
        };
        Self::new(weight, bias, n_in, n_out)
    }

    /// A layer from its values (`[n_out, n_in]` and `[n_out]`); checks the lengths.
    pub fn new(weight: Weights, bias: Option<Weights>, n_in: usize, n_out: usize) -> Result<Self> {
        if weight.len() != n_in * n_out || bias.as_ref().is_some_and(|b| b.len() != n_out) {
            return Err(Error::invalid(
                "weight",
                format!("does not fit [{n_out}, {n_in}]"),
            ));
        }
        let narrow = (n_in <= SMALL_INPUT).then(|| {
            let w = weight.as_slice();
            (0..n_in * n_out)
                .map(|i| w[(i % n_out) * n_in + i / n_out])
                .collect()
        });
        Ok(Linear {
            weight,
            bias,
            n_in,
            n_out,
            narrow,
        })
    }

    /// `out = x W^T + b` for `rows` rows of `x`; `accumulate` adds to `out` instead.
    pub fn apply(&self, x: &[f32], rows: usize, out: &mut [f32], accumulate: bool) {
        debug_assert_eq!(x.len(), rows * self.n_in);
        debug_assert_eq!(out.len(), rows * self.n_out);
        if rows == 0 {
            return;
        }
        if let Some(wt) = &self.narrow {
            for (o, xr) in out
                .chunks_exact_mut(self.n_out)
                .zip(x.chunks_exact(self.n_in))
            {
                match (&self.bias, accumulate) {
                    (Some(b), false) => o.copy_from_slice(b),
                    (Some(b), true) => o.iter_mut().zip(b.iter()).for_each(|(v, b)| *v += b),
                    (None, false) => o.fill(0.0),
                    (None, true) => {}
                }
                for (&xv, w) in xr.iter().zip(wt.chunks_exact(self.n_out)) {
                    for (v, &w) in o.iter_mut().zip(w) {
                        *v += xv * w;
                    }
                }
            }
            return;
        }
        let accum = if accumulate {
            Accum::Add
        } else {
            Accum::Replace
        };
        matmul(
            MatMut::from_row_major_slice_mut(out, rows, self.n_out),
            accum,
            MatRef::from_row_major_slice(x, rows, self.n_in),
            MatRef::from_row_major_slice(&self.weight, self.n_out, self.n_in).transpose(),
            1.0,
            matmul_par(),
        );
        if let Some(b) = &self.bias {
            for row in out.chunks_exact_mut(self.n_out) {
                for (v, b) in row.iter_mut().zip(b.iter()) {
                    *v += b;
                }
            }
        }
    }
}

/// GroupNorm(1, C) weights.
#[derive(Debug, Clone)]
pub struct GroupNorm {
    /// `[C]`.
    pub weight: Weights,
    /// `[C]`.
    pub bias: Weights,
}

impl GroupNorm {
    /// `name.weight`, `name.bias` of an export.
    pub fn from_export(export: &Export, name: &str) -> Result<Self> {
        Ok(GroupNorm {
            weight: export.weights(&format!("{name}.weight"))?,
            bias: export.weights(&format!("{name}.bias"))?,
        })
    }

    /// Normalises each row of `x` (`[N, C]`) over its C values (mean, then the biased variance
    /// of the deviations, in f32 with eight partial sums), then applies the per-channel affine
    /// map.
    pub fn apply_rows(&self, x: &mut [f32]) {
        let c = self.weight.len();
        let (w, b) = (self.weight.as_slice(), self.bias.as_slice());
        for row in x.chunks_exact_mut(c) {
            let mean = sum8(row.iter().copied()) / c as f32;
            let var = sum8(row.iter().map(|&v| (v - mean) * (v - mean))) / c as f32;
            let inv = 1.0 / (var + GN_EPS).sqrt();
            for ((v, &w), &b) in row.iter_mut().zip(w).zip(b) {
                *v = (*v - mean) * inv * w + b;
            }
        }
    }
}

/// A sum in eight interleaved partial sums (which the compiler keeps in one SIMD register).
fn sum8(values: impl Iterator<Item = f32>) -> f32 {
    let mut acc = [0f32; 8];
    for (i, v) in values.enumerate() {
        acc[i % 8] += v;
    }
    acc.iter().sum()
}

/// `x = max(x, 0)` in place.
pub fn relu(x: &mut [f32]) {
    for v in x {
        *v = v.max(0.0);
    }
}
