//! Sewing scenes: a pattern assembled on a body with the defaults of
//! `muslin sew` (fabric, spacing, solver, settle criterion).

use std::path::Path;

use muslin_core::assembly::{assemble, Assembly};
use muslin_core::implicit::ImplicitSettings;
use muslin_core::pattern::Pattern;
use muslin_core::placement::{self, PlaceOptions};
use muslin_core::solver::Integrator;
use muslin_core::{Fabric, ModelBuilder, SelfCollision, SettleCriterion, TriMesh};

use crate::error::FormatError;
use crate::scenes::{BuiltScene, StepPlan};
use crate::solid::ImportReport;

/// Defaults of a sewing run.
#[derive(Clone, Debug)]
pub struct SewOptions {
    /// Particle spacing [m].
    pub spacing: f64,
    pub fabric: Fabric,
    /// Step [s].
    pub dt: f64,
    /// Simulated time at most [s].
    pub max_time: f64,
    pub settle: SettleCriterion,
    /// Cloth against cloth; None switches it off.
    pub self_collision: Option<SelfCollision>,
}

impl Default for SewOptions {
    /// 1 cm spacing, [`sewing_fabric`], the implicit solver at 1/60 s, at
    /// most 10 s of simulated time, the engine's settle criterion,
    /// self-collision on.
    fn default() -> Self {
        SewOptions {
            spacing: 0.01,
            fabric: sewing_fabric(),
            dt: 1.0 / 60.0,
            max_time: 10.0,
            settle: SettleCriterion::default(),
            self_collision: Some(SelfCollision::default()),
        }
    }
}

/// The default garment fabric: the library's `wang2011/gray-interlock`, a
/// cotton/polyester interlock knit (t-shirt, 60 % cotton) as measured by
/// Wang, O'Brien & Ramamoorthi 2011 and mapped in
/// [`muslin_core::library::Wang2011Measurement`]: 187 g/m², 33 / 69 N/m
/// warp/weft and 18 N/m shear at small strain, bending 4.7e-6 N·m; 1 mm
/// thick (GarmentCode's simulator setting), friction 0.5.
pub fn sewing_fabric() -> Fabric {
    muslin_core::library::find("wang2011/gray-interlock")
        .expect("the library has wang2011/gray-interlock")
        .fabric
}

/// The pattern's pieces and seams at `spacing` [m]. Panels the pattern
/// does not place are placed around `body` ([`muslin_core::placement`])
/// when the pattern has stitches; without stitches (SVG, DXF) or without a
/// body, an error naming the panels (seams and placement then go in a
/// scene file).
pub fn placed_assembly(
    pattern: &Pattern,
    pattern_path: &Path,
    spacing: f64,
    body: Option<&TriMesh>,
) -> Result<Assembly, FormatError> {
    let mut assembly =
        assemble(pattern, spacing).map_err(|e| FormatError::whole(pattern_path, e.to_string()))?;
    if assembly.unplaced.is_empty() {
        return Ok(assembly);
    }
    let names: Vec<&str> = assembly
        .unplaced
        .iter()
        .map(|&p| pattern.panels[p].name.as_str())
        .collect();
    if pattern.stitches.is_empty() {
        return Err(FormatError::whole(
            pattern_path,
            format!(
                "panels without a placement: {}, and the pattern names no seams (SVG and DXF \
                 patterns have none): name them in a scene file ([[pattern]] and [[seam]] \
                 tables, docs/scene-format.md) and run `muslin run SCENE.toml`",
                names.join(", ")
            ),
        ));
    }
    let Some(body) = body else {
        return Err(FormatError::whole(
            pattern_path,
            format!(
                "panels without a placement: {} (give each a position in a scene file, or a body to place them around)",
                names.join(", ")
            ),
        ));
    };
    placement::place(
        &mut assembly.pieces,
        &assembly.unplaced,
        &[],
        body,
        &assembly.seams,
        &PlaceOptions::default(),
    )
    .map_err(|e| FormatError::whole(pattern_path, format!("automatic placement: {e}")))?;
    assembly.unplaced.clear();
    Ok(assembly)
}

