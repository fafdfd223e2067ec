//! Built-in scenes: the one place scenes are defined, used by `muslin demo`,
//! `muslin bench`, the tests and the examples alike.
//!
//! Scenes that need third-party data read it from `../shared/assets/` (see
//! [`asset_path`]); the demo needs no file at all.

use crate::sew::{sew_scene, SewOptions};
use crate::solid::{read_solid, ImportOptions, ImportReport, LengthUnit, UpAxis};
use crate::FormatError;
use muslin_core::draft::{self, DressOptions};
use muslin_core::shapes::{self, DressFormMeasurements};
use muslin_core::solver::Integrator;
use muslin_core::{
    Contour, DVec3, Fabric, Friction, GridSpec, Model, ModelBuilder, Piece, Placement,
    SelfCollision, SettleCriterion, Simulation, TriMesh,
};
use std::path::{Path, PathBuf};

/// How long a scene runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepPlan {
    /// Exactly this many steps.
    Fixed(u64),
    /// Until the settle criterion holds, at most this many steps.
    UntilSettled { max_steps: u64 },
}

/// A scene ready to build: the model's parts and how to run it.
#[derive(Clone, Debug)]
pub struct BuiltScene {
    pub name: String,
    pub builder: ModelBuilder,
    /// Step [s].
    pub dt: f64,
    pub plan: StepPlan,
    pub settle: SettleCriterion,
    /// Save every k-th step as a frame (0: none).
    pub frames_every: u64,
    /// What reading each object file found and repaired.
    pub imports: Vec<(String, ImportReport)>,
    pub integrator: Integrator,
}

impl BuiltScene {
    /// A simulation of `model` (built from this scene) with the scene's
    /// step, integrator and settle criterion.
    pub fn simulation(&self, model: Model) -> Simulation {
        let mut sim = Simulation::new(model, self.dt);
        sim.integrator = self.integrator;
        sim.settle = self.settle;
        sim
    }
}

/// Where the shared third-party assets are: `$MUSLIN_ASSETS`, else
/// `../shared/assets` beside the project root.
pub fn assets_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("MUSLIN_ASSETS") {
        return PathBuf::from(dir);
    }
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/assets"
    ))
}

/// The path of one asset, or an error saying where it was looked for.
pub fn asset_path(relative: &str) -> Result<PathBuf, FormatError> {
    let path = assets_dir().join(relative);
    if path.is_file() {
        Ok(path)
    } else {
        Err(FormatError::whole(
            &path,
            format!(
                "asset not found (looked in {}; set MUSLIN_ASSETS to the shared/assets folder)",
                assets_dir().display()
            ),
        ))
    }
}

/// Reads an asset (see [`asset_path`]) as a solid, +Y up.
pub fn load(relative: &str, unit: LengthUnit) -> Result<(TriMesh, ImportReport), FormatError> {
    read_solid(
        &asset_path(relative)?,
        &ImportOptions::new(unit, UpAxis::PosY),
    )
}

/// The fabric of the quick scenes: [`Fabric::default`], stable under
/// leapfrog at 1/600 s down to 2 cm spacing.
pub fn scene_fabric() -> Fabric {
    Fabric::default()
}

/// The largest step the built-in scenes use [s].
pub const MAX_SCENE_DT: f64 = 1.0 / 600.0;

/// The step for a scene's pieces and fabric [s]: the model's stable leapfrog
/// estimate, at most [`MAX_SCENE_DT`]. Meshes the pieces only (no objects).
pub fn stable_dt(builder: &ModelBuilder) -> f64 {
    let pieces_only = ModelBuilder {
        objects: Vec::new(),
        ..builder.clone()
    };
    pieces_only
        .build()
        .map(|m| m.stable_step_estimate().min(MAX_SCENE_DT))
        .unwrap_or(MAX_SCENE_DT)
}

/// A square of fabric `size` [m] at `spacing` [m], lying flat with its centre
/// at `center`.
pub fn square(name: &str, size: f64, spacing: f64, center: DVec3) -> Piece {
    let mut piece = Piece::new(name, Contour::rectangle(size, size), spacing);
    piece.placement = Placement::horizontal(center + DVec3::new(-0.5 * size, 0.0, 0.5 * size));
    piece
}

/// A square centred `clearance` [m] above the top of `mesh`, with the
/// particle count and spacing chosen for `particles` particles.
pub fn drop_over(mesh: &TriMesh, size: f64, particles: usize, clearance: f64) -> Piece {
    let b = mesh.bounds();
    let per_side = (particles as f64).sqrt().round().max(2.0);
    let spacing = size / (per_side - 1.0);
    let center = DVec3::new(b.center().x, b.max.y + clearance, b.center().z);
    square("cloth", size, spacing, center)
}

/// `muslin demo`: a sleeveless dress (bodice and skirt joined at the waist,
/// [`muslin_core::draft`]) sewn onto the built-in dress form (EU 38, 4 800
/// faces) with the defaults of `muslin sew` at 2 cm spacing: the implicit
/// solver at 1/60 s, self-collision on, until settled (at most 10 s
/// simulated). No files needed. A frame every 3rd step (20 per simulated
/// second) for the viewer.
pub fn demo() -> BuiltScene {
    let measurements = DressFormMeasurements::default();
    let form = shapes::dress_form(&measurements, 4800);
    let pattern = draft::bodice_and_skirt(&measurements, &form, &DressOptions::default());
    let options = SewOptions {
        spacing: DEMO_SPACING,
        ..SewOptions::default()
    };
    let mut scene = sew_scene(
        &pattern,
        Path::new("built-in bodice_and_skirt"),
        "dress_form",
        form,
        None,
        &options,
    )
    .expect("the built-in dress has a placement for every panel");
    scene.name = "demo".into();
    scene.frames_every = 3;

    scene
}

