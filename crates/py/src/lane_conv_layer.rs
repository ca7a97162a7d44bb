//! The whole fused LaneConv layer of training ([`infer::lane_conv_layer`]), forward and
//! backward, on NumPy views of torch CPU tensors with the GIL released; `cooptraj.nn` wraps it in
//! one `torch.autograd.Function`.

use infer::lane_conv_layer::{backward, forward, Grads, Kept, Tail};
use infer::stacked_lane_conv::{Real, Stacked};
use numpy::{Element, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::{guard, raise, to_py};
use crate::kernels::{array2, c_slice, c_slice_mut, csr_slices, readable, writable};

/// `eps` as `T`, or `ArgumentError` unless it is finite and positive.
fn epsilon<T: Real>(py: Python<'_>, eps: f64, of: impl Fn(f64) -> T) -> PyResult<T> {
    if eps.is_finite() && eps > 0.0 {
        Ok(of(eps))
    } else {
        raise(
            py,
            "ArgumentError",
            format!("eps must be finite and positive, got {eps}"),
        )
    }
}

#[allow(clippy::too_many_arguments)]
fn forward_typed<T: Real + Element>(
    py: Python<'_>,
    (ptr, cols, slots): (&[i64], &[i64], usize),
    (x, w_t, w2, norms): (
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
    ),
    eps: T,
    (y, t, v, stats): (
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
        &Bound<'_, PyAny>,
    ),
    threads: usize,
) -> PyResult<()> {
    let like = |name| (name, "x");
    let (x, w_t) = (
        readable::<T>(py, like("x"), x)?,
        readable::<T>(py, like("w_t"), w_t)?,
    );
    let (w2, norms) = (
        readable::<T>(py, like("w2"), w2)?,
        readable::<T>(py, like("norms"), norms)?,
    );
    let mut y = writable::<T>(py, like("y"), y)?;
    let mut t = writable::<T>(py, like("t"), t)?;
    let mut v = writable::<T>(py, like("v"), v)?;
    let mut stats = writable::<T>(py, like("stats"), stats)?;
    let nodes = x.shape()[0];
    let (x, w_t) = (c_slice(py, "x", &x)?, c_slice(py, "w_t", &w_t)?);
    let tail = Tail {
        w2: c_slice(py, "w2", &w2)?,
        norms: c_slice(py, "norms", &norms)?,
        eps,
    };
    let y = c_slice_mut(py, "y", &mut y)?;
    let kept = Kept {
        t: c_slice_mut(py, "t", &mut t)?,
        v: c_slice_mut(py, "v", &mut v)?,
        stats: c_slice_mut(py, "stats", &mut stats)?,
    };
    let op = Stacked {
        ptr,
        cols,
        nodes,
        slots,
    };
    to_py(
        py,
        py.detach(|| forward(op, x, w_t, tail, y, kept, threads)),
    )
}

/// The fused LaneConv layer `y = ReLU(GN_2(ReLU(GN_1([x | A_1 x | ...] @ w_t)) @ w2^T) + x)`
/// ([`infer::lane_conv_layer::forward`]): `ptr` / `cols` the stacked operator (int64, rows
/// `u * slots + s`), float32 or float64 C-contiguous `x` [N, d], `w_t` [slots * d, d], `w2`
/// [d, d] (`nn.Linear` layout), `norms` [4, d] (GN_1 gain, bias, GN_2 gain, bias), `eps` > 0;
/// writes `y` [N, d] and what the backward reads, `t` and `v` [N, d] and `stats` [N, 4];
/// `threads` >= 1. Bad shapes, dtypes or indices raise `ArgumentError` naming the argument.
#[pyfunction]
#[pyo3(signature = (ptr, cols, slots, x, w_t, w2, norms, eps, y, t, v, stats, threads))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn lane_conv_layer_forward(
    py: Python<'_>,
    ptr: PyReadonlyArray1<'_, i64>,
    cols: PyReadonlyArray1<'_, i64>,
    slots: usize,
    x: &Bound<'_, PyAny>,
    w_t: &Bound<'_, PyAny>,
    w2: &Bound<'_, PyAny>,
    norms: &Bound<'_, PyAny>,
    eps: f64,
    y: &Bound<'_, PyAny>,
    t: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    stats: &Bound<'_, PyAny>,
    threads: usize,
) -> PyResult<()> {
    guard(|| {
        let (ptr, cols) = csr_slices(py, &ptr, &cols)?;
        let op = (ptr, cols, slots);
        let (ins, outs) = ((x, w_t, w2, norms), (y, t, v, stats));
        if array2::<f32>(x).is_some() {
            let eps = epsilon(py, eps, |e| e as f32)?;
            return forward_typed::<f32>(py, op, ins, eps, outs, threads);
        }
        if array2::<f64>(x).is_some() {
            let eps = epsilon(py, eps, |e| e)?;
            return forward_typed::<f64>(py, op, ins, eps, outs, threads);
        }
        raise(
            py,
            "ArgumentError",
            "x must be a 2-D float32 or float64 array".into(),
        )
    })
}