/// Adds `assembly`'s pieces after the builder's own, with its seams and
/// held points renumbered to them, and the travel hint of a sewing run
/// (sewing moves pieces further per step).
pub fn add_assembly(builder: &mut ModelBuilder, assembly: Assembly) {
    let offset = builder.pieces.len();
    builder.pieces.extend(assembly.pieces);
    builder.held.extend(assembly.held.into_iter().map(|mut p| {
        p.piece += offset;
        p
    }));
    builder
        .seams
        .extend(assembly.seams.into_iter().map(|mut s| {
            for pair in &mut s.pairs {
                for p in pair.iter_mut() {
                    p.piece += offset;
                }
            }
            s
        }));
    builder.travel_hint = builder.travel_hint.max(0.05);
}

/// The pattern on `body` (named `body_name`), as a scene ready to run.
pub fn sew_scene(
    pattern: &Pattern,
    pattern_path: &Path,
    body_name: &str,
    body: TriMesh,
    import: Option<ImportReport>,
    options: &SewOptions,
) -> Result<BuiltScene, FormatError> {
    let assembly = placed_assembly(pattern, pattern_path, options.spacing, Some(&body))?;
    let mut builder = ModelBuilder::new(options.fabric.clone()).object(body_name, body);
    add_assembly(&mut builder, assembly);
    builder.self_collision = options.self_collision;
    Ok(BuiltScene {
        name: pattern.name.clone(),
        builder,
        dt: options.dt,
        plan: StepPlan::UntilSettled {
            max_steps: (options.max_time / options.dt).ceil() as u64,
        },
        settle: options.settle,
        frames_every: 0,
        imports: import
            .map(|r| (body_name.to_string(), r))
            .into_iter()
            .collect(),
        integrator: Integrator::Implicit(ImplicitSettings::default()),
    })
}

/// The assembly benchmark (issues "assembly" and "implicit solver"): the
/// GarmentCode shirt on `bodies/mean_all.obj` at `spacing` [m] (1 cm for
/// the issues' row) with [`sewing_fabric`], to settled; with `leapfrog`,
/// the same with leapfrog at its stable step.
pub fn benchmark_shirt(leapfrog: bool, spacing: f64) -> Result<BuiltScene, FormatError> {
    benchmark_garment("shirt", leapfrog, spacing, false)
}

/// [`benchmark_shirt`] for the GarmentCode `garment` (`shirt`, `hoody`),
/// with seam bands on or off ([`muslin_core::SelfCollision::seam_bands`]).
pub fn benchmark_garment(
    garment: &str,
    leapfrog: bool,
    spacing: f64,
    seam_bands: bool,
) -> Result<BuiltScene, FormatError> {
    let path = crate::scenes::asset_path(&format!(
        "patterns/garmentcode/{garment}_mean_specification.json"
    ))?;
    let pattern = crate::read_pattern(&path)?;
    let (body, report) = crate::scenes::load("bodies/mean_all.obj", crate::LengthUnit::Metre)?;
    let options = SewOptions {
        spacing,
        self_collision: Some(muslin_core::SelfCollision {
            seam_bands,
            ..Default::default()
        }),
        ..SewOptions::default()
    };
    let mut scene = sew_scene(&pattern, &path, "mean_all", body, Some(report), &options)?;
    scene.name = format!("sew_{garment}");
    if leapfrog {
        // Leapfrog's stable step for these pieces (well under the scenes' cap).
        let dt = crate::scenes::stable_dt(&scene.builder);
        scene.integrator = Integrator::Leapfrog;
        scene.dt = dt;
        scene.plan = StepPlan::UntilSettled {
            max_steps: (options.max_time / dt).ceil() as u64,
        };
    }
    Ok(scene)
}
