//! `voxpack._voxpack`, the extension module under the `voxpack` Python
//! package (python/voxpack/): the library's run folder and session, its
//! arrays and its shapes, called in process (never the command line).
//! The Python side (`voxpack/__init__.py`) gives the public API and its
//! documentation; this module is its engine room.
//!
//! - [`runs`]: `run`, `load`, `resume`, `verify`.
//! - [`packing`]: `_Packing`, a packed box and the arrays made from it.
//! - [`watch`]: Ctrl-C and progress while the GIL is released.
//! - [`scene_arg`]: a scene as a path, TOML text or a dict.
//! - [`shape`]: one shape measured.
//! - [`errors`]: library errors as the package's exceptions.

mod errors;
mod packing;
mod runs;
mod scene_arg;
mod shape;
mod watch;

use pyo3::prelude::*;

#[pymodule]
fn _voxpack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<packing::RawPacking>()?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::load, m)?)?;
    m.add_function(wrap_pyfunction!(runs::resume, m)?)?;
    m.add_function(wrap_pyfunction!(runs::verify, m)?)?;
    m.add_function(wrap_pyfunction!(shape::shape, m)?)?;
    Ok(())
}
