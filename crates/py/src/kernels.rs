//! The trainer's native kernels, on NumPy views of torch CPU tensors with the GIL released: the
//! fused LaneConv product of `cooptraj.nn.layers` ([`infer::stacked_lane_conv`], forward and
//! backward), and the row sums and CSR construction under it ([`infer::csr`]).

use infer::csr::{csr_from_pairs, sum_rows};
use infer::stacked_lane_conv::{backward, forward, Real, Stacked};
use numpy::{
    Element, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::{guard, raise, to_py};

/// A NumPy int64 vector owned by Python.
type Int64Array<'py> = Bound<'py, PyArray1<i64>>;

/// `ArgumentError` naming `name` unless its array is C-contiguous (row-major: a Fortran-ordered
/// array is contiguous too, but its rows are not runs of memory).
fn require_c_order(py: Python<'_>, name: &str, c_contiguous: bool) -> PyResult<()> {
    if c_contiguous {
        Ok(())
    } else {
        raise(py, "ArgumentError", format!("{name} must be C-contiguous"))
    }
}

/// The slices of a CSR pattern's `ptr` and `cols`, each checked C-contiguous.
pub(crate) fn csr_slices<'a>(
    py: Python<'_>,
    ptr: &'a PyReadonlyArray1<'_, i64>,
    cols: &'a PyReadonlyArray1<'_, i64>,
) -> PyResult<(&'a [i64], &'a [i64])> {
    require_c_order(py, "ptr", ptr.is_c_contiguous())?;
    require_c_order(py, "cols", cols.is_c_contiguous())?;
    Ok((slice_of(ptr.as_slice()), slice_of(cols.as_slice())))
}

/// The data of an array checked by [`require_c_order`].
fn slice_of<T: Element>(a: Result<&[T], numpy::AsSliceError>) -> &[T] {
    a.expect("a C-contiguous array has a slice")
}

fn sum_rows_typed<T: Element + Copy + Default + std::ops::AddAssign + Send + Sync>(
    py: Python<'_>,
    ptr: &[i64],
    cols: &[i64],
    x: PyReadonlyArray2<'_, T>,
    mut out: PyReadwriteArray2<'_, T>,
    threads: usize,
) -> PyResult<()> {
    let (width, out_width) = (x.shape()[1], out.shape()[1]);
    if width != out_width {
        return raise(
            py,
            "ArgumentError",
            format!("x has {width} columns, out {out_width}"),
        );
    }
    require_c_order(py, "x", x.is_c_contiguous())?;
    require_c_order(py, "out", out.is_c_contiguous())?;
    let x = slice_of(x.as_slice());
    let out = out
        .as_slice_mut()
        .expect("a C-contiguous array has a slice");
    let r = py.detach(|| sum_rows(ptr, cols, x, width, out, threads));
    to_py(py, r)
}

/// `out[r] = sum of x[cols[k]] for k in ptr[r]..ptr[r + 1]` for float32 or float64 `x` [N, d]
/// and `out` [R, d] (written in place), int64 `ptr` [R + 1] and `cols`; `threads` >= 1. Bad
/// shapes or indices raise `ArgumentError` naming the argument.
#[pyfunction]
#[pyo3(signature = (ptr, cols, x, out, threads))]
pub(crate) fn csr_sum_rows(
    py: Python<'_>,
    ptr: PyReadonlyArray1<'_, i64>,
    cols: PyReadonlyArray1<'_, i64>,
    x: &Bound<'_, PyAny>,
    out: &Bound<'_, PyAny>,
    threads: usize,
) -> PyResult<()> {
    guard(|| {
        let (ptr, cols) = csr_slices(py, &ptr, &cols)?;
        if let (Ok(x), Ok(out)) = (x.extract(), out.extract()) {
            return sum_rows_typed::<f32>(py, ptr, cols, x, out, threads);
        }
        if let (Ok(x), Ok(out)) = (x.extract(), out.extract()) {
            return sum_rows_typed::<f64>(py, ptr, cols, x, out, threads);
        }
        raise(
            py,
            "ArgumentError",
            "x and out must be 2-D writable arrays of one dtype, float32 or float64".into(),
        )
    })
}

