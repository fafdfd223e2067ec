//! `muslin.Simulation`: a built model and its state, stepped from Python.
//!
//! Positions, velocities and contact forces are numpy views of the state's
//! own buffers (no copy): the engine never replaces those buffers
//! (`State::clone_from` keeps them), so a view stays valid, and shows the
//! current state, for as long as the simulation lives (the view keeps it
//! alive). Views are read-only; `set_positions` / `set_velocities` write.

use crate::errors;
use crate::scene::PyScene;
use glam::DVec3;
use muslin_cli::output::{self, FrameWriter};
use muslin_core::Simulation;
use muslin_formats::scenes::{BuiltScene, StepPlan};
use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::npyffi::NPY_ARRAY_WRITEABLE;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A piece's name, particle range and triangle range (start, end).
type PieceSpan = (String, (usize, usize), (usize, usize));

/// Below this many particles and triangles a single step runs on the
/// calling thread (the engine's loops below 16 384 items run inline: see
/// `muslin_core::forces`); larger ones step on a pool worker, as `run`.
const INLINE_ITEMS: usize = 16_384;

/// Time between progress updates and Ctrl-C checks during `run`.
const POLL: Duration = Duration::from_millis(100);

#[pyclass(name = "Simulation", module = "muslin._muslin")]
pub struct PySimulation {
    sim: Simulation,
    scene: BuiltScene,
    /// Frames being recorded: (folder, writer).
    frames: Option<(PathBuf, FrameWriter)>,
    /// The state buffers views were made of: (positions, velocities,
    /// contact forces) pointers, checked after every step.
    buffers: [usize; 3],
}

/// Marks a numpy array read-only.
fn read_only<T, D>(a: &Bound<'_, numpy::PyArray<T, D>>) {
    // SAFETY: `a` is a live array we just made; clearing a flag bit is
    // what `a.flags.writeable = False` does.
    unsafe {
        (*a.as_array_ptr()).flags &= !NPY_ARRAY_WRITEABLE;
    }
}

fn vec3_rows(v: &PyReadonlyArray2<'_, f64>, n: usize, what: &str) -> PyResult<Vec<DVec3>> {
    if v.shape() != [n, 3] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({n}, 3), got {:?}",
            v.shape()
        )));
    }
    let rows: Vec<DVec3> = v
        .as_array()
        .rows()
        .into_iter()
        .map(|r| DVec3::new(r[0], r[1], r[2]))
        .collect();
    if !rows.iter().all(|p| p.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: expected finite numbers"
        )));
    }
    Ok(rows)
}