/// Particle spacing of the demo's dress [m].
pub const DEMO_SPACING: f64 = 0.02;

/// The peers' scene (issue "engine", benchmark): a 2 m square of 70 × 70
/// particles, flat, 0.1 m above the 4 800-triangle UV sphere of radius 0.5 m,
/// friction 0.5, thickness 1 cm, 1 000 steps of 1/600 s.
pub fn peers() -> Result<BuiltScene, FormatError> {
    let (sphere, report) = load("objects/sphere_r0.5_4800.obj", LengthUnit::Metre)?;
    let mut fabric = scene_fabric();
    fabric.thickness = 0.01;
    fabric.friction = Friction::coulomb(0.5);
    let piece = square("sheet", 2.0, 2.0 / 69.0, DVec3::new(0.0, 0.6, 0.0));
    Ok(BuiltScene {
        name: "peers_sphere".into(),
        builder: ModelBuilder::new(fabric)
            .piece(piece)
            .object("sphere", sphere),
        dt: 1.0 / 600.0,
        plan: StepPlan::Fixed(1000),
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: vec![("sphere".into(), report)],
        integrator: Integrator::Leapfrog,
    })
}

/// The peers' scene with the implicit solver at 1/60 s: 100 steps, the
/// simulated time of the 1 000 leapfrog steps (issue "implicit solver").
pub fn peers_implicit() -> Result<BuiltScene, FormatError> {
    Ok(BuiltScene {
        name: "peers_sphere_implicit".into(),
        dt: 1.0 / 60.0,
        plan: StepPlan::Fixed(100),
        integrator: Integrator::Implicit(Default::default()),
        ..peers()?
    })
}

/// The scene with cloth-against-cloth collision on (default settings).
pub fn with_self_collision(mut scene: BuiltScene) -> BuiltScene {
    scene.builder.self_collision = Some(SelfCollision::default());
    scene.name = format!("{}_self", scene.name);
    scene
}

/// The self-collision benchmark (issue "cloth against cloth"): a square of
/// about `particles` particles of a cotton-like woven (150 g/m², 200 N/m,
/// 1 mm) dropped on a 15 cm ball on the floor: it drapes over it and
/// folds onto itself on the floor. Implicit, 1/100 s, 150 steps.
pub fn pile(particles: usize) -> BuiltScene {
    let ball = shapes::sphere_with_faces(0.15, 2000);
    let floor = shapes::plane(4.0, 4.0, DVec3::new(0.0, -0.15, 0.0), DVec3::Y);
    let size = (particles as f64 / 10_000.0).sqrt();
    let piece = drop_over(&ball, size, particles, 0.02);
    let fabric = Fabric {
        density: 0.15,
        thickness: 0.001,
        stretch_warp: 200.0,
        stretch_weft: 200.0,
        shear: 20.0,
        bending: 1e-5,
        ..Fabric::default()
    };
    let mut builder = ModelBuilder::new(fabric)
        .piece(piece)
        .object("ball", ball)
        .object("floor", floor);
    builder.self_collision = Some(SelfCollision::default());
    BuiltScene {
        name: "pile".into(),
        dt: 0.01,
        builder,
        plan: StepPlan::Fixed(150),
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: Vec::new(),
        integrator: Integrator::Implicit(Default::default()),
    }
}

/// The paper's torso-sized case: ≈4 850 particles falling onto the
/// project's dress form at 4 800 faces, 1 000 steps, with the given grid.
pub fn torso(grid: GridSpec) -> BuiltScene {
    let form = shapes::dress_form(&DressFormMeasurements::default(), 4800);
    let piece = drop_over(&form, 1.4, 4850, 0.05);
    let builder = ModelBuilder::new(scene_fabric())
        .piece(piece)
        .object("dress_form", form)
        .grid(grid);
    BuiltScene {
        name: "torso".into(),
        dt: stable_dt(&builder),
        builder,
        plan: StepPlan::Fixed(1000),
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: Vec::new(),
        integrator: Integrator::Leapfrog,
    }
}

/// The chair-sized case: ≈6 530 particles dropped onto a real object file
/// (`objects/oakChair.obj` in cm, or `bodies/mean_all.obj` in m).
pub fn chair_sized(
    asset: &str,
    unit: LengthUnit,
    grid: GridSpec,
) -> Result<BuiltScene, FormatError> {
    let (mesh, report) = load(asset, unit)?;
    let b = mesh.bounds();
    let size = 1.3 * b.size().x.max(b.size().z);
    let piece = drop_over(&mesh, size, 6530, 0.05);
    let name = std::path::Path::new(asset)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let builder = ModelBuilder::new(scene_fabric())
        .piece(piece)
        .object(name.clone(), mesh)
        .grid(grid);
    Ok(BuiltScene {
        name: name.clone(),
        dt: stable_dt(&builder),
        builder,
        plan: StepPlan::Fixed(1000),
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: vec![(name, report)],
        integrator: Integrator::Leapfrog,
    })
}

/// The scaling case: `particles` particles onto a sphere of `faces` faces.
pub fn scaling(particles: usize, faces: usize) -> BuiltScene {
    let sphere = shapes::sphere_with_faces(0.5, faces);
    let piece = drop_over(&sphere, 2.0, particles, 0.02);
    let builder = ModelBuilder::new(scene_fabric())
        .piece(piece)
        .object("sphere", sphere);
    BuiltScene {
        name: "scaling".into(),
        dt: stable_dt(&builder),
        builder,
        plan: StepPlan::Fixed(100),
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: Vec::new(),
        integrator: Integrator::Leapfrog,
    }
}
