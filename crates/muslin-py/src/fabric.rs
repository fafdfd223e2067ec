//! `muslin.Fabric`: a fabric's parameters, SI, per unit of fabric
//! (muslin_core::Fabric).

use crate::errors;
use muslin_core::{Fabric, Friction};
use pyo3::prelude::*;

/// A fabric, as measured; every field SI (see docs/python.md).
#[pyclass(name = "Fabric", module = "muslin._muslin", eq)]
#[derive(Clone, PartialEq)]
pub struct PyFabric {
    pub inner: Fabric,
}

fn friction_parts(f: &Friction) -> (&'static str, f64, f64) {
    match *f {
        Friction::Paper { fraction } => ("paper", fraction, fraction),
        Friction::Coulomb {
            static_coefficient,
            kinetic_coefficient,
        } => ("coulomb", static_coefficient, kinetic_coefficient),
    }
}

#[pymethods]
impl PyFabric {
    /// Keyword-only; a parameter left out keeps its value in `base`
    /// (`"default"`: `Fabric::default()`, a light knit, 10 N/m; `"sewing"`:
    /// the `muslin sew` interlock knit). `friction` is the Coulomb
    /// coefficient (static and kinetic unless `friction_kinetic` is given),
    /// or with `friction_model="paper"` the paper's fraction in [0, 1].
    #[new]
    #[pyo3(signature = (*, base = "default", density = None, thickness = None, stretch_warp = None,
        stretch_weft = None, shear = None, bending = None, stretch_damping = None, damping = None,
        drag = None, friction = None, friction_kinetic = None, friction_model = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        base: &str,
        density: Option<f64>,
        thickness: Option<f64>,
        stretch_warp: Option<f64>,
        stretch_weft: Option<f64>,
        shear: Option<f64>,
        bending: Option<f64>,
        stretch_damping: Option<f64>,
        damping: Option<f64>,
        drag: Option<f64>,
        friction: Option<f64>,
        friction_kinetic: Option<f64>,
        friction_model: Option<&str>,
    ) -> PyResult<PyFabric> {
        let mut f = match base {
            "default" => Fabric::default(),
            "sewing" => muslin_formats::sew::sewing_fabric(),
            other => {
                return Err(errors::scene(format!(
                    "fabric: expected base \"default\" or \"sewing\", found \"{other}\""
                )))
            }
        };
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut f.density, density);
        set(&mut f.thickness, thickness);
        set(&mut f.stretch_warp, stretch_warp);
        set(&mut f.stretch_weft, stretch_weft);
        set(&mut f.shear, shear);
        set(&mut f.bending, bending);
        set(&mut f.stretch_damping, stretch_damping);
        set(&mut f.damping, damping);
        set(&mut f.drag, drag);
        let (mode, s, k) = friction_parts(&f.friction);
        let mode = friction_model.unwrap_or(mode);
        let s = friction.unwrap_or(s);
        let k = friction_kinetic.or(friction).unwrap_or(k);
        f.friction = match mode {
            "coulomb" => Friction::Coulomb {
                static_coefficient: s,
                kinetic_coefficient: k,
            },
            "paper" => Friction::Paper { fraction: s },
            other => {
                return Err(errors::scene(format!(
                    "fabric.friction: expected friction_model \"coulomb\" or \"paper\", found \"{other}\""
                )))
            }
        };
        f.validate().map_err(errors::scene)?;
        Ok(PyFabric { inner: f })
    }

    /// From a dict with the keys of a scene file's `[fabric]` table
    /// (docs/scene-format.md), e.g. `{"density": 0.2, "friction": {"mode":
    /// "coulomb", "static_coefficient": 0.4, "kinetic_coefficient": 0.3}}`;
    /// missing keys take `Fabric::default()`'s values.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<PyFabric> {
        let text: String = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
        let f: Fabric =
            serde_json::from_str(&text).map_err(|e| errors::scene(format!("fabric: {e}")))?;
        f.validate().map_err(errors::scene)?;
        Ok(PyFabric { inner: f })
    }

    /// The fields as a dict (the keys of a scene file's `[fabric]` table).
    fn to_dict(&self, py: Python<'_>) -> PyResult<PyObject> {
        let text = serde_json::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
    }

    /// Areal density [kg/m²].
    #[getter]
    fn density(&self) -> f64 {
        self.inner.density
    }
    /// Thickness [m]: particles are held this far off object faces.
    #[getter]
    fn thickness(&self) -> f64 {
        self.inner.thickness
    }
    /// Tensile stiffness along the warp [N/m].
    #[getter]
    fn stretch_warp(&self) -> f64 {
        self.inner.stretch_warp
    }
    /// Tensile stiffness along the weft [N/m].
    #[getter]
    fn stretch_weft(&self) -> f64 {
        self.inner.stretch_weft
    }
    /// In-plane shear stiffness [N/m].
    #[getter]
    fn shear(&self) -> f64 {
        self.inner.shear
    }
    /// Bending rigidity [N·m].
    #[getter]
    fn bending(&self) -> f64 {
        self.inner.bending
    }
    /// Strain-rate damping [N·s/m].
    #[getter]
    fn stretch_damping(&self) -> f64 {
        self.inner.stretch_damping
    }
    /// Medium damping [1/s].
    #[getter]
    fn damping(&self) -> f64 {
        self.inner.damping
    }
    /// Air drag coefficient (dimensionless).
    #[getter]
    fn drag(&self) -> f64 {
        self.inner.drag
    }
    /// Static Coulomb coefficient, or the paper's fraction.
    #[getter]
    fn friction(&self) -> f64 {
        friction_parts(&self.inner.friction).1
    }
    /// Kinetic Coulomb coefficient (the paper's fraction for "paper").
    #[getter]
    fn friction_kinetic(&self) -> f64 {
        friction_parts(&self.inner.friction).2
    }
    /// "coulomb" or "paper".
    #[getter]
    fn friction_model(&self) -> &'static str {
        friction_parts(&self.inner.friction).0
    }

    fn __repr__(&self) -> String {
        let f = &self.inner;
        let (mode, s, k) = friction_parts(&f.friction);
        format!(
            "Fabric(density={}, thickness={}, stretch_warp={}, stretch_weft={}, shear={}, \
             bending={}, stretch_damping={}, damping={}, drag={}, friction={}, \
             friction_kinetic={}, friction_model={:?})",
            f.density,
            f.thickness,
            f.stretch_warp,
            f.stretch_weft,
            f.shear,
            f.bending,
            f.stretch_damping,
            f.damping,
            f.drag,
            s,
            k,
            mode
        )
    }
}
