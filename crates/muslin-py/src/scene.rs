//! `muslin.Scene`: a scene read from a file (`load_scene`), a pattern on a
//! body (`sew`, as `muslin sew`), or built in code — objects from files or
//! arrays, pieces from contours or pattern files, seams.

use crate::arrays;
use crate::errors;
use crate::fabric::PyFabric;
use crate::simulation::PySimulation;
use glam::{DQuat, DVec2, DVec3};
use muslin_core::implicit::ImplicitSettings;
use muslin_core::piece::sample_ring;
use muslin_core::seam::{OutlinePoint, SeamSpec};
use muslin_core::solver::Integrator;
use muslin_core::{Contour, ModelBuilder, Piece, Pins, Placement, SettleCriterion, TriMesh};
use muslin_formats::scene::{DEFAULT_IMPLICIT_DT, DEFAULT_MAX_STEPS};
use muslin_formats::scenes::{self, BuiltScene, StepPlan};
use muslin_formats::sew::{add_assembly, placed_assembly, sew_scene, SewOptions};
use muslin_formats::{read_pattern, read_solid, ImportOptions, LengthUnit, UpAxis};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// A scene: fabric, pieces, seams, objects, step and plan.
#[pyclass(name = "Scene", module = "muslin._muslin")]
#[derive(Clone)]
pub struct PyScene {
    pub scene: BuiltScene,
    /// The step is chosen when the simulation is made (scenes built in
    /// code): the stable leapfrog estimate (at most 1/600 s), or 1/100 s
    /// for the implicit solver, as scene files without `dt`.
    pub auto_dt: bool,
}

fn parse_unit(unit: &str) -> PyResult<LengthUnit> {
    unit.parse::<LengthUnit>().map_err(errors::scene)
}

fn parse_up(up: &str) -> PyResult<UpAxis> {
    up.parse::<UpAxis>().map_err(errors::scene)
}

fn parse_solver(solver: &str) -> PyResult<Integrator> {
    match solver {
        "leapfrog" => Ok(Integrator::Leapfrog),
        "implicit" => Ok(Integrator::Implicit(ImplicitSettings::default())),
        other => Err(errors::scene(format!(
            "simulation.solver: expected \"leapfrog\" or \"implicit\", found \"{other}\""
        ))),
    }
}

