//! Array-likes from Python (lists, tuples, arrays of any numeric dtype) as
//! numpy arrays of the dtype the engine needs (`numpy.asarray`: no copy
//! when the array already is one).

use numpy::{Element, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn as_array2<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    dtype: &str,
    what: &str,
) -> PyResult<PyReadonlyArray2<'py, T>> {
    let py = obj.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", dtype)?;
    let a = py
        .import("numpy")?
        .call_method("asarray", (obj,), Some(&kwargs))?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 2 {
        return Err(crate::errors::scene(format!(
            "{what}: expected a 2-dimensional array, got {ndim} dimensions"
        )));
    }
    a.extract()
}

pub fn f64_2<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArray2<'py, f64>> {
    as_array2(obj, "float64", what)
}

pub fn i64_2<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArray2<'py, i64>> {
    as_array2(obj, "int64", what)
}