/// The CSR (`ptr` [n_rows + 1], `cols`) of the 0/1 pattern with entries `(rows[i], cols[i])`,
/// int64, by a stable counting sort (a row keeps its entries' input order).
#[pyfunction]
pub(crate) fn csr_from_coo<'py>(
    py: Python<'py>,
    rows: PyReadonlyArray1<'py, i64>,
    cols: PyReadonlyArray1<'py, i64>,
    n_rows: i64,
) -> PyResult<(Int64Array<'py>, Int64Array<'py>)> {
    guard(|| {
        // Negative counts reach here as i64 so that the error names `n_rows`, not an overflow.
        let n_rows = usize::try_from(n_rows).or_else(|_| {
            raise(
                py,
                "ArgumentError",
                format!(
                    "invalid argument n_rows: {n_rows} is outside 0..={}",
                    infer::csr::MAX_ROWS
                ),
            )
        })?;
        require_c_order(py, "rows", rows.is_c_contiguous())?;
        require_c_order(py, "cols", cols.is_c_contiguous())?;
        let (rows, cols) = (slice_of(rows.as_slice()), slice_of(cols.as_slice()));
        let csr = to_py(py, py.detach(|| csr_from_pairs(rows, cols, n_rows)))?;
        Ok((
            PyArray1::from_vec(py, csr.ptr),
            PyArray1::from_vec(py, csr.cols),
        ))
    })
}

/// A C-contiguous 2-D array of `T` (read-only), or `None` when `a` is another kind of array.
pub(crate) fn array2<'py, T: Element>(a: &Bound<'py, PyAny>) -> Option<PyReadonlyArray2<'py, T>> {
    a.extract().ok()
}

/// The slice of a 2-D array checked C-contiguous, named `name` in the error.
pub(crate) fn c_slice<'a, T: Element>(
    py: Python<'_>,
    name: &str,
    a: &'a PyReadonlyArray2<'_, T>,
) -> PyResult<&'a [T]> {
    require_c_order(py, name, a.is_c_contiguous())?;
    Ok(slice_of(a.as_slice()))
}

/// The writable slice of a 2-D array of `T`, named `name` in the error.
pub(crate) fn c_slice_mut<'a, T: Element>(
    py: Python<'_>,
    name: &str,
    a: &'a mut PyReadwriteArray2<'_, T>,
) -> PyResult<&'a mut [T]> {
    require_c_order(py, name, a.is_c_contiguous())?;
    Ok(a.as_slice_mut().expect("a C-contiguous array has a slice"))
}

fn lane_conv_forward_typed<T: Real + Element>(
    py: Python<'_>,
    (ptr, cols, slots): (&[i64], &[i64], usize),
    x: PyReadonlyArray2<'_, T>,
    w_t: PyReadonlyArray2<'_, T>,
    mut out: PyReadwriteArray2<'_, T>,
    threads: usize,
) -> PyResult<()> {
    let nodes = x.shape()[0];
    let d_out = out.shape()[1];
    let (x, w_t) = (c_slice(py, "x", &x)?, c_slice(py, "w_t", &w_t)?);
    let out = c_slice_mut(py, "out", &mut out)?;
    let op = Stacked {
        ptr,
        cols,
        nodes,
        slots,
    };
    to_py(py, py.detach(|| forward(op, x, w_t, d_out, out, threads)))
}

/// The fused LaneConv product `out = [x | A_1 x | ... | A_R x] @ w_t`
/// ([`infer::stacked_lane_conv::forward`]): `ptr` / `cols` the stacked operator (int64, rows
/// `u * slots + s`), float32 or float64 `x` [N, d_in], `w_t` [slots * d_in, d_out] and `out`
/// [N, d_out] (written in place); `threads` >= 1. Bad shapes or indices raise `ArgumentError`
/// naming the argument.
#[pyfunction]
#[pyo3(signature = (ptr, cols, slots, x, w_t, out, threads))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn lane_conv_forward(
    py: Python<'_>,
    ptr: PyReadonlyArray1<'_, i64>,
    cols: PyReadonlyArray1<'_, i64>,
    slots: usize,
    x: &Bound<'_, PyAny>,
    w_t: &Bound<'_, PyAny>,
    out: &Bound<'_, PyAny>,
    threads: usize,
) -> PyResult<()> {
    guard(|| {
        let (ptr, cols) = csr_slices(py, &ptr, &cols)?;
        let op = (ptr, cols, slots);
        if let (Some(x), Some(w), Ok(o)) = (array2(x), array2(w_t), out.extract()) {
            return lane_conv_forward_typed::<f32>(py, op, x, w, o, threads);
        }
        if let (Some(x), Some(w), Ok(o)) = (array2(x), array2(w_t), out.extract()) {
            return lane_conv_forward_typed::<f64>(py, op, x, w, o, threads);
        }
        raise(
            py,
            "ArgumentError",
            "x, w_t and out must be 2-D arrays of one dtype, float32 or float64 (out writable)"
                .into(),
        )
    })
}

