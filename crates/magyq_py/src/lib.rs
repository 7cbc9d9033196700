//! Python bindings of magyq (the `magyq._magyq` extension module of the `magyq` wheel).
//!
//! The Python API (`python/magyq/__init__.pyi` documents it): [`filter::PyFilter`] runs a config
//! on numpy arrays with the GIL released, [`read::read`] returns the arrays of any recording
//! the CLI reads, [`metrics`] scores estimates with the BROAD and tyrex metrics. Every error is a
//! Python exception of [`errors`] with the CLI's message; a panic inside a run is caught and
//! raised as `magyq.RunError`, never unwound into Python.

use pyo3::prelude::*;

mod arrays;
mod config;
mod errors;
mod filter;
mod metrics;
mod read;

/// magyq: attitude and heading estimation with pluggable filters (native module).
#[pymodule]
fn _magyq(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MagyqError", py.get_type::<errors::MagyqError>())?;
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add_class::<filter::PyFilter>()?;
    m.add_class::<filter::RunResult>()?;
    m.add_class::<read::PyRecording>()?;
    m.add_function(wrap_pyfunction!(config::presets, m)?)?;
    m.add_function(wrap_pyfunction!(config::preset_toml, m)?)?;
    m.add_function(wrap_pyfunction!(read::read, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::broad_errors, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::tyrex_errors, m)?)?;
    Ok(())
}