/// Rotation from XYZ Euler angles in degrees (about x, then y, then z), as
/// scene files.
fn euler_deg(d: [f64; 3]) -> DQuat {
    Placement::from_euler_deg(DVec3::ZERO, DVec3::from_array(d)).rotation
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn points2(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<DVec2>> {
    if a.shape()[1] != 2 {
        return Err(errors::scene(format!(
            "{what}: expected an array of shape (n, 2), got {:?}",
            a.shape()
        )));
    }
    let v = a.as_array();
    let pts: Vec<DVec2> = v
        .rows()
        .into_iter()
        .map(|r| DVec2::new(r[0], r[1]))
        .collect();
    if !pts.iter().all(|p| p.is_finite()) {
        return Err(errors::scene(format!("{what}: expected finite numbers")));
    }
    Ok(pts)
}

/// Where a piece is: its index, by name or index.
fn piece_index(builder: &ModelBuilder, piece: &Bound<'_, PyAny>) -> PyResult<usize> {
    if let Ok(i) = piece.extract::<usize>() {
        if i < builder.pieces.len() {
            return Ok(i);
        }
        return Err(errors::scene(format!(
            "piece index {i} out of range ({} pieces)",
            builder.pieces.len()
        )));
    }
    let name: String = piece.extract()?;
    builder
        .pieces
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| errors::scene(format!("no piece named '{name}'")))
}

impl PyScene {
    pub fn from_built(scene: BuiltScene) -> PyScene {
        PyScene {
            scene,
            auto_dt: false,
        }
    }

    /// The scene as it will run: the step chosen if it is automatic.
    pub fn resolved(&self) -> BuiltScene {
        let mut scene = self.scene.clone();
        if self.auto_dt {
            scene.dt = match scene.integrator {
                Integrator::Leapfrog => scenes::stable_dt(&scene.builder),
                Integrator::Implicit(_) => DEFAULT_IMPLICIT_DT,
            };
        }
        scene
    }
}

#[pymethods]
impl PyScene {
    /// An empty scene to fill with `add_object`, `add_piece`,
    /// `add_pattern`, `add_seam`. `dt` [s] (None: chosen as a scene file
    /// without `dt`); `gravity` [m/s²] (None: (0, −9.81, 0));
    /// `steps`: run exactly this many steps, else until settled with at
    /// most `max_steps`.
    #[new]
    #[pyo3(signature = (*, name = "scene", fabric = None, solver = "leapfrog", dt = None,
        gravity = None, steps = None, max_steps = DEFAULT_MAX_STEPS))]
    fn new(
        name: &str,
        fabric: Option<PyFabric>,
        solver: &str,
        dt: Option<f64>,
        gravity: Option<[f64; 3]>,
        steps: Option<u64>,
        max_steps: u64,
    ) -> PyResult<PyScene> {
        let fabric = fabric.map(|f| f.inner).unwrap_or_default();
        let mut builder = ModelBuilder::new(fabric);
        if let Some(g) = gravity {
            if !finite(&g) {
                return Err(errors::scene("simulation.gravity must be finite numbers"));
            }
            builder.gravity = Some(DVec3::from_array(g));
        }
        let mut scene = PyScene {
            scene: BuiltScene {
                name: name.to_string(),
                builder,
                dt: f64::NAN,
                plan: StepPlan::UntilSettled { max_steps },
                settle: SettleCriterion::default(),
                frames_every: 0,
                imports: Vec::new(),
                integrator: parse_solver(solver)?,
            },
            auto_dt: true,
        };
        scene.set_dt(dt)?;
        scene.set_steps(steps)?;
        scene.set_max_steps(max_steps)?;
        Ok(scene)
    }

    /// The scene's name (report.json `scene`).
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }
    #[setter]
    fn set_name(&mut self, name: String) {
        self.scene.name = name;
    }

    /// Step [s]; None while it is chosen automatically.
    #[getter]
    fn dt(&self) -> Option<f64> {
        (!self.auto_dt).then_some(self.scene.dt)
    }
    #[setter]
    fn set_dt(&mut self, dt: Option<f64>) -> PyResult<()> {
        match dt {
            None => self.auto_dt = true,
            Some(dt) if dt.is_finite() && dt > 0.0 => {
                self.scene.dt = dt;
                self.auto_dt = false;
            }
            Some(dt) => {
                return Err(errors::scene(format!(
                    "simulation.dt must be a positive number of seconds, got {dt}"
                )))
            }
        }
        Ok(())
    }

    /// "leapfrog" or "implicit".
    #[getter]
    fn solver(&self) -> &'static str {
        self.scene.integrator.name()
    }
    #[setter]
    fn set_solver(&mut self, solver: &str) -> PyResult<()> {
        self.scene.integrator = parse_solver(solver)?;
        Ok(())
    }

    /// Exactly this many steps, or None: until settled (at most `max_steps`).
    #[getter]
    fn steps(&self) -> Option<u64> {
        match self.scene.plan {
            StepPlan::Fixed(n) => Some(n),
            StepPlan::UntilSettled { .. } => None,
        }
    }
    #[setter]
    fn set_steps(&mut self, steps: Option<u64>) -> PyResult<()> {
        self.scene.plan = match steps {
            Some(0) => return Err(errors::scene("simulation.steps must be at least 1")),
            Some(n) => StepPlan::Fixed(n),
            None => StepPlan::UntilSettled {
                max_steps: self.max_steps(),
            },
        };
        Ok(())
    }

    /// Steps at most when running until settled.
    #[getter]
    fn max_steps(&self) -> u64 {
        match self.scene.plan {
            StepPlan::Fixed(n) => n,
            StepPlan::UntilSettled { max_steps } => max_steps,
        }
    }
    #[setter]
    fn set_max_steps(&mut self, max_steps: u64) -> PyResult<()> {
        if max_steps == 0 {
            return Err(errors::scene("simulation.max_steps must be at least 1"));
        }
        if let StepPlan::UntilSettled { .. } = self.scene.plan {
            self.scene.plan = StepPlan::UntilSettled { max_steps };
        }
        Ok(())
    }

    /// The settle criterion: kinetic energy per kilogram [J/kg] held below
    /// for a duration [s].
    #[getter]
    fn settle(&self) -> (f64, f64) {
        (self.scene.settle.kinetic_energy, self.scene.settle.duration)
    }
    #[setter]
    fn set_settle(&mut self, settle: (f64, f64)) -> PyResult<()> {
        let valid = |v: f64| v.is_finite() && v >= 0.0;
        if !valid(settle.0) || !valid(settle.1) {
            return Err(errors::scene(
                "simulation.settle: kinetic_energy [J/kg] and duration [s] must be zero or positive",
            ));
        }
        self.scene.settle = SettleCriterion {
            kinetic_energy: settle.0,
            duration: settle.1,
        };
        Ok(())
    }

    /// The fabric (a copy; assign to change it).
    #[getter]
    fn fabric(&self) -> PyFabric {
        PyFabric {
            inner: self.scene.builder.fabric.clone(),
        }
    }
    #[setter]
    fn set_fabric(&mut self, fabric: PyFabric) {
        self.scene.builder.fabric = fabric.inner;
    }

    /// Piece names, in order.
    #[getter]
    fn pieces(&self) -> Vec<String> {
        self.scene
            .builder
            .pieces
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    /// Object names, in order.
    #[getter]
    fn objects(&self) -> Vec<String> {
        self.scene
            .builder
            .objects
            .iter()
            .map(|(n, _)| n.clone())
            .collect()
    }

    /// Seam names, in order.
    #[getter]
    fn seams(&self) -> Vec<String> {
        self.scene
            .builder
            .seams
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// Adds a solid object read from `path` (.obj, .stl, .ply, .faces), or
    /// given as `vertices` (n, 3) [in `unit`] and `faces` (m, 3) vertex
    /// indices; `up` is its up axis. Then scaled by `scale`, rotated by
    /// `rotation` (degrees about x, y, z) and moved by `position` [m].
    #[pyo3(signature = (name, *, path = None, vertices = None, faces = None, unit = "m", up = "y",
        position = [0.0, 0.0, 0.0], rotation = [0.0, 0.0, 0.0], scale = 1.0))]
    #[allow(clippy::too_many_arguments)]
    fn add_object(
        &mut self,
        name: String,
        path: Option<PathBuf>,
        vertices: Option<Bound<'_, PyAny>>,
        faces: Option<Bound<'_, PyAny>>,
        unit: &str,
        up: &str,
        position: [f64; 3],
        rotation: [f64; 3],
        scale: f64,
    ) -> PyResult<()> {
        let label = format!("object '{name}'");
        if self.scene.builder.objects.iter().any(|(n, _)| *n == name) {
            return Err(errors::scene(format!(
                "{label}: this name is already used by another object"
            )));
        }
        let options = ImportOptions::new(parse_unit(unit)?, parse_up(up)?);
        let mut mesh = match (path, vertices, faces) {
            (Some(path), None, None) => {
                let (mesh, report) = read_solid(&path, &options).map_err(errors::input)?;
                self.scene.imports.push((name.clone(), report));
                mesh
            }
            (None, Some(v), Some(f)) => {
                let v = arrays::f64_2(&v, &format!("{label}: vertices"))?;
                let f = arrays::i64_2(&f, &format!("{label}: faces"))?;
                mesh_from_arrays(&label, &v, &f, &options)?
            }
            _ => {
                return Err(errors::scene(format!(
                    "{label}: give either `path` or both `vertices` and `faces`"
                )))
            }
        };
        if !(scale.is_finite() && scale > 0.0) {
            return Err(errors::scene(format!(
                "{label}: scale must be a positive number, got {scale}"
            )));
        }
        if !finite(&position) || !finite(&rotation) {
            return Err(errors::scene(format!(
                "{label}: position and rotation must be finite numbers"
            )));
        }
        mesh.transform(scale, euler_deg(rotation), DVec3::from_array(position));
        self.scene.builder.objects.push((name, mesh));
        Ok(())
    }

    /// Adds a piece of fabric: its outline `contour` (n, 2) [m] in the
    /// piece's plane (u = warp, v = weft), or `rectangle` (width, height)
    /// [m]; `holes` a list of (k, 2) arrays; `spacing` the particle spacing
    /// [m]. The plane is rotated by `rotation` (degrees about x, y, z;
    /// the default lies flat, face up) and moved to `position` [m]; `pins`
    /// are points (u, v) [m] held fixed; `grain_angle` the warp's angle to u
    /// [degrees].
    #[pyo3(signature = (name, contour = None, *, rectangle = None, holes = None, spacing,
        position = [0.0, 0.0, 0.0], rotation = [-90.0, 0.0, 0.0], pins = None, grain_angle = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn add_piece(
        &mut self,
        name: String,
        contour: Option<Bound<'_, PyAny>>,
        rectangle: Option<(f64, f64)>,
        holes: Option<Vec<Bound<'_, PyAny>>>,
        spacing: f64,
        position: [f64; 3],
        rotation: [f64; 3],
        pins: Option<Vec<(f64, f64)>>,
        grain_angle: f64,
    ) -> PyResult<()> {
        let err = |m: String| errors::scene(format!("piece '{name}': {m}"));
        if self.scene.builder.pieces.iter().any(|p| p.name == name) {
            return Err(err("the name is already used by another piece".into()));
        }
        let mut outline = match (contour, rectangle) {
            (Some(c), None) => {
                let what = format!("piece '{name}': contour");
                Contour {
                    outer: points2(&arrays::f64_2(&c, &what)?, &what)?,
                    holes: Vec::new(),
                }
            }
            (None, Some((w, h))) => {
                if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
                    return Err(err(format!(
                        "rectangle width and height must be positive, got [{w}, {h}]"
                    )));
                }
                Contour::rectangle(w, h)
            }
            _ => return Err(err("give one shape: `contour` or `rectangle`".into())),
        };
        for h in holes.unwrap_or_default() {
            let what = format!("piece '{name}': hole");
            outline
                .holes
                .push(points2(&arrays::f64_2(&h, &what)?, &what)?);
        }
        outline
            .validate()
            .map_err(|e| err(format!("contour: {e}")))?;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(err(format!(
                "spacing must be a positive length, got {spacing} m"
            )));
        }
        if !finite(&position) || !finite(&rotation) || !grain_angle.is_finite() {
            return Err(err(
                "position, rotation and grain_angle must be finite numbers".into(),
            ));
        }
        let mut piece_pins = Vec::new();
        for (u, v) in pins.unwrap_or_default() {
            let q = DVec2::new(u, v);
            if !q.is_finite() || (!outline.contains(q) && outline.distance_to_boundary(q) > spacing)
            {
                return Err(err(format!("pin [{u}, {v}] is not on the piece")));
            }
            piece_pins.push(q);
        }
        let mut piece = Piece::new(name.clone(), outline, spacing);
        piece.placement =
            Placement::from_euler_deg(DVec3::from_array(position), DVec3::from_array(rotation));
        piece.grain_angle = grain_angle.to_radians();
        if !piece_pins.is_empty() {
            piece.pins = Pins::Points(piece_pins);
        }
        self.scene.builder.pieces.push(piece);
        Ok(())
    }

    /// Adds every panel of a sewing pattern file (GarmentCode .json, .svg,
    /// .dxf) as pieces at `spacing` [m], placed where the pattern puts
    /// them (panels it does not place: around the scene's first object,
    /// when the pattern has stitches), with its stitches as seams; returns
    /// the new pieces' names.
    #[pyo3(signature = (path, *, spacing = 0.01))]
    fn add_pattern(&mut self, path: PathBuf, spacing: f64) -> PyResult<Vec<String>> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(errors::scene(format!(
                "spacing must be a positive number [m], got {spacing}"
            )));
        }
        let pattern = read_pattern(&path).map_err(errors::input)?;
        let body = self.scene.builder.objects.first().map(|(_, mesh)| mesh);
        let assembly = placed_assembly(&pattern, &path, spacing, body).map_err(errors::input)?;
        let builder = &mut self.scene.builder;
        for piece in &assembly.pieces {
            if builder.pieces.iter().any(|p| p.name == piece.name) {
                return Err(errors::scene(format!(
                    "piece '{}': the name is already used by another piece",
                    piece.name
                )));
            }
        }
        let names = assembly.pieces.iter().map(|p| p.name.clone()).collect();
        add_assembly(builder, assembly);
        Ok(names)
    }

    /// The outline of a piece (by name or index) as its particles are laid
    /// on it: the contour sampled at the spacing, corners kept, (k, 2) [m]
    /// in the piece's plane. Row i is the piece's particle i; `add_seam`
    /// takes these indices.
    fn outline<'py>(
        &self,
        py: Python<'py>,
        piece: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let p = &self.scene.builder.pieces[piece_index(&self.scene.builder, piece)?];
        let ring = sample_ring(&p.contour.outer, p.spacing);
        let rows: Vec<Vec<f64>> = ring.iter().map(|q| vec![q.x, q.y]).collect();
        Ok(numpy::PyArray2::from_vec2(py, &rows)?)
    }

    /// Adds a seam joining outline particles of two pieces one to one:
    /// `a` and `b` are (piece, indices), the piece by name or index, the
    /// indices rows of its `outline(piece)`, in sewing order.
    #[pyo3(signature = (name, a, b))]
    fn add_seam(
        &mut self,
        name: String,
        a: (Bound<'_, PyAny>, Vec<usize>),
        b: (Bound<'_, PyAny>, Vec<usize>),
    ) -> PyResult<()> {
        let builder = &self.scene.builder;
        let (pa, pb) = (piece_index(builder, &a.0)?, piece_index(builder, &b.0)?);
        let (ia, ib) = (a.1, b.1);
        let err = |m: String| errors::scene(format!("seam '{name}': {m}"));
        if ia.len() != ib.len() || ia.is_empty() {
            return Err(err(format!(
                "expected the same number of points on both sides (at least 1), got {} and {}",
                ia.len(),
                ib.len()
            )));
        }
        let length = |piece: usize, idx: &[usize]| -> PyResult<f64> {
            let p = &builder.pieces[piece];
            let outer = sample_ring(&p.contour.outer, p.spacing);
            if let Some(&bad) = idx.iter().find(|&&i| i >= outer.len()) {
                return Err(err(format!(
                    "point {bad} is not on piece '{}' (its outline has {} points)",
                    builder.pieces[piece].name,
                    outer.len()
                )));
            }
            Ok(idx
                .windows(2)
                .map(|w| (outer[w[1]] - outer[w[0]]).length())
                .sum())
        };
        let lengths = [length(pa, &ia)?, length(pb, &ib)?];
        let pairs = ia
            .iter()
            .zip(&ib)
            .map(|(&i, &j)| {
                [
                    OutlinePoint {
                        piece: pa,
                        point: i,
                    },
                    OutlinePoint {
                        piece: pb,
                        point: j,
                    },
                ]
            })
            .collect();
        self.scene.builder.seams.push(SeamSpec {
            name,
            pairs,
            lengths,
        });
        Ok(())
    }

    /// A simulation of this scene (the model is built now: pieces meshed,
    /// object grids made).
    fn simulation(&self, py: Python<'_>) -> PyResult<PySimulation> {
        PySimulation::build(py, self.resolved())
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, pieces={}, objects={}, seams={}, solver={:?})",
            self.scene.name,
            self.scene.builder.pieces.len(),
            self.scene.builder.objects.len(),
            self.scene.builder.seams.len(),
            self.scene.integrator.name()
        )
    }
}