/// The gradients of [`lane_conv_forward`] (`infer::stacked_lane_conv::backward`): over the
/// transposed stacked operator (`ptr` / `cols`), from `grad` [N, d_out], `x` [N, d_in] and the
/// stacked weights `w` [slots * d_out, d_in], into `gx` [N, d_in] and `gw_t`
/// [d_in, slots * d_out] (each written in place when given, `None` to skip it); `threads` >= 1.
#[pyfunction]
#[pyo3(signature = (ptr, cols, slots, grad, x, w, gx, gw_t, threads))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn lane_conv_backward(
    py: Python<'_>,
    ptr: PyReadonlyArray1<'_, i64>,
    cols: PyReadonlyArray1<'_, i64>,
    slots: usize,
    grad: &Bound<'_, PyAny>,
    x: &Bound<'_, PyAny>,
    w: &Bound<'_, PyAny>,
    gx: Option<&Bound<'_, PyAny>>,
    gw_t: Option<&Bound<'_, PyAny>>,
    threads: usize,
) -> PyResult<()> {
    guard(|| {
        let (ptr, cols) = csr_slices(py, &ptr, &cols)?;
        let op = (ptr, cols, slots);
        if array2::<f32>(grad).is_some() {
            return lane_conv_backward_typed::<f32>(py, op, (grad, x, w), gx, gw_t, threads);
        }
        if array2::<f64>(grad).is_some() {
            return lane_conv_backward_typed::<f64>(py, op, (grad, x, w), gx, gw_t, threads);
        }
        raise(
            py,
            "ArgumentError",
            "grad must be a 2-D float32 or float64 array".into(),
        )
    })
}

/// A 2-D array of `T` named `name`, or `ArgumentError` (`T` is the dtype of the argument `like`).
pub(crate) fn readable<'py, T: Element>(
    py: Python<'_>,
    (name, like): (&str, &str),
    a: &Bound<'py, PyAny>,
) -> PyResult<PyReadonlyArray2<'py, T>> {
    array2(a).map_or_else(
        || {
            raise(
                py,
                "ArgumentError",
                format!("{name} must be a 2-D array of the dtype of {like}"),
            )
        },
        Ok,
    )
}

/// A writable 2-D array of `T` named `name`, or `ArgumentError` (`T` the dtype of `like`).
pub(crate) fn writable<'py, T: Element>(
    py: Python<'_>,
    (name, like): (&str, &str),
    a: &Bound<'py, PyAny>,
) -> PyResult<PyReadwriteArray2<'py, T>> {
    a.extract().or_else(|_| {
        raise(
            py,
            "ArgumentError",
            format!("{name} must be a writable 2-D array of the dtype of {like}"),
        )
    })
}

fn lane_conv_backward_typed<T: Real + Element>(
    py: Python<'_>,
    (ptr, cols, slots): (&[i64], &[i64], usize),
    (grad, x, w): (&Bound<'_, PyAny>, &Bound<'_, PyAny>, &Bound<'_, PyAny>),
    gx: Option<&Bound<'_, PyAny>>,
    gw_t: Option<&Bound<'_, PyAny>>,
    threads: usize,
) -> PyResult<()> {
    let (grad, x, w) = (
        readable::<T>(py, ("grad", "grad"), grad)?,
        readable::<T>(py, ("x", "grad"), x)?,
        readable::<T>(py, ("w", "grad"), w)?,
    );
    let mut gx = gx
        .map(|a| writable::<T>(py, ("gx", "grad"), a))
        .transpose()?;
    let mut gw_t = gw_t
        .map(|a| writable::<T>(py, ("gw_t", "grad"), a))
        .transpose()?;
    let nodes = grad.shape()[0];
    let (grad, x, w) = (
        c_slice(py, "grad", &grad)?,
        c_slice(py, "x", &x)?,
        c_slice(py, "w", &w)?,
    );
    let gx = gx.as_mut().map(|a| c_slice_mut(py, "gx", a)).transpose()?;
    let gw_t = gw_t
        .as_mut()
        .map(|a| c_slice_mut(py, "gw_t", a))
        .transpose()?;
    let op = Stacked {
        ptr,
        cols,
        nodes,
        slots,
    };
    to_py(
        py,
        py.detach(|| backward(op, grad, x, w, gx, gw_t, threads)),
    )
}