fn json_to_py(py: Python<'_>, value: &serde_json::Value) -> PyResult<PyObject> {
    let text = value.to_string();
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

impl PySimulation {
    pub fn build(py: Python<'_>, scene: BuiltScene) -> PyResult<PySimulation> {
        let model = py
            .allow_threads(|| scene.builder.build())
            .map_err(errors::model)?;
        let sim = scene.simulation(model);
        let mut s = PySimulation {
            sim,
            scene,
            frames: None,
            buffers: [0; 3],
        };
        s.buffers = s.pointers();
        Ok(s)
    }

    fn pointers(&self) -> [usize; 3] {
        let st = &self.sim.state;
        [
            st.positions.as_ptr() as usize,
            st.velocities.as_ptr() as usize,
            st.contact_forces.as_ptr() as usize,
        ]
    }

    /// After steps: views must still point at the state's buffers.
    fn check_buffers(&self) {
        // A moved buffer would leave numpy views dangling: stop rather than
        // let Python read freed memory (the engine keeps them; tested).
        assert_eq!(
            self.pointers(),
            self.buffers,
            "muslin: the state's buffers moved; numpy views would dangle"
        );
    }

    fn blow_up_error(&self, py: Python<'_>) -> PyResult<PyErr> {
        let b = self.sim.blow_up.as_ref().expect("called after a blow-up");
        let err = errors::BlowUpError::new_err(format!(
            "the simulation blew up at step {}: {}",
            b.step, b.reason
        ));
        err.value(py).setattr("report", self.report_dict(py)?)?;
        Ok(err)
    }

    fn report_value(&self) -> serde_json::Value {
        let report = self.sim.report();
        let mut value = serde_json::to_value(&report).unwrap_or_default();
        if let serde_json::Value::Object(map) = &mut value {
            map.insert("scene".into(), self.scene.name.clone().into());
            map.insert(
                "muslin_version".into(),
                env!("CARGO_PKG_VERSION").to_string().into(),
            );
            map.insert("threads".into(), rayon::current_num_threads().into());
            let imports: serde_json::Map<String, serde_json::Value> = self
                .scene
                .imports
                .iter()
                .map(|(n, r)| (n.clone(), serde_json::to_value(r).unwrap_or_default()))
                .collect();
            map.insert("imports".into(), imports.into());
        }
        value
    }

    fn report_dict(&self, py: Python<'_>) -> PyResult<PyObject> {
        json_to_py(py, &self.report_value())
    }

    /// A scene small enough that the engine runs every loop of a step
    /// inline: it steps on the calling thread.
    fn inline(&self) -> bool {
        let m = &self.sim.model;
        m.particle_count().max(m.triangles.len()) < INLINE_ITEMS
    }

    /// Steps at most `max_steps`, until settled if asked, in chunks of
    /// about [`POLL`] with the GIL released; between chunks, on the calling
    /// thread (the main thread is the one that can see Ctrl-C), checks for
    /// signals and reports progress. Chunks change nothing in the result:
    /// the run's state is all in the simulation.
    fn advance(
        &mut self,
        py: Python<'_>,
        max_steps: u64,
        until_settled: bool,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let inline = self.inline();
        let mut done = 0u64;
        let mut failure: Option<PyErr> = None;
        while done < max_steps {
            let remaining = max_steps - done;
            let frames = &mut self.frames;
            let sim = &mut self.sim;
            let stepped = py.allow_threads(|| {
                let t0 = Instant::now();
                let mut k = 0u64;
                let mut after = |s: &Simulation| {
                    if let Some((_, w)) = frames.as_mut() {
                        w.after_step(s);
                    }
                };
                if inline {
                    loop {
                        sim.step();
                        after(sim);
                        k += 1;
                        if t0.elapsed() >= POLL
                            || k >= remaining
                            || sim.blow_up.is_some()
                            || (until_settled && sim.is_settled())
                        {
                            break;
                        }
                    }
                } else {
                    sim.run_control(remaining, until_settled, |s| {
                        after(s);
                        k += 1;
                        t0.elapsed() < POLL
                    });
                }
                k
            });
            done += stepped;
            self.check_buffers();
            if let Err(e) = py.check_signals() {
                failure = Some(e);
                break;
            }
            if let Some(cb) = progress {
                let s = &self.sim;
                let ke = s.last_step().kinetic_energy / s.model.total_mass();
                if let Err(e) = cb.call1((done, s.state.time, ke)) {
                    failure = Some(e);
                    break;
                }
            }
            let end = self.sim.blow_up.is_some() || (until_settled && self.sim.is_settled());
            if stepped == 0 || end {
                break;
            }
        }
        if let Some(e) = failure {
            return Err(e);
        }
        if self.sim.blow_up.is_some() {
            return Err(self.blow_up_error(py)?);
        }
        Ok(())
    }
}

#[pymethods]
impl PySimulation {
    /// A simulation of `scene` (same as `scene.simulation()`).
    #[new]
    fn new(py: Python<'_>, scene: &PyScene) -> PyResult<PySimulation> {
        PySimulation::build(py, scene.resolved())
    }

    /// Takes `n` steps of `dt` (stops early and raises `BlowUpError` if the
    /// simulation blows up; the state is then the last good one).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        if self.sim.blow_up.is_some() {
            return Err(self.blow_up_error(py)?);
        }
        if n == 1 && self.frames.is_none() && self.inline() {
            // The fast path: one step on this thread, the GIL held (the
            // engine runs loops this small inline, no pool hand-over).
            self.sim.step();
            self.check_buffers();
            if self.sim.blow_up.is_some() {
                return Err(self.blow_up_error(py)?);
            }
            return Ok(());
        }
        self.advance(py, n, false, None)
    }

    /// Runs and returns the report (as `report()`). `until="settled"`:
    /// until the settle criterion holds, at most `max_steps` more steps
    /// (default: the scene's cap); `steps=N`: exactly N more steps; neither:
    /// the scene's plan (`steps`, or until settled within `max_steps`,
    /// counted from step 0). `progress`: True for a progress bar (tqdm), or
    /// a callable `f(steps_done, time_s, kinetic_energy_per_kg)` called
    /// about ten times a second. Ctrl-C stops the run (KeyboardInterrupt)
    /// with the state of the last step.
    #[pyo3(signature = (*, until = None, steps = None, max_steps = None, progress = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        until: Option<&str>,
        steps: Option<u64>,
        max_steps: Option<u64>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyObject> {
        let plan_max = match self.scene.plan {
            StepPlan::Fixed(n) => n,
            StepPlan::UntilSettled { max_steps } => max_steps,
        };
        let (n, settle) = match (until, steps) {
            (Some("settled"), None) => (max_steps.unwrap_or(plan_max), true),
            (Some(other), None) => {
                return Err(PyValueError::new_err(format!(
                    "until: expected \"settled\" or None, found \"{other}\""
                )))
            }
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give either `steps` or `until=\"settled\"`, not both",
                ))
            }
            (None, Some(n)) => {
                if max_steps.is_some() {
                    return Err(PyValueError::new_err(
                        "max_steps caps until=\"settled\"; with `steps` leave it out",
                    ));
                }
                (n, false)
            }
            (None, None) => {
                let remaining = plan_max.saturating_sub(self.sim.state.step);
                match self.scene.plan {
                    StepPlan::Fixed(_) => (remaining, false),
                    StepPlan::UntilSettled { .. } => (remaining, true),
                }
            }
        };
        if self.sim.blow_up.is_some() {
            return Err(self.blow_up_error(py)?);
        }
        let bar = match progress {
            Some(p) if p.is_truthy()? && p.is_instance_of::<pyo3::types::PyBool>() => {
                let kwargs = PyDict::new(py);
                kwargs.set_item("total", n)?;
                kwargs.set_item("unit", "step")?;
                kwargs.set_item(
                    "desc",
                    if settle {
                        format!("{} (until settled)", self.scene.name)
                    } else {
                        self.scene.name.clone()
                    },
                )?;
                let tqdm = py
                    .import("tqdm")?
                    .getattr("tqdm")?
                    .call((), Some(&kwargs))?;
                Some(tqdm)
            }
            _ => None,
        };
        let result = match (&bar, progress) {
            (Some(bar), _) => {
                let update = pyo3::types::PyCFunction::new_closure(py, None, None, {
                    let bar = bar.clone().unbind();
                    move |args: &Bound<'_, pyo3::types::PyTuple>,
                          _kwargs: Option<&Bound<'_, PyDict>>|
                          -> PyResult<()> {
                        let py = args.py();
                        let (done, time, ke): (u64, f64, f64) = args.extract()?;
                        let bar = bar.bind(py);
                        bar.setattr("n", done)?;
                        bar.call_method1(
                            "set_postfix_str",
                            (format!("t={time:.2} s, KE={ke:.1e} J/kg"),),
                        )?;
                        Ok(())
                    }
                })?;
                self.advance(py, n, settle, Some(update.as_any()))
            }
            (None, Some(p)) if p.is_callable() => self.advance(py, n, settle, Some(p)),
            _ => self.advance(py, n, settle, None),
        };
        if let Some(bar) = bar {
            bar.call_method0("refresh")?;
            bar.call_method0("close")?;
        }
        result?;
        self.report_dict(py)
    }

    /// Saves every `every`-th step from now on as `out/frames/frame_<step>.ply`
    /// (the CLI's frames); `export(out)` then writes `frames/index.json`.
    #[pyo3(signature = (out, *, every))]
    fn record_frames(&mut self, out: PathBuf, every: u64) -> PyResult<()> {
        output::prepare_dir(&out, every > 0).map_err(errors::cli)?;
        self.frames = (every > 0).then(|| (out.clone(), FrameWriter::new(&out, every)));
        Ok(())
    }

    /// Writes the CLI's outputs of the current state into `out` (created if
    /// missing): cloth.obj, cloth.ply, object.obj, report.json, index.html,
    /// preview.png (and frames/index.json when frames were recorded there);
    /// returns the files written, relative to `out`.
    fn export(&mut self, py: Python<'_>, out: PathBuf) -> PyResult<Vec<String>> {
        let frames = match self.frames.take() {
            Some((dir, w)) if same_dir(&dir, &out) => w,
            other => {
                self.frames = other;
                FrameWriter::new(&out, 0)
            }
        };
        let (scene, sim) = (&self.scene, &self.sim);
        let result = py.allow_threads(|| {
            output::prepare_dir(&out, false)?;
            output::write_results(&out, scene, sim, frames)
        });
        let (_, outputs) = result.map_err(errors::cli)?;
        Ok(outputs)
    }

    /// The run's report: report.json's keys (docs/cli.md) but `outputs`.
    fn report(&self, py: Python<'_>) -> PyResult<PyObject> {
        self.report_dict(py)
    }

    /// Cloth particle positions [m], shape (n, 3), float64: a read-only
    /// view of the state (no copy), current after every step.
    #[getter]
    fn positions<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f64>> {
        let this = slf.borrow();
        let v = &this.sim.state.positions;
        // SAFETY: DVec3 is #[repr(C)] { x, y, z: f64 }, so the buffer is n×3
        // f64 row-major; the array keeps `slf` (its owner) alive and the
        // engine never moves the buffer (check_buffers).
        unsafe {
            let view = ArrayView2::from_shape_ptr((v.len(), 3), v.as_ptr() as *const f64);
            let a = PyArray2::borrow_from_array(&view, slf.clone().into_any());
            read_only(&a);
            a
        }
    }

    /// Particle velocities [m/s], shape (n, 3): a read-only view.
    #[getter]
    fn velocities<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f64>> {
        let this = slf.borrow();
        let v = &this.sim.state.velocities;
        // SAFETY: as `positions`.
        unsafe {
            let view = ArrayView2::from_shape_ptr((v.len(), 3), v.as_ptr() as *const f64);
            let a = PyArray2::borrow_from_array(&view, slf.clone().into_any());
            read_only(&a);
            a
        }
    }

    /// Normal contact force on each particle in the last step [N], shape
    /// (n,): a read-only view.
    #[getter]
    fn contact_forces<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        let v = &this.sim.state.contact_forces;
        // SAFETY: as `positions`.
        unsafe {
            let view = ArrayView1::from_shape_ptr(v.len(), v.as_ptr());
            let a = PyArray1::borrow_from_array(&view, slf.clone().into_any());
            read_only(&a);
            a
        }
    }

    /// Cloth triangles, shape (t, 3), uint32 particle indices: a read-only
    /// view of the model (fixed).
    #[getter]
    fn faces<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<u32>> {
        let this = slf.borrow();
        let t = &this.sim.model.triangles;
        // SAFETY: [u32; 3] rows, the model is never changed.
        unsafe {
            let view = ArrayView2::from_shape_ptr((t.len(), 3), t.as_ptr() as *const u32);
            let a = PyArray2::borrow_from_array(&view, slf.clone().into_any());
            read_only(&a);
            a
        }
    }

    /// Particle masses [kg], shape (n,): a read-only view of the model.
    #[getter]
    fn masses<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        let m = &this.sim.model.mass;
        // SAFETY: as `faces`.
        unsafe {
            let view = ArrayView1::from_shape_ptr(m.len(), m.as_ptr());
            let a = PyArray1::borrow_from_array(&view, slf.clone().into_any());
            read_only(&a);
            a
        }
    }

    /// Rest positions of the particles in their piece's plane [m], shape
    /// (n, 2) (a copy).
    #[getter]
    fn rest_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let r = &self.sim.model.rest;
        let flat: Vec<f64> = r.iter().flat_map(|p| [p.x, p.y]).collect();
        flat.into_pyarray(py)
            .reshape([r.len(), 2])
            .expect("n×2 elements")
    }

    /// What each particle touches: shape (n, 2) int64, (object index, face
    /// index) or (−1, −1) when free (a copy: the state stores options).
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let c = &self.sim.state.contacts;
        let flat: Vec<i64> = c
            .iter()
            .flat_map(|c| match c {
                Some(c) => [c.object as i64, c.face as i64],
                None => [-1, -1],
            })
            .collect();
        flat.into_pyarray(py)
            .reshape([c.len(), 2])
            .expect("n×2 elements")
    }

    /// Per cloth face, its largest edge stretch relative to rest, l / l₀ − 1
    /// (the viewer's strain map; dimensionless), shape (t,) (computed).
    fn face_strain<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let m = &self.sim.model;
        let x = &self.sim.state.positions;
        let strain: Vec<f64> = m
            .triangles
            .iter()
            .map(|t| {
                (0..3)
                    .map(|e| {
                        let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
                        let rest = (m.rest[b] - m.rest[a]).length();
                        if rest > 0.0 {
                            (x[b] - x[a]).length() / rest - 1.0
                        } else {
                            0.0
                        }
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        strain.into_pyarray(py)
    }

    /// Sets the positions [m], shape (n, 3) (copied in; velocities kept).
    fn set_positions(&mut self, positions: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.sim.model.particle_count();
        let rows = vec3_rows(
            &crate::arrays::f64_2(positions, "positions")?,
            n,
            "positions",
        )?;
        self.sim.state.positions.copy_from_slice(&rows);
        self.sim.state.positions_prev.copy_from_slice(&rows);
        Ok(())
    }

    /// Sets the velocities [m/s], shape (n, 3) (copied in).
    fn set_velocities(&mut self, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.sim.model.particle_count();
        let rows = vec3_rows(
            &crate::arrays::f64_2(velocities, "velocities")?,
            n,
            "velocities",
        )?;
        self.sim.state.velocities.copy_from_slice(&rows);
        Ok(())
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.state.step
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.sim.state.time
    }

    /// Step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.dt
    }

    /// "leapfrog" or "implicit".
    #[getter]
    fn solver(&self) -> &'static str {
        self.sim.integrator.name()
    }

    /// Cloth particles.
    #[getter]
    fn particle_count(&self) -> usize {
        self.sim.model.particle_count()
    }

    /// Pieces: name → (first particle, end), (first triangle, end).
    #[getter]
    fn pieces(&self) -> Vec<PieceSpan> {
        self.sim
            .model
            .pieces
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    (p.particles.start, p.particles.end),
                    (p.triangles.start, p.triangles.end),
                )
            })
            .collect()
    }

    /// The settle criterion holds (and no blow-up).
    #[getter]
    fn settled(&self) -> bool {
        self.sim.is_settled()
    }

    /// Kinetic energy after the last step [J].
    #[getter]
    fn kinetic_energy(&self) -> f64 {
        self.sim.last_step().kinetic_energy
    }

    /// Kinetic plus potential (gravity, stretch, shear, bending) energy [J].
    fn total_energy(&self) -> f64 {
        self.sim.total_energy()
    }

    /// Particles inside a closed object, or behind an open one by more
    /// than the thickness.
    fn penetrations(&self) -> usize {
        self.sim.penetrations()
    }

    /// Per seam: report.json's `seams` rows.
    fn seams(&self, py: Python<'_>) -> PyResult<PyObject> {
        let v = serde_json::to_value(self.sim.seam_reports()).unwrap_or_default();
        json_to_py(py, &v)
    }

    /// report.json's `blow_up`: None, or {step, reason, worst_particles}.
    #[getter]
    fn blow_up(&self, py: Python<'_>) -> PyResult<PyObject> {
        let v = serde_json::to_value(&self.sim.blow_up).unwrap_or_default();
        json_to_py(py, &v)
    }

    /// FNV-1a of the positions' and velocities' bits (report.json
    /// `state_hash`).
    #[getter]
    fn state_hash(&self) -> String {
        format!("{:016x}", self.sim.state.hash())
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(scene={:?}, particles={}, steps={}, time={:.4} s, solver={:?})",
            self.scene.name,
            self.sim.model.particle_count(),
            self.sim.state.step,
            self.sim.state.time,
            self.sim.integrator.name()
        )
    }
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
