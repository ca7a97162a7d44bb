//! Python bindings of cooptraj (module `cooptraj._native`).
//!
//! Minimal until the Python package issue: it exposes the version so the package layout, the
//! build and the import path are in place.

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