fn mesh_from_arrays(
    label: &str,
    v: &PyReadonlyArray2<'_, f64>,
    f: &PyReadonlyArray2<'_, i64>,
    options: &ImportOptions,
) -> PyResult<TriMesh> {
    if v.shape()[1] != 3 || f.shape()[1] != 3 {
        return Err(errors::scene(format!(
            "{label}: expected vertices of shape (n, 3) and faces of shape (m, 3), got {:?} and {:?}",
            v.shape(),
            f.shape()
        )));
    }
    let unit = options.unit.scale_to_metres();
    let up = options.up.rotation_to_y_up();
    let positions: Vec<DVec3> = v
        .as_array()
        .rows()
        .into_iter()
        .map(|r| up * (DVec3::new(r[0], r[1], r[2]) * unit))
        .collect();
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(errors::scene(format!("{label}: vertex {i} is not finite")));
    }
    let n = positions.len() as i64;
    let mut triangles = Vec::with_capacity(f.shape()[0]);
    for (k, r) in f.as_array().rows().into_iter().enumerate() {
        if let Some(&bad) = r.iter().find(|&&i| i < 0 || i >= n) {
            return Err(errors::scene(format!(
                "{label}: face {k} names vertex {bad}, expected 0 to {}",
                n - 1
            )));
        }
        triangles.push([r[0] as u32, r[1] as u32, r[2] as u32]);
    }
    if triangles.is_empty() {
        return Err(errors::scene(format!("{label}: no faces")));
    }
    Ok(TriMesh::new(positions, triangles))
}

