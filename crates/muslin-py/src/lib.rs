//! `muslin._muslin`: the Python extension module (PyO3). Thin bindings over
//! muslin-core, muslin-formats and the CLI's output writer: scenes are read
//! or built with the same functions as the `muslin` command, runs write the
//! same files, and errors carry the same messages (docs/python.md).
//!
//! Units are SI: metres, kilograms, seconds; angles in degrees where the
//! scene files take degrees.

mod arrays;
mod errors;
mod fabric;
mod scene;
mod simulation;

use pyo3::prelude::*;

/// Sets the number of worker threads of the engine (rayon's global pool).
/// Only possible before the first simulation step of the process; returns
/// the count in use (which is `threads` unless the pool had already started).
#[pyfunction]
#[pyo3(signature = (threads))]
fn set_threads(threads: usize) -> PyResult<usize> {
    if threads == 0 {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "threads must be at least 1",
        ));
    }
    // An error means the pool already runs; its size stays.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    Ok(rayon::current_num_threads())
}

/// Worker threads of the engine.
#[pyfunction]
fn threads() -> usize {
    rayon::current_num_threads()
}

#[pymodule]
fn _muslin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<fabric::PyFabric>()?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_function(wrap_pyfunction!(scene::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::sew, m)?)?;
    m.add_function(wrap_pyfunction!(scene::demo, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(threads, m)?)?;
    Ok(())
}
