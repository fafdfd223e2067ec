//! Scene files (TOML): fabric, solid objects, pattern pieces and how long to
//! run, read into a [`BuiltScene`]. See docs/scene-format.md.
//!
//! Every table denies unknown keys, so a misspelt key is an error. Errors
//! name the scene file and a line: toml's own (syntax, types, unknown keys)
//! at the offending token, ours (both `file` and `builtin`, a bad spacing,
//! a missing object file…) at the line of the offending `[[object]]` or
//! `[[piece]]` table, with the element named: `scene.toml:14: object[1]
//! 'form': …`.

use std::collections::HashSet;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec2, DVec3};
use muslin_core::implicit::ImplicitSettings;
use muslin_core::piece::MAX_PIECE_PARTICLES;
use muslin_core::shapes::{self, DressFormMeasurements};
use muslin_core::solver::Integrator;
use muslin_core::{
    Contour, Fabric, GridSpec, ModelBuilder, ModelError, Piece, Pins, Placement, SelfCollision,
    SettleCriterion, TriMesh,
};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

use crate::error::FormatError;
use crate::scenes::{BuiltScene, StepPlan};
use crate::solid::{read_solid, ImportOptions, LengthUnit, UpAxis};

/// Largest default step [s]: the demo's 1/600 s.
pub const MAX_DEFAULT_DT: f64 = 1.0 / 600.0;

/// Default step of the implicit solver [s].
pub const DEFAULT_IMPLICIT_DT: f64 = 1.0 / 100.0;

/// Steps cap of `until = "settled"` when `max_steps` is not given.
pub const DEFAULT_MAX_STEPS: u64 = 10_000;

/// Reads and checks a scene file; object files are resolved from its folder.
pub fn read_scene(path: &Path) -> Result<BuiltScene, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        FormatError::at_line(
            path,
            line,
            format!("expected UTF-8 text, found byte 0x{:02x}", bytes[at]),
        )
    })?;
    let base = path.parent().unwrap_or(Path::new(""));
    parse_scene(&text, base, path)
}

/// Parses a scene from `text`; relative object paths are resolved from
/// `base_dir`, and errors (and the default scene name, its stem) use
/// `name_for_errors`.
pub fn parse_scene(
    text: &str,
    base_dir: &Path,
    name_for_errors: &Path,
) -> Result<BuiltScene, FormatError> {
    let ctx = Context {
        path: name_for_errors,
        text,
    };
    let file: SceneFile = toml::from_str(text).map_err(|e| ctx.toml_error(&e))?;
    file.build(&ctx, base_dir)
}

pub(crate) struct Context<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Context<'_> {
    /// Line (from 1) of byte offset `offset`.
    pub(crate) fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    pub(crate) fn at(&self, span: &Range<usize>, message: impl Into<String>) -> FormatError {
        FormatError::at_line(self.path, self.line_of(span.start), message)
    }

    fn toml_error(&self, e: &toml::de::Error) -> FormatError {
        let message = e.message().trim().to_string();
        match e.span() {
            Some(span) => {
                // Quote the offending line: toml's messages do not name the key.
                let start = self.text[..span.start.min(self.text.len())]
                    .rfind('\n')
                    .map_or(0, |i| i + 1);
                let line = self.text[start..].lines().next().unwrap_or("").trim();
                if line.is_empty() || line.chars().count() > 100 {
                    self.at(&span, message)
                } else {
                    self.at(&span, format!("{message} (in `{line}`)"))
                }
            }
            None => FormatError::whole(self.path, message),
        }
    }
}

// ---------------------------------------------------------------------------
// The file's schema
// ---------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    simulation: Option<Spanned<SimulationSpec>>,
    fabric: Option<Spanned<FabricSpec>>,
    #[serde(default, rename = "object")]
    objects: Vec<Spanned<ObjectSpec>>,
    #[serde(default, rename = "piece")]
    pieces: Vec<Spanned<PieceSpec>>,
    #[serde(default, rename = "pattern")]
    patterns: Vec<Spanned<PatternSpec>>,
    #[serde(default, rename = "seam")]
    seams: Vec<Spanned<SeamTable>>,
    self_collision: Option<Spanned<SelfCollisionSpec>>,
}

