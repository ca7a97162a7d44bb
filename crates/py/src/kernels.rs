//! The trainer's native kernels: the LaneConv aggregation of `cooptraj.nn.layers` (row sums over
//! a CSR pattern, [`infer::csr`]), on NumPy views of torch CPU tensors, with the GIL released.

use infer::csr::{csr_from_pairs, sum_rows};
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
        require_c_order(py, "ptr", ptr.is_c_contiguous())?;
        require_c_order(py, "cols", cols.is_c_contiguous())?;
        let (ptr, cols) = (slice_of(ptr.as_slice()), slice_of(cols.as_slice()));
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
