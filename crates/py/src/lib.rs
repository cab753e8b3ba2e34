//! Python bindings of `gid`: the native part (`gid._gid`) of the `gid` Python package.
//!
//! * [`model::Model`]: a rigid-body model from a URDF and the algorithms of `gid-rbd` on numpy
//!   `float64` arrays (`rnea`, `crba`, `aba`, ...), each call reusing the model's own `Data`.
//! * [`controller::Controller`]: a GID controller from a spec file (or TOML text, or a
//!   scenario's `[controller]`), one cycle per `compute(q, v)`, targets, gains and tasks by name.
//! * [`closed_loop::ClosedLoop`] and [`closed_loop::run`]: `gid-loop`'s closed loop stepped from
//!   Python, and a scenario run with overrides, its summary as a dict and its log as columns.
//!
//! Every error is a Python exception carrying the Rust error's message: `ValueError` for bad
//! input (it names the file, key, joint, link or task), `OSError` for a file that cannot be read.
//! This crate is a leaf: no crate of the workspace depends on it.

use pyo3::prelude::*;

mod closed_loop;
mod controller;
mod convert;
mod model;

/// The native module `gid._gid` (re-exported by the `gid` package).
#[pymodule]
fn _gid(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<closed_loop::ClosedLoop>()?;
    m.add_function(wrap_pyfunction!(closed_loop::run, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