/// `[self_collision]`: cloth against cloth (on when the table is present,
/// unless `enabled = false`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SelfCollisionSpec {
    #[serde(default = "yes")]
    enabled: bool,
    /// [m]; 0 or absent: the fabric thickness.
    #[serde(default)]
    thickness: f64,
    friction: Option<f64>,
    iterations: Option<u32>,
    /// [`SelfCollision::seam_bands`].
    #[serde(default)]
    seam_bands: bool,
}

fn yes() -> bool {
    true
}

/// `[fabric]`: a library fabric (`preset = "wang2011/gray-interlock"`, see
/// docs/fabrics.md) or the engine's default, then a data sheet's values
/// (`[fabric.kes]`, `[fabric.fast]` or `[fabric.cantilever]`, in the
/// instrument's units), then any field given here. Every field of
/// [`Fabric`] is here (tests/library.rs checks it).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FabricSpec {
    preset: Option<Spanned<String>>,
    kes: Option<Spanned<muslin_core::measurement::Kes>>,
    fast: Option<Spanned<muslin_core::measurement::Fast>>,
    cantilever: Option<Spanned<muslin_core::measurement::Cantilever>>,
    density: Option<f64>,
    thickness: Option<f64>,
    stretch_warp: Option<f64>,
    stretch_weft: Option<f64>,
    shear: Option<f64>,
    bending: Option<f64>,
    stretch_damping: Option<f64>,
    damping: Option<f64>,
    drag: Option<f64>,
    friction: Option<muslin_core::Friction>,
}