/// The arrays the backward reads besides the operator: `grad`, `x`, `y`, `t`, `v`, `stats`, `w`,
/// `w2`, `norms`.
type BackwardInputs<'a, 'py> = [&'a Bound<'py, PyAny>; 9];
/// The arrays it writes: `gx` and `gw_t` (each optional), `gw2`, `gnorms`.
type BackwardOutputs<'a, 'py> = (
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyAny>>,
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
);

fn backward_typed<T: Real + Element>(
    py: Python<'_>,
    (ptr, cols, slots): (&[i64], &[i64], usize),
    inputs: BackwardInputs<'_, '_>,
    eps: T,
    (gx, gw_t, gw2, gnorms): BackwardOutputs<'_, '_>,
    threads: usize,
) -> PyResult<()> {
    const NAMES: [&str; 9] = ["grad", "x", "y", "t", "v", "stats", "w", "w2", "norms"];
    let arrays = NAMES
        .iter()
        .zip(inputs)
        .map(|(&name, a)| readable::<T>(py, (name, "grad"), a))
        .collect::<PyResult<Vec<_>>>()?;
    let nodes = arrays[0].shape()[0];
    let s = NAMES
        .iter()
        .zip(&arrays)
        .map(|(&name, a)| c_slice(py, name, a))
        .collect::<PyResult<Vec<_>>>()?;
    let like = |name| (name, "grad");
    let mut gx = gx.map(|a| writable::<T>(py, like("gx"), a)).transpose()?;
    let mut gw_t = gw_t
        .map(|a| writable::<T>(py, like("gw_t"), a))
        .transpose()?;
    let mut gw2 = writable::<T>(py, like("gw2"), gw2)?;
    let mut gnorms = writable::<T>(py, like("gnorms"), gnorms)?;
    let grads = Grads {
        x: gx.as_mut().map(|a| c_slice_mut(py, "gx", a)).transpose()?,
        w_t: gw_t
            .as_mut()
            .map(|a| c_slice_mut(py, "gw_t", a))
            .transpose()?,
        w2: c_slice_mut(py, "gw2", &mut gw2)?,
        norms: c_slice_mut(py, "gnorms", &mut gnorms)?,
    };
    let op_t = Stacked {
        ptr,
        cols,
        nodes,
        slots,
    };
    let kept = Kept {
        t: s[3],
        v: s[4],
        stats: s[5],
    };
    let tail = Tail {
        w2: s[7],
        norms: s[8],
        eps,
    };
    to_py(
        py,
        py.detach(|| backward(op_t, s[0], (s[1], s[2]), kept, s[6], tail, grads, threads)),
    )
}

/// The gradients of [`lane_conv_layer_forward`] (`infer::lane_conv_layer::backward`): over the
/// transposed stacked operator (`ptr` / `cols`), from `grad` (dL/dy, [N, d]), the forward's `x`,
/// `y`, `t`, `v` and `stats`, the stacked weights `w` [slots * d, d] (`nn.Linear` blocks), `w2`,
/// `norms` and `eps`, into `gx` [N, d] and `gw_t` [d, slots * d] (each written when given, `None`
/// to skip it), `gw2` [d, d] and `gnorms` [4, d]; `threads` >= 1.
#[pyfunction]
#[pyo3(signature = (
    ptr, cols, slots, grad, x, y, t, v, stats, w, w2, norms, eps, gx, gw_t, gw2, gnorms, threads
))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn lane_conv_layer_backward(
    py: Python<'_>,
    ptr: PyReadonlyArray1<'_, i64>,
    cols: PyReadonlyArray1<'_, i64>,
    slots: usize,
    grad: &Bound<'_, PyAny>,
    x: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    t: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    stats: &Bound<'_, PyAny>,
    w: &Bound<'_, PyAny>,
    w2: &Bound<'_, PyAny>,
    norms: &Bound<'_, PyAny>,
    eps: f64,
    gx: Option<&Bound<'_, PyAny>>,
    gw_t: Option<&Bound<'_, PyAny>>,
    gw2: &Bound<'_, PyAny>,
    gnorms: &Bound<'_, PyAny>,
    threads: usize,
) -> PyResult<()> {
    guard(|| {
        let (ptr, cols) = csr_slices(py, &ptr, &cols)?;
        let op = (ptr, cols, slots);
        let inputs = [grad, x, y, t, v, stats, w, w2, norms];
        let outputs = (gx, gw_t, gw2, gnorms);
        if array2::<f32>(grad).is_some() {
            let eps = epsilon(py, eps, |e| e as f32)?;
            return backward_typed::<f32>(py, op, inputs, eps, outputs, threads);
        }
        if array2::<f64>(grad).is_some() {
            let eps = epsilon(py, eps, |e| e)?;
            return backward_typed::<f64>(py, op, inputs, eps, outputs, threads);
        }
        raise(
            py,
            "ArgumentError",
            "grad must be a 2-D float32 or float64 array".into(),
        )
    })
}