/// Reads a scene file (TOML, docs/scene-format.md); object files are read
/// from its folder.
#[pyfunction]
pub fn load_scene(path: PathBuf) -> PyResult<PyScene> {
    let scene = muslin_formats::read_scene(&path).map_err(|e| errors::scene_file(e, &path))?;
    Ok(PyScene::from_built(scene))
}

/// A sewing pattern assembled on a body, as `muslin sew PATTERN --body
/// BODY`: `spacing` [m], the implicit solver's `dt` [s], at most
/// `max_time` [s] simulated, until settled; `fabric` defaults to the
/// measured interlock knit (`Fabric(base="sewing")`).
#[pyfunction]
#[pyo3(signature = (pattern, *, body, unit = "m", up = "y", spacing = 0.01, dt = 1.0 / 60.0,
    max_time = 10.0, fabric = None))]
#[allow(clippy::too_many_arguments)]
pub fn sew(
    pattern: PathBuf,
    body: PathBuf,
    unit: &str,
    up: &str,
    spacing: f64,
    dt: f64,
    max_time: f64,
    fabric: Option<PyFabric>,
) -> PyResult<PyScene> {
    let positive = |option: &str, value: f64, unit: &str| {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(errors::scene(format!(
                "{option} must be a positive number [{unit}], got {value}"
            )))
        }
    };
    let mut options = SewOptions {
        spacing: positive("spacing", spacing, "m")?,
        dt: positive("dt", dt, "s")?,
        max_time: positive("max_time", max_time, "s")?,
        ..SewOptions::default()
    };
    if let Some(f) = fabric {
        options.fabric = f.inner;
    }
    let body_name = body_stem(&body);
    // The pattern first, as the CLI: a bad pattern should not wait for a large body.
    let p = read_pattern(&pattern).map_err(errors::input)?;
    let import = ImportOptions::new(parse_unit(unit)?, parse_up(up)?);
    let (mesh, report) = read_solid(&body, &import).map_err(errors::input)?;
    let scene =
        sew_scene(&p, &pattern, &body_name, mesh, Some(report), &options).map_err(errors::input)?;
    Ok(PyScene::from_built(scene))
}

fn body_stem(body: &Path) -> String {
    body.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "body".into())
}

/// The built-in demo scene (`muslin demo`): a 1 m square over the built-in
/// EU 38 dress form; needs no files.
#[pyfunction]
pub fn demo() -> PyScene {
    PyScene::from_built(scenes::demo())
}