impl FabricSpec {
    fn build(self, ctx: &Context, span: &Range<usize>) -> Result<Fabric, FormatError> {
        let mut f = match &self.preset {
            None => Fabric::default(),
            Some(name) => match muslin_core::library::find(name.get_ref()) {
                Some(entry) => entry.fabric,
                None => {
                    return Err(ctx.at(
                        &name.span(),
                        format!(
                            "fabric.preset: unknown fabric \"{}\"; expected one of: {}",
                            name.get_ref(),
                            muslin_core::library::names().join(", ")
                        ),
                    ))
                }
            },
        };
        if let Some(kes) = &self.kes {
            kes.get_ref()
                .validate()
                .map_err(|m| ctx.at(&kes.span(), format!("fabric.{m}")))?;
            f = kes.get_ref().apply(&f);
        }
        if let Some(fast) = &self.fast {
            if self.kes.is_some() {
                return Err(ctx.at(&fast.span(), "fabric: give one data sheet, kes or fast"));
            }
            fast.get_ref()
                .validate()
                .map_err(|m| ctx.at(&fast.span(), format!("fabric.{m}")))?;
            f = fast.get_ref().apply(&f);
        }
        if let Some(c) = &self.cantilever {
            c.get_ref()
                .validate()
                .map_err(|m| ctx.at(&c.span(), format!("fabric.{m}")))?;
            f = c.get_ref().apply(&f);
        }
        let set = |field: &mut f64, value: Option<f64>| {
            if let Some(v) = value {
                *field = v;
            }
        };
        set(&mut f.density, self.density);
        set(&mut f.thickness, self.thickness);
        set(&mut f.stretch_warp, self.stretch_warp);
        set(&mut f.stretch_weft, self.stretch_weft);
        set(&mut f.shear, self.shear);
        set(&mut f.bending, self.bending);
        set(&mut f.stretch_damping, self.stretch_damping);
        set(&mut f.damping, self.damping);
        set(&mut f.drag, self.drag);
        if let Some(friction) = self.friction {
            f.friction = friction;
        }
        f.validate().map_err(|message| ctx.at(span, message))?;
        Ok(f)
    }
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimulationSpec {
    /// [s]
    dt: Option<f64>,
    steps: Option<u64>,
    until: Option<Spanned<String>>,
    max_steps: Option<u64>,
    /// [m/s²]
    gravity: Option<[f64; 3]>,
    #[serde(default)]
    grid: GridSetting,
    #[serde(default)]
    frames_every: u64,
    settle: Option<SettleSpec>,
    /// "leapfrog" (default) or "implicit".
    solver: Option<Spanned<String>>,
    implicit: Option<Spanned<ImplicitSettings>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SettleSpec {
    /// [J/kg]
    kinetic_energy: Option<f64>,
    /// [s]
    duration: Option<f64>,
}

/// `grid = "auto"` or `grid = [Nx, Ny, Nz]`.
#[derive(Default)]
struct GridSetting(GridSpec);

impl<'de> Deserialize<'de> for GridSetting {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct GridVisitor;
        impl<'de> Visitor<'de> for GridVisitor {
            type Value = GridSetting;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"auto\" or three cell counts [Nx, Ny, Nz]")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<GridSetting, E> {
                if s == "auto" {
                    Ok(GridSetting(GridSpec::Auto))
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(s), &self))
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<GridSetting, A::Error> {
                let mut dims = [0usize; 3];
                for (k, d) in dims.iter_mut().enumerate() {
                    *d = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(k, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                if dims.contains(&0) {
                    return Err(de::Error::custom(format!(
                        "expected cell counts of at least 1, found {dims:?}"
                    )));
                }
                Ok(GridSetting(GridSpec::Fixed(dims)))
            }
        }
        deserializer.deserialize_any(GridVisitor)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    name: Option<String>,
    file: Option<PathBuf>,
    builtin: Option<String>,
    #[serde(default)]
    unit: LengthUnit,
    #[serde(default)]
    up: UpAxis,
    /// [m]
    #[serde(default)]
    position: [f64; 3],
    /// Degrees about x, y, z.
    #[serde(default)]
    rotation: [f64; 3],
    scale: Option<f64>,
    // Builtin parameters, in `unit`.
    radius: Option<f64>,
    size: Option<Vec<f64>>,
    faces: Option<usize>,
    center: Option<[f64; 3]>,
    measurements: Option<DressFormSpec>,
}

/// `measurements = { ... }` of a builtin dress form [m]: a standard size
/// (`standard = "EU38"`, the default), then any girth or length given.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct DressFormSpec {
    standard: Option<String>,
    bust: Option<f64>,
    waist: Option<f64>,
    hip: Option<f64>,
    neck: Option<f64>,
    back_length: Option<f64>,
    shoulder_width: Option<f64>,
    waist_to_hip: Option<f64>,
    hip_to_base: Option<f64>,
    waist_height: Option<f64>,
}

impl DressFormSpec {
    fn build(&self) -> Result<DressFormMeasurements, String> {
        let mut m = match &self.standard {
            None => DressFormMeasurements::default(),
            Some(name) => {
                let size = shapes::StandardSize::ALL
                    .into_iter()
                    .find(|s| format!("EU{}", s.eu_number()).eq_ignore_ascii_case(name))
                    .ok_or_else(|| {
                        format!(
                            "measurements.standard: expected one of {}, found \"{name}\"",
                            shapes::StandardSize::ALL
                                .iter()
                                .map(|s| format!("EU{}", s.eu_number()))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })?;
                DressFormMeasurements::standard(size)
            }
        };
        for (key, value, field, range) in [
            ("bust", self.bust, &mut m.bust_girth_m, 0.4..2.0),
            ("waist", self.waist, &mut m.waist_girth_m, 0.3..2.0),
            ("hip", self.hip, &mut m.hip_girth_m, 0.4..2.0),
            ("neck", self.neck, &mut m.neck_girth_m, 0.15..0.8),
            (
                "back_length",
                self.back_length,
                &mut m.back_length_m,
                0.2..0.8,
            ),
            (
                "shoulder_width",
                self.shoulder_width,
                &mut m.shoulder_width_m,
                0.2..0.8,
            ),
            (
                "waist_to_hip",
                self.waist_to_hip,
                &mut m.waist_to_hip_m,
                0.05..0.5,
            ),
            (
                "hip_to_base",
                self.hip_to_base,
                &mut m.hip_to_base_m,
                0.02..0.5,
            ),
            (
                "waist_height",
                self.waist_height,
                &mut m.waist_height_m,
                0.5..2.5,
            ),
        ] {
            if let Some(v) = value {
                if !range.contains(&v) {
                    return Err(format!(
                        "measurements.{key} must be from {} to {} m, got {v}",
                        range.start, range.end
                    ));
                }
                *field = v;
            }
        }
        if m.waist_girth_m >= m.hip_girth_m.min(m.bust_girth_m) {
            return Err(format!(
                "measurements: the waist ({} m) must be smaller than the bust ({} m) and the hip ({} m)",
                m.waist_girth_m, m.bust_girth_m, m.hip_girth_m
            ));
        }
        Ok(m)
    }
}

use crate::scene_pattern::{PatternSpec, SeamTable};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PieceSpec {
    name: Option<String>,
    rectangle: Option<[f64; 2]>,
    circle: Option<CircleSpec>,
    contour: Option<Vec<[f64; 2]>>,
    holes: Option<Vec<Vec<[f64; 2]>>>,
    #[serde(default)]
    unit: LengthUnit,
    spacing: f64,
    /// [m]
    #[serde(default)]
    position: [f64; 3],
    /// Degrees about x, y, z.
    #[serde(default = "flat_face_up")]
    rotation: [f64; 3],
    #[serde(default)]
    center: bool,
    #[serde(default)]
    pins: Vec<[f64; 2]>,
    /// Degrees.
    #[serde(default)]
    grain_angle: f64,
    /// Layer order for self-collision (higher lies outside).
    #[serde(default)]
    layer: i32,
}

fn flat_face_up() -> [f64; 3] {
    [-90.0, 0.0, 0.0]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CircleSpec {
    radius: f64,
    #[serde(default = "default_segments")]
    segments: usize,
}

fn default_segments() -> usize {
    64
}

// ---------------------------------------------------------------------------
// From the schema to a BuiltScene
// ---------------------------------------------------------------------------

pub(crate) fn finite3(v: [f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

pub(crate) fn euler_deg(degrees: [f64; 3]) -> DQuat {
    let r = DVec3::from_array(degrees) * (std::f64::consts::PI / 180.0);
    DQuat::from_euler(glam::EulerRot::ZYX, r.z, r.y, r.x)
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into())
}

impl SceneFile {
    fn build(self, ctx: &Context, base_dir: &Path) -> Result<BuiltScene, FormatError> {
        let name = self.name.unwrap_or_else(|| stem(ctx.path));
        let fabric = match self.fabric {
            Some(spanned) => {
                let span = spanned.span();
                spanned.into_inner().build(ctx, &span)?
            }
            None => Fabric::default(),
        };
        let (sim_span, sim) = match self.simulation {
            Some(s) => (s.span(), s.into_inner()),
            None => (0..0, SimulationSpec::default()),
        };
        let mut builder = ModelBuilder::new(fabric).grid(sim.grid.0);
        if let Some(spanned) = self.self_collision {
            let span = spanned.span();
            let spec = spanned.into_inner();
            if spec.enabled {
                let defaults = SelfCollision::default();
                let settings = SelfCollision {
                    thickness: spec.thickness,
                    friction: spec.friction.unwrap_or(defaults.friction),
                    iterations: spec.iterations.unwrap_or(defaults.iterations),
                    seam_bands: spec.seam_bands,
                };
                settings
                    .validate()
                    .map_err(|message| ctx.at(&span, message))?;
                builder.self_collision = Some(settings);
            }
        }
        if let Some(g) = sim.gravity {
            if !finite3(g) {
                return Err(ctx.at(&sim_span, "simulation.gravity must be finite numbers"));
            }
            builder.gravity = Some(DVec3::from_array(g));
        }

        let mut imports = Vec::new();
        let mut object_names = HashSet::new();
        for (index, spanned) in self.objects.into_iter().enumerate() {
            let span = spanned.span();
            let spec = spanned.into_inner();
            let (name, mesh, report) = spec.build(ctx, &span, index, base_dir, &object_names)?;
            object_names.insert(name.clone());
            if let Some(report) = report {
                imports.push((name.clone(), report));
            }
            builder = builder.object(name, mesh);
        }

        if self.pieces.is_empty() && self.patterns.is_empty() {
            return Err(FormatError::whole(
                ctx.path,
                "expected at least one [[piece]] or [[pattern]] of fabric, found none",
            ));
        }
        if !self.seams.is_empty() && self.patterns.is_empty() {
            return Err(ctx.at(
                &self.seams[0].span(),
                "seam[0]: [[seam]] tables sew the panels of a [[pattern]]; the scene has none",
            ));
        }
        let mut piece_spans = Vec::new();
        let self_piece_count = self.pieces.len();
        for (index, spanned) in self.pieces.into_iter().enumerate() {
            let span = spanned.span();
            let piece = spanned.into_inner().build(ctx, &span, index)?;
            if builder.pieces.iter().any(|p| p.name == piece.name) {
                return Err(ctx.at(
                    &span,
                    format!(
                        "piece[{index}]: the name '{}' is already used by another piece",
                        piece.name
                    ),
                ));
            }
            builder = builder.piece(piece);
            piece_spans.push(span);
        }
        if !self.patterns.is_empty() {
            let spans = crate::scene_pattern::add_patterns(
                ctx,
                base_dir,
                self.patterns,
                self.seams,
                &mut builder,
            )?;
            piece_spans.extend(spans);
        }

        let first_pattern_piece = piece_spans
            .len()
            .min(builder.pieces.len())
            .min(self_piece_count);
        // Mesh the pieces now (objects left out: their grids are the costly
        // part and cannot fail), so meshing errors point at their piece and
        // the default step can be taken from the model.
        let pieces_only = ModelBuilder {
            objects: Vec::new(),
            ..builder.clone()
        };
        let model = pieces_only.build().map_err(|e| {
            let piece = match &e {
                ModelError::Contour { piece, .. } | ModelError::EmptyPiece(piece) => Some(piece),
                _ => None,
            };
            let index = piece.and_then(|name| builder.pieces.iter().position(|p| &p.name == name));
            match index {
                Some(i) if i < first_pattern_piece => {
                    ctx.at(&piece_spans[i], format!("piece[{i}]: {e}"))
                }
                Some(i) => ctx.at(&piece_spans[i], e.to_string()),
                None => FormatError::whole(ctx.path, e.to_string()),
            }
        })?;

        let integrator = match (
            sim.solver.as_ref().map(|s| s.get_ref().as_str()),
            &sim.implicit,
        ) {
            (None | Some("leapfrog"), None) => Integrator::Leapfrog,
            (None | Some("leapfrog"), Some(i)) => {
                return Err(ctx.at(
                    &i.span(),
                    "simulation.implicit: these settings need `solver = \"implicit\"`",
                ))
            }
            (Some("implicit"), settings) => {
                let settings = settings.as_ref().map(|s| *s.get_ref()).unwrap_or_default();
                if !(settings.tolerance.is_finite() && settings.tolerance > 0.0)
                    || settings.max_iterations == 0
                {
                    return Err(ctx.at(
                        &sim_span,
                        "simulation.implicit: tolerance must be a positive number and \
                         max_iterations at least 1",
                    ));
                }
                Integrator::Implicit(settings)
            }
            (Some(other), _) => {
                let span = sim
                    .solver
                    .as_ref()
                    .map(|s| s.span())
                    .unwrap_or(sim_span.clone());
                return Err(ctx.at(
                    &span,
                    format!("simulation.solver: expected \"leapfrog\" or \"implicit\", found \"{other}\""),
                ));
            }
        };
        let dt = match sim.dt {
            Some(dt) if dt.is_finite() && dt > 0.0 => dt,
            Some(dt) => {
                return Err(ctx.at(
                    &sim_span,
                    format!("simulation.dt must be a positive number of seconds, got {dt}"),
                ))
            }
            None => match integrator {
                Integrator::Leapfrog => model.stable_step_estimate().min(MAX_DEFAULT_DT),
                Integrator::Implicit(_) => DEFAULT_IMPLICIT_DT,
            },
        };
        let until_settled = match &sim.until {
            Some(u) if u.get_ref() == "settled" => true,
            Some(u) => {
                return Err(ctx.at(
                    &u.span(),
                    format!(
                        "simulation.until: expected \"settled\", found \"{}\"",
                        u.get_ref()
                    ),
                ))
            }
            None => false,
        };
        let plan = match (sim.steps, until_settled) {
            (Some(_), true) => {
                return Err(ctx.at(
                    &sim_span,
                    "simulation: give either `steps` or `until = \"settled\"`, not both",
                ))
            }
            (Some(0), false) => {
                return Err(ctx.at(&sim_span, "simulation.steps must be at least 1"));
            }
            (Some(n), false) => {
                if sim.max_steps.is_some() {
                    return Err(ctx.at(
                        &sim_span,
                        "simulation.max_steps caps `until = \"settled\"`; with `steps` leave it out",
                    ));
                }
                StepPlan::Fixed(n)
            }
            (None, _) => match sim.max_steps {
                Some(0) => {
                    return Err(ctx.at(&sim_span, "simulation.max_steps must be at least 1"));
                }
                max => StepPlan::UntilSettled {
                    max_steps: max.unwrap_or(DEFAULT_MAX_STEPS),
                },
            },
        };
        let mut settle = SettleCriterion::default();
        if let Some(s) = sim.settle {
            settle.kinetic_energy = s.kinetic_energy.unwrap_or(settle.kinetic_energy);
            settle.duration = s.duration.unwrap_or(settle.duration);
            let valid = |v: f64| v.is_finite() && v >= 0.0;
            if !valid(settle.kinetic_energy) || !valid(settle.duration) {
                return Err(ctx.at(
                    &sim_span,
                    "simulation.settle: kinetic_energy [J/kg] and duration [s] must be zero or positive",
                ));
            }
        }
        Ok(BuiltScene {
            name,
            builder,
            dt,
            plan,
            settle,
            frames_every: sim.frames_every,
            imports,
            integrator,
        })
    }
}

type ObjectBuild = (String, TriMesh, Option<crate::solid::ImportReport>);

impl ObjectSpec {
    fn build(
        self,
        ctx: &Context,
        span: &Range<usize>,
        index: usize,
        base_dir: &Path,
        taken: &HashSet<String>,
    ) -> Result<ObjectBuild, FormatError> {
        let label = match &self.name {
            Some(n) => format!("object[{index}] '{n}'"),
            None => format!("object[{index}]"),
        };
        let err = |message: String| ctx.at(span, format!("{label}: {message}"));
        let params = [
            ("radius", self.radius.is_some()),
            ("size", self.size.is_some()),
            ("faces", self.faces.is_some()),
            ("center", self.center.is_some()),
            ("measurements", self.measurements.is_some()),
        ];
        let (default_name, mut mesh, report) = match (&self.file, &self.builtin) {
            (Some(_), Some(_)) => {
                return Err(err("give either `file` or `builtin`, not both".into()));
            }
            (None, None) => {
                return Err(err(
                    "expected `file = \"path\"` or `builtin = \"dress_form\" | \"sphere\" | \"box\" | \"plane\"`"
                        .into(),
                ));
            }
            (Some(file), None) => {
                if let Some((key, _)) = params.iter().find(|(_, set)| *set) {
                    return Err(err(format!(
                        "`{key}` is a builtin parameter; an object read from a file has none"
                    )));
                }
                let path = base_dir.join(file);
                if !path.is_file() {
                    return Err(err(format!(
                        "object file not found: {} (relative paths are read from the scene file's folder)",
                        path.display()
                    )));
                }
                let (mesh, report) = read_solid(&path, &ImportOptions::new(self.unit, self.up))?;
                (stem(file), mesh, Some(report))
            }
            (None, Some(builtin)) => {
                let mesh = self.builtin_mesh(builtin, &params).map_err(err)?;
                (builtin.clone(), mesh, None)
            }
        };
        let scale = self.scale.unwrap_or(1.0);
        if !(scale.is_finite() && scale > 0.0) {
            return Err(err(format!("scale must be a positive number, got {scale}")));
        }
        if !finite3(self.position) || !finite3(self.rotation) {
            return Err(err("position and rotation must be finite numbers".into()));
        }
        mesh.transform(
            scale,
            euler_deg(self.rotation),
            DVec3::from_array(self.position),
        );
        if let Some(p) = mesh.positions.iter().find(|p| !p.is_finite()) {
            return Err(err(format!(
                "expected finite vertices after scale, rotation and position, found {p} (numbers too large)"
            )));
        }
        let name = match self.name {
            Some(name) => {
                if taken.contains(&name) {
                    return Err(err("this name is already used by another object".into()));
                }
                name
            }
            None => {
                let mut name = default_name.clone();
                let mut k = 2;
                while taken.contains(&name) {
                    name = format!("{default_name}_{k}");
                    k += 1;
                }
                name
            }
        };
        Ok((name, mesh, report))
    }

    /// The builtin's mesh, in metres, +Y up.
    fn builtin_mesh(&self, builtin: &str, params: &[(&str, bool)]) -> Result<TriMesh, String> {
        let allowed: &[&str] = match builtin {
            "dress_form" => &["faces", "measurements"],
            "sphere" => &["radius", "faces", "center"],
            "box" => &["size", "center"],
            "plane" => &["size", "center"],
            other => {
                return Err(format!(
                    "expected builtin \"dress_form\", \"sphere\", \"box\" or \"plane\", found \"{other}\""
                ))
            }
        };
        if let Some((key, _)) = params
            .iter()
            .find(|(key, set)| *set && !allowed.contains(key))
        {
            return Err(format!(
                "builtin \"{builtin}\" takes {}, not `{key}`",
                allowed
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        if builtin == "dress_form" && self.unit != LengthUnit::Metre {
            // The dress form is built to its real size; `unit` does not apply.
            return Err(
                "builtin \"dress_form\" is built to size in metres; leave out `unit`".into(),
            );
        }
        let unit = self.unit.scale_to_metres();
        let center = DVec3::from_array(self.center.unwrap_or_default()) * unit;
        let faces = self.faces.unwrap_or(4800);
        if !(1..=10_000_000).contains(&faces) {
            return Err(format!("faces must be from 1 to 10000000, got {faces}"));
        }
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v * unit)
            } else {
                Err(format!("{name} must be a positive length, got {v}"))
            }
        };
        let size = |n: usize, default: &[f64]| -> Result<Vec<f64>, String> {
            let size = self.size.clone().unwrap_or_else(|| default.to_vec());
            if size.len() != n {
                return Err(format!(
                    "builtin \"{builtin}\": expected size with {n} values, found {}",
                    size.len()
                ));
            }
            size.iter().map(|&v| positive("size", v)).collect()
        };
        let mut mesh = match builtin {
            "dress_form" => shapes::dress_form(
                &self.measurements.as_ref().map_or_else(
                    || Ok(DressFormMeasurements::default()),
                    DressFormSpec::build,
                )?,
                faces,
            ),
            "sphere" => {
                let mut m = shapes::sphere_with_faces(
                    positive("radius", self.radius.unwrap_or(0.5))?,
                    faces,
                );
                m.transform(1.0, DQuat::IDENTITY, center);
                m
            }
            "box" => {
                let s = size(3, &[1.0, 1.0, 1.0])?;
                shapes::box_mesh(DVec3::new(s[0], s[1], s[2]), center)
            }
            _ => {
                let s = size(2, &[2.0, 2.0])?;
                shapes::plane(s[0], s[1], center, DVec3::Y)
            }
        };
        mesh.transform(1.0, self.up.rotation_to_y_up(), DVec3::ZERO);
        Ok(mesh)
    }
}

impl PieceSpec {
    fn build(self, ctx: &Context, span: &Range<usize>, index: usize) -> Result<Piece, FormatError> {
        let name = self.name.clone().unwrap_or_else(|| format!("piece{index}"));
        let err = |message: String| ctx.at(span, format!("piece[{index}] '{name}': {message}"));
        let unit = self.unit.scale_to_metres();
        let point = |p: [f64; 2]| DVec2::from_array(p) * unit;
        let mut contour = match (&self.rectangle, &self.circle, &self.contour) {
            (Some([w, h]), None, None) => {
                if !(w.is_finite() && h.is_finite() && *w > 0.0 && *h > 0.0) {
                    return Err(err(format!(
                        "rectangle width and height must be positive, got [{w}, {h}]"
                    )));
                }
                Contour::rectangle(w * unit, h * unit)
            }
            (None, Some(c), None) => {
                if !(c.radius.is_finite() && c.radius > 0.0) {
                    return Err(err(format!(
                        "circle radius must be positive, got {}",
                        c.radius
                    )));
                }
                if !(3..=MAX_PIECE_PARTICLES).contains(&c.segments) {
                    return Err(err(format!(
                        "circle needs from 3 to {MAX_PIECE_PARTICLES} segments, got {}",
                        c.segments
                    )));
                }
                Contour::circle(c.radius * unit, c.segments)
            }
            (None, None, Some(points)) => Contour {
                outer: points.iter().map(|&p| point(p)).collect(),
                holes: Vec::new(),
            },
            (None, None, None) => {
                return Err(err(
                    "expected a shape: `rectangle = [w, h]`, `circle = { radius = r }` or `contour = [[x, y], ...]`"
                        .into(),
                ))
            }
            _ => {
                return Err(err(
                    "give one shape: `rectangle`, `circle` or `contour`, not several".into(),
                ))
            }
        };
        if let Some(holes) = &self.holes {
            contour.holes = holes
                .iter()
                .map(|h| h.iter().map(|&p| point(p)).collect())
                .collect();
        }
        contour
            .validate()
            .map_err(|e| err(format!("contour: {e}")))?;
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return Err(err(format!(
                "spacing must be a positive length, got {} {}",
                self.spacing, self.unit
            )));
        }
        let spacing = self.spacing * unit;
        if !finite3(self.position) || !finite3(self.rotation) || !self.grain_angle.is_finite() {
            return Err(err(
                "position, rotation and grain_angle must be finite numbers".into(),
            ));
        }
        let mut placement = Placement::from_euler_deg(
            DVec3::from_array(self.position),
            DVec3::from_array(self.rotation),
        );
        if self.center {
            let (lo, hi) = contour.outer.iter().fold(
                (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            );
            let c = 0.5 * (lo + hi);
            placement.position -= placement.rotation * DVec3::new(c.x, c.y, 0.0);
        }
        let mut pins = Vec::with_capacity(self.pins.len());
        for &p in &self.pins {
            let q = point(p);
            if !q.is_finite() || (!contour.contains(q) && contour.distance_to_boundary(q) > spacing)
            {
                return Err(err(format!("pin [{}, {}] is not on the piece", p[0], p[1])));
            }
            pins.push(q);
        }
        let mut piece = Piece::new(name.clone(), contour, spacing);
        piece.placement = placement;
        piece.grain_angle = self.grain_angle.to_radians();
        piece.layer = self.layer;
        if !pins.is_empty() {
            piece.pins = Pins::Points(pins);
        }
        Ok(piece)
    }
}
