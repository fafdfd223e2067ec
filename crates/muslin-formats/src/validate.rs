//! Validation scenes: the engine against physical tests with known answers
//! (docs/fabrics.md, "Validation"). Each runs the real engine (model,
//! implicit solver, pins) on a library fabric and returns the simulated
//! value beside its reference:
//!
//! - [`cantilever`]: ASTM D1388 option A / BS 3356 — a 25 mm strip held flat
//!   on a platform, its overhang bending under its own weight; the overhang
//!   at which the tip reaches the 41.5° incline gives the bending length
//!   `c = l / 2` (ASTM D1388; the exact heavy elastica at 41.5°), compared
//!   with the analytical `(B / (w g))^(1/3)`;
//! - [`cusick`]: BS 5058 / ISO 9073-9 — a 30 cm disc clamped on an 18 cm
//!   disc; drape coefficient and node count, compared with Petrak et al.
//!   2025's measured values;
//! - [`hanging_sheet`]: a strip held at its two ends, closer than its
//!   length; mid-span sag against Irvine's elastic catenary;
//! - [`clamped_sheet`]: a sheet clamped along one edge drooping under its
//!   weight, for the resolution test (the same drape at 5, 10, 20 mm).
//!
//! Static results do not depend on damping, so the scenes raise the
//! fabric's medium damping (to settle sooner) and settle to a tight
//! criterion ([`STATIC_SETTLE`]).

use muslin_core::implicit::ImplicitSettings;
use muslin_core::library::LibraryFabric;
use muslin_core::measurement::{self, CANTILEVER_INCLINE_DEG, STANDARD_GRAVITY};
use muslin_core::piece::mesh_contour;
use muslin_core::solver::Integrator;
use muslin_core::{
    Contour, DVec2, DVec3, Fabric, ModelBuilder, Piece, Pins, Placement, SettleCriterion,
    Simulation,
};
use serde::Serialize;
use std::collections::BTreeMap;

/// When a validation drape counts as static: kinetic energy below 1e-7 J/kg
/// (RMS speed 0.45 mm/s) for 0.3 s.
pub const STATIC_SETTLE: SettleCriterion = SettleCriterion {
    kinetic_energy: 1e-7,
    duration: 0.3,
};

/// Relative CG residual of the validation runs' implicit steps. The solve
/// stops at this fraction of a step's gravity impulse, so a loose solve
/// leaves forces of that order unbalanced, and a slow bending mode creeps
/// under the settle criterion's speed: the gray-interlock cantilever at
/// 2.5 mm read c −11.3 % at 1e-3, −1.6 % at 1e-4, −0.6 % at 1e-5 and
/// −0.8 % at 1e-6 (the whole search took 3.4 s at 1e-4, 4.0 s at 1e-5).
pub const STATIC_TOLERANCE: f64 = 1e-5;

/// Step of the validation runs [s].
pub const VALIDATION_DT: f64 = 0.01;

/// Simulated time at most per run [s].
pub const MAX_TIME: f64 = 20.0;

/// The fabric as the validation runs it: medium damping raised to
/// `damping` [1/s] (a static result does not depend on it), contacts
/// irrelevant (no objects).
fn damped(fabric: &Fabric, damping: f64) -> Fabric {
    Fabric {
        damping: fabric.damping.max(damping),
        ..fabric.clone()
    }
}

/// Runs `builder` (its model changed by `prepare`) with the implicit solver
/// until static; returns the simulation and whether it settled.
fn settle(
    builder: &ModelBuilder,
    prepare: impl FnOnce(&mut muslin_core::Model),
) -> Result<(Simulation, bool), String> {
    let mut model = builder.build().map_err(|e| e.to_string())?;
    prepare(&mut model);
    let mut sim = Simulation::new(model, VALIDATION_DT);
    sim.integrator = Integrator::Implicit(ImplicitSettings {
        tolerance: STATIC_TOLERANCE,
        max_iterations: 200,
    });
    sim.settle = STATIC_SETTLE;
    let settled = sim.run_until_settled((MAX_TIME / VALIDATION_DT) as u64, |_| {});
    if let Some(b) = &sim.blow_up {
        return Err(format!("blew up at step {}: {}", b.step, b.reason));
    }
    Ok((sim, settled))
}

/// The rest positions of `contour` meshed at `spacing` that satisfy `keep`
/// (to pin a region: pins are the particles nearest to given points).
fn rest_points(contour: &Contour, spacing: f64, keep: impl Fn(DVec2) -> bool) -> Vec<DVec2> {
    mesh_contour(contour, spacing)
        .map(|m| m.rest.into_iter().filter(|&p| keep(p)).collect())
        .unwrap_or_default()
}

// ---------------------------------------------------------------------------
// Cantilever (ASTM D1388)
// ---------------------------------------------------------------------------

/// Strip width of the cantilever test [m] (ASTM D1388: 25 mm).
pub const STRIP_WIDTH: f64 = 0.025;

/// One cantilever run: the overhang and the angle of its tip's chord.
#[derive(Clone, Debug, Serialize)]
pub struct CantileverRun {
    /// Overhang beyond the platform edge [m].
    pub overhang_m: f64,
    /// Angle below the horizontal of the chord from the platform edge to the
    /// tip [degrees].
    pub chord_angle_deg: f64,
    pub settled: bool,
}

/// The cantilever test of one fabric.
#[derive(Clone, Debug, Serialize)]
pub struct CantileverResult {
    /// Overhang at which the chord reaches 41.5° (interpolated) [m].
    pub overhang_m: f64,
    /// Bending length from it by Peirce's formula [m].
    pub bending_length_m: f64,
    /// `(B / (w g))^(1/3)` [m].
    pub reference_m: f64,
    pub runs: Vec<CantileverRun>,
}

/// A clamp made of pinned rows of particles: pins hold positions, so the
/// clamp holds the slope of the link between its last two rows, and the
/// discrete sheet bends as if clamped at that link's midpoint, half a
/// spacing behind the last pinned row (a finite-difference beam with the
/// clamp's rows as its ghost nodes). Measured on the cantilever: taking the
/// last row as the edge reads c 8.2 % / 4.1 % short at 2.5 / 1.25 mm
/// (first order in the spacing), taking the midpoint 0.5 % / 0.2 %.
///
/// For a sheet starting at x = 0, clamped by three pinned rows (the
/// one-sided bending stencils of the sheet's end row then see pinned rows
/// only) and free for `free` [m] beyond the clamp line, returns the spacing
/// `h` adjusted (within half a spacing over `free`) so that `free` is a
/// whole number of steps plus the half step behind the last row, the x of
/// the last pinned row, and the x of the clamp line.
fn clamp_rows(spacing: f64, free: f64) -> (f64, f64, f64) {
    let h = free / clamp_free(1.0, clamp_steps(spacing, free));
    let last_row = 2.0 * h;
    (h, last_row, last_row - 0.5 * h)
}

/// The whole steps of `spacing` [m] nearest to a free length `free` [m]
/// beyond the clamp line (at least 2; [`clamp_rows`]).
fn clamp_steps(spacing: f64, free: f64) -> i64 {
    ((free / spacing - 0.5).round() as i64).max(2)
}

/// The free length beyond the clamp line of `steps` whole steps of `h` [m]
/// and the half step behind the last pinned row ([`clamp_rows`]).
fn clamp_free(h: f64, steps: i64) -> f64 {
    (steps as f64 + 0.5) * h
}

/// A settled sheet clamped along one `width` [m] edge ([`clamp_rows`]).
struct Clamped {
    sim: Simulation,
    settled: bool,
    /// The spacing, adjusted [m].
    spacing: f64,
    /// Length of the sheet, clamp included [m] (its free end's rest x).
    length: f64,
    /// Rest x of the clamp line [m].
    edge: f64,
}

/// Settles a `width` [m] sheet, horizontal, free for `overhang` [m] beyond
/// a clamp of three pinned rows, cut with the grain at `grain_angle` [rad]
/// from its length.
fn clamped(
    fabric: &Fabric,
    spacing: f64,
    overhang: f64,
    width: f64,
    grain_angle: f64,
) -> Result<Clamped, String> {
    let (spacing, clamp, edge) = clamp_rows(spacing, overhang);
    let length = edge + overhang;
    let contour = Contour::rectangle(length, width);
    let mut piece = Piece::new("sheet", contour.clone(), spacing);
    piece.placement = Placement::horizontal(DVec3::ZERO);
    piece.grain_angle = grain_angle;
    piece.pins = Pins::Points(rest_points(&contour, spacing, |p| p.x <= clamp + 1e-9));
    let builder = ModelBuilder::new(damped(fabric, 5.0)).piece(piece);
    let (sim, settled) = settle(&builder, |_| {})?;
    Ok(Clamped {
        sim,
        settled,
        spacing,
        length,
        edge,
    })
}

/// Angle of the tip chord of a `width` [m] strip with `overhang` [m]
/// beyond a clamp of three rows of particles ([`clamp_rows`]: the overhang
/// and the chord are taken from the clamp line), along the grain at
/// `grain_angle` [rad] from the strip's length.
fn cantilever_run(
    fabric: &Fabric,
    spacing: f64,
    overhang: f64,
    width: f64,
    grain_angle: f64,
) -> Result<CantileverRun, String> {
    let Clamped {
        sim,
        settled,
        length,
        edge,
        ..
    } = clamped(fabric, spacing, overhang, width, grain_angle)?;
    let model = &sim.model;
    // The tip: the particles of the free end, mean position.
    let tip: Vec<usize> = (0..model.particle_count())
        .filter(|&i| model.rest[i].x >= length - 1e-9)
        .collect();
    let mean = tip
        .iter()
        .fold(DVec3::ZERO, |a, &i| a + sim.state.positions[i])
        / tip.len() as f64;
    // Placement::horizontal: u along +X from the origin, Y up.
    let (dx, dy) = (mean.x - edge, -mean.y);
    Ok(CantileverRun {
        overhang_m: overhang,
        chord_angle_deg: dy.atan2(dx).to_degrees(),
        settled,
    })
}

/// The cantilever test: finds the overhang whose tip chord makes 41.5°,
/// then ASTM D1388's `c = l / 2`. At 41.5° that is the exact heavy elastica
/// (`B θ'' = −w g (l − s) cos θ`, clamped, free tip, integrated
/// numerically: l = 2.0003 c); Peirce's fitted
/// `c = l [cos(θ/2) / (8 tan θ)]^(1/3)` reads 1.9 % higher.
///
/// The strip keeps one mesh across its width: overhangs are whole steps
/// (plus the half step behind the clamp's last row) of the given spacing,
/// tried from the analytical `2c` (only a first guess) and jumping by the
/// measured slope until two neighbouring overhangs bracket 41.5°; the
/// overhang is interpolated between them. (Adjusting the spacing to hit
/// any overhang remeshed the width each run and made the angle jump by
/// ±0.5°.)
pub fn cantilever(
    fabric: &Fabric,
    spacing: f64,
    width: f64,
    grain_angle: f64,
) -> Result<CantileverResult, String> {
    const MAX_RUNS: usize = 24;
    let reference = measurement::bending_length(fabric.bending, fabric.density);
    let target = CANTILEVER_INCLINE_DEG;
    let overhang = |steps: i64| clamp_free(spacing, steps);
    let mut runs: BTreeMap<i64, CantileverRun> = Default::default();
    let run = |steps: i64, runs: &mut BTreeMap<i64, CantileverRun>| {
        if let std::collections::btree_map::Entry::Vacant(slot) = runs.entry(steps) {
            slot.insert(cantilever_run(
                fabric,
                spacing,
                overhang(steps),
                width,
                grain_angle,
            )?);
        }
        Ok::<f64, String>(runs[&steps].chord_angle_deg)
    };
    let bracket = |runs: &BTreeMap<i64, CantileverRun>| {
        runs.iter()
            .zip(runs.iter().skip(1))
            .find_map(|((&n, a), (&m, b))| {
                (m == n + 1 && a.chord_angle_deg <= target && b.chord_angle_deg >= target)
                    .then_some(n)
            })
    };
    let mut n = clamp_steps(spacing, 2.0 * reference);
    let (a, b) = (run(n, &mut runs)?, run(n + 1, &mut runs)?);
    let slope = b - a;
    if !(slope.is_finite() && slope > 0.0) {
        return Err(format!(
            "the tip angle does not grow with the overhang ({a:.1}° at {:.1} mm, {b:.1}° at {:.1} mm)",
            overhang(n) * 1e3,
            overhang(n + 1) * 1e3
        ));
    }
    let found = loop {
        if let Some(n) = bracket(&runs) {
            break n;
        }
        if runs.len() >= MAX_RUNS {
            return Err(format!(
                "no two neighbouring overhangs bracket {target}° after {MAX_RUNS} runs"
            ));
        }
        // Jump by the slope from the run nearest to the target, at least
        // one step, toward the side not yet tried.
        let (&near, r) = runs
            .iter()
            .min_by(|a, b| {
                (a.1.chord_angle_deg - target)
                    .abs()
                    .total_cmp(&(b.1.chord_angle_deg - target).abs())
            })
            .expect("runs");
        let jump = ((target - r.chord_angle_deg) / slope).round() as i64;
        let up = r.chord_angle_deg < target;
        n = near + if up { jump.max(1) } else { jump.min(-1) };
        while runs.contains_key(&n) {
            n += if up { 1 } else { -1 };
        }
        if n < 2 {
            return Err(format!(
                "the strip's tip chord is steeper than {target}° at the shortest overhang"
            ));
        }
        run(n, &mut runs)?;
    };
    let (a, b) = (&runs[&found], &runs[&(found + 1)]);
    let overhang = a.overhang_m
        + (target - a.chord_angle_deg) * (b.overhang_m - a.overhang_m)
            / (b.chord_angle_deg - a.chord_angle_deg);
    Ok(CantileverResult {
        overhang_m: overhang,
        bending_length_m: 0.5 * overhang,
        reference_m: reference,
        runs: runs.into_values().collect(),
    })
}

// ---------------------------------------------------------------------------
// Cusick drape test (BS 5058, ISO 9073-9)
// ---------------------------------------------------------------------------

/// Specimen radius [m] (30 cm disc).
pub const CUSICK_SPECIMEN_RADIUS: f64 = 0.15;
/// Support disc radius [m] (18 cm disc).
pub const CUSICK_DISC_RADIUS: f64 = 0.09;
/// A node is a maximum of the shadow's radius that stands this far above
/// the minima on both sides [m].
pub const NODE_PROMINENCE: f64 = 0.005;

/// The Cusick test of one fabric.
#[derive(Clone, Debug, Serialize)]
pub struct CusickResult {
    /// Drape coefficient `(A_shadow − A_disc) / (A_specimen − A_disc)` [%].
    pub drape_coefficient_pct: f64,
    pub nodes: usize,
    /// Shadow area [m²].
    pub shadow_area_m2: f64,
    pub settled: bool,
    pub particles: usize,
    /// Simulated time to rest [s].
    pub simulated_s: f64,
}

/// A small deterministic out-of-plane imperfection [m] for particle `i`: a
/// perfectly flat, symmetric disc has no preferred buckling mode, a real
/// specimen always has one (a linear congruential sequence, ±0.5 mm).
fn imperfection(i: usize) -> f64 {
    let x = (i as u64)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((x >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 1e-3
}

/// The Cusick test: the specimen clamped over the support disc (its
/// particles within 9 cm + half a spacing pinned, as between the tester's
/// two discs), the rest released flat under gravity; when static, the
/// shadow is the union of the triangles projected on the floor, rasterised
/// at 1 mm.
pub fn cusick(fabric: &Fabric, spacing: f64) -> Result<CusickResult, String> {
    let segments =
        ((std::f64::consts::TAU * CUSICK_SPECIMEN_RADIUS / spacing).round() as usize).max(16);
    let contour = Contour::circle(CUSICK_SPECIMEN_RADIUS, segments);
    let mut piece = Piece::new("specimen", contour.clone(), spacing);
    piece.placement = Placement::horizontal(DVec3::ZERO);
    // The particles within half a spacing beyond the support's edge are
    // pinned too: the clamp line of pinned particles is half a spacing
    // inside its last ring ([`clamp_rows`]).
    piece.pins = Pins::Points(rest_points(&contour, spacing, |p| {
        p.length() <= CUSICK_DISC_RADIUS + 0.5 * spacing
    }));
    let builder = ModelBuilder::new(damped(fabric, 2.0)).piece(piece);
    let (sim, settled) = settle(&builder, |model| {
        for (i, p) in model.initial_positions.iter_mut().enumerate() {
            if model.inverse_mass[i] > 0.0 {
                p.y += imperfection(i);
            }
        }
    })?;
    let (area, profile) = shadow(&sim.state.positions, &sim.model.triangles);
    let disc = std::f64::consts::PI * CUSICK_DISC_RADIUS.powi(2);
    let specimen = std::f64::consts::PI * CUSICK_SPECIMEN_RADIUS.powi(2);
    Ok(CusickResult {
        drape_coefficient_pct: 100.0 * (area - disc) / (specimen - disc),
        nodes: count_nodes(&profile, NODE_PROMINENCE),
        shadow_area_m2: area,
        settled,
        particles: sim.model.particle_count(),
        simulated_s: sim.state.time,
    })
}

/// Area [m²] of the union of the triangles projected on the XZ plane,
/// rasterised at 1 mm over the specimen's square, and the largest radius of
/// the shadow in each of 360 one-degree sectors [m].
fn shadow(positions: &[DVec3], triangles: &[[u32; 3]]) -> (f64, Vec<f64>) {
    let pixel = 0.001;
    let half = CUSICK_SPECIMEN_RADIUS + 0.01;
    let n = (2.0 * half / pixel).ceil() as usize;
    let mut covered = vec![false; n * n];
    let to_grid = |p: DVec3| DVec2::new((p.x + half) / pixel, (p.z + half) / pixel);
    for t in triangles {
        let [a, b, c] = t.map(|i| to_grid(positions[i as usize]));
        let lo = a.min(b).min(c).floor().max(DVec2::ZERO);
        let hi = a.max(b).max(c).ceil().min(DVec2::splat(n as f64 - 1.0));
        let area = (b - a).perp_dot(c - a);
        if area.abs() < 1e-12 {
            continue;
        }
        for y in lo.y as usize..=hi.y as usize {
            for x in lo.x as usize..=hi.x as usize {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let w0 = (b - p).perp_dot(c - p) / area;
                let w1 = (c - p).perp_dot(a - p) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    covered[y * n + x] = true;
                }
            }
        }
    }
    let mut profile = vec![0.0f64; 360];
    let mut count = 0usize;
    for y in 0..n {
        for x in 0..n {
            if covered[y * n + x] {
                count += 1;
                let p = DVec2::new(
                    (x as f64 + 0.5) * pixel - half,
                    (y as f64 + 0.5) * pixel - half,
                );
                let sector = ((p.y.atan2(p.x).to_degrees() + 360.0) as usize) % 360;
                profile[sector] = profile[sector].max(p.length());
            }
        }
    }
    (count as f64 * pixel * pixel, profile)
}

/// Nodes of a closed radial profile: maxima (of the profile smoothed over
/// 7 sectors) that stand `prominence` [m] above the lowest point on each
/// side before a higher maximum.
fn count_nodes(profile: &[f64], prominence: f64) -> usize {
    let n = profile.len();
    let smooth: Vec<f64> = (0..n)
        .map(|i| (0..7).map(|k| profile[(i + n + k - 3) % n]).sum::<f64>() / 7.0)
        .collect();
    let mut nodes = 0;
    for i in 0..n {
        let v = smooth[i];
        let is_peak = smooth[(i + n - 1) % n] < v && smooth[(i + 1) % n] <= v;
        if !is_peak {
            continue;
        }
        // Walk each way until a higher value; the lowest point passed.
        let side = |step: isize| {
            let mut low = v;
            for k in 1..n {
                let j = (i as isize + step * k as isize).rem_euclid(n as isize) as usize;
                if smooth[j] > v {
                    break;
                }
                low = low.min(smooth[j]);
            }
            low
        };
        if v - side(1) >= prominence && v - side(-1) >= prominence {
            nodes += 1;
        }
    }
    nodes
}

// ---------------------------------------------------------------------------
// Hanging sheet (catenary)
// ---------------------------------------------------------------------------

/// Length of the hanging strip [m].
pub const SHEET_LENGTH: f64 = 1.0;
/// Width of the hanging strip [m].
pub const SHEET_WIDTH: f64 = 0.05;
/// Distance between its two held ends, as a fraction of its length.
pub const SHEET_SPAN: f64 = 0.8;

/// The hanging sheet of one fabric.
#[derive(Clone, Debug, Serialize)]
pub struct SagResult {
    /// Sag of the centre line at mid-span below the held ends [m].
    pub sag_m: f64,
    /// Irvine's elastic catenary [m].
    pub reference_m: f64,
    pub settled: bool,
}

/// Sag [m] of an elastic catenary (Irvine 1981, "Cable Structures", §2.2):
/// a cable of unstretched length `length` [m], axial stiffness `ea` [N],
/// weight per unstretched length `w` [N/m], held at two points at the same
/// height `span` [m] apart. The horizontal tension H solves
/// `span = H L / EA + (2H / w) asinh(w L / 2H)` (bisection on log H), and
/// `sag = (H / w) (√(1 + (w L / 2H)²) − 1) + w L² / (8 EA)`.
pub fn elastic_catenary_sag(length: f64, span: f64, ea: f64, w: f64) -> f64 {
    let span_of = |h: f64| h * length / ea + 2.0 * h / w * (w * length / (2.0 * h)).asinh();
    // span_of grows with H: from 0 (H → 0) past any span.
    let (mut lo, mut hi) = (1e-12_f64.ln(), 1e12_f64.ln());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if span_of(mid.exp()) < span {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let h = (0.5 * (lo + hi)).exp();
    let q = w * length / (2.0 * h);
    h / w * ((1.0 + q * q).sqrt() - 1.0) + w * length * length / (8.0 * ea)
}

/// The hanging sheet: a 1 m × 5 cm strip (warp along its length) whose
/// end rows are held 0.8 m apart, started on a circular arc of its own
/// length (no stretch) and left to hang; sag of the centre line at mid-span
/// against [`elastic_catenary_sag`] with `EA = k_warp · width`,
/// `w = ρ g · width`. Bending stiffens the real strip near its ends; with a
/// bending length of 1–3 cm against a 25 cm sag that is a small correction
/// the reference leaves out.
pub fn hanging_sheet(fabric: &Fabric, spacing: f64) -> Result<SagResult, String> {
    hanging_sheet_on_grain(fabric, spacing, false)
}

/// [`hanging_sheet`] with the strip cut along the weft when `along_weft`
/// (the piece's grain line at 90° to its length: `EA = stretch_weft ×
/// width`), so the sag checks that the grain line turns the fabric.
pub fn hanging_sheet_on_grain(
    fabric: &Fabric,
    spacing: f64,
    along_weft: bool,
) -> Result<SagResult, String> {
    let contour = Contour::rectangle(SHEET_LENGTH, SHEET_WIDTH);
    let mut piece = Piece::new("sheet", contour.clone(), spacing);
    if along_weft {
        piece.grain_angle = std::f64::consts::FRAC_PI_2;
    }
    let stiffness = if along_weft {
        fabric.stretch_weft
    } else {
        fabric.stretch_warp
    };
    piece.pins = Pins::Points(rest_points(&contour, spacing, |p| {
        p.x <= 1e-9 || p.x >= SHEET_LENGTH - 1e-9
    }));
    let builder = ModelBuilder::new(damped(fabric, 2.0)).piece(piece);
    // The circular arc of length L and chord S: R · 2α = L, 2R sin α = S.
    let (length, span) = (SHEET_LENGTH, SHEET_SPAN * SHEET_LENGTH);
    let (mut lo, mut hi) = (1e-6, std::f64::consts::PI - 1e-6);
    for _ in 0..100 {
        let alpha = 0.5 * (lo + hi);
        // sin α / α falls from 1 to 0 on (0, π).
        if alpha.sin() / alpha > span / length {
            lo = alpha;
        } else {
            hi = alpha;
        }
    }
    let alpha = 0.5 * (lo + hi);
    let radius = length / (2.0 * alpha);
    let (sim, settled) = settle(&builder, |model| {
        for (p, r) in model.initial_positions.iter_mut().zip(&model.rest) {
            let phi = (r.x / length - 0.5) * 2.0 * alpha;
            *p = DVec3::new(
                radius * phi.sin(),
                -(radius * phi.cos() - radius * alpha.cos()),
                r.y,
            );
        }
    })?;
    let model = &sim.model;
    // Mid-span centre line: the particles nearest to u = L/2, mean height.
    let mid: Vec<usize> = (0..model.particle_count())
        .filter(|&i| (model.rest[i].x - 0.5 * length).abs() <= 0.51 * spacing)
        .collect();
    let y = mid.iter().map(|&i| sim.state.positions[i].y).sum::<f64>() / mid.len() as f64;
    Ok(SagResult {
        sag_m: -y,
        reference_m: elastic_catenary_sag(
            length,
            span,
            stiffness * SHEET_WIDTH,
            fabric.density * STANDARD_GRAVITY * SHEET_WIDTH,
        ),
        settled,
    })
}

// ---------------------------------------------------------------------------
// Clamped sheet (resolution independence)
// ---------------------------------------------------------------------------

/// A sheet clamped along one edge, drooping under its weight.
#[derive(Clone, Debug, Serialize)]
pub struct DroopResult {
    /// Spacing [m].
    pub spacing_m: f64,
    /// Drop of the free edge's midpoint below the clamp [m].
    pub tip_drop_m: f64,
    /// Horizontal reach of the free edge's midpoint beyond the clamp line [m].
    pub tip_reach_m: f64,
    pub settled: bool,
    pub particles: usize,
}

/// A sheet clamped along one `width` [m] edge by three rows of particles,
/// `overhang` [m] beyond the clamp line ([`clamp_rows`]), warp along the
/// overhang.
pub fn clamped_sheet(
    fabric: &Fabric,
    spacing: f64,
    overhang: f64,
    width: f64,
) -> Result<DroopResult, String> {
    let Clamped {
        sim,
        settled,
        spacing,
        length,
        edge,
    } = clamped(fabric, spacing, overhang, width, 0.0)?;
    let model = &sim.model;
    let tip = (0..model.particle_count())
        .filter(|&i| model.rest[i].x >= length - 1e-9)
        .min_by(|&a, &b| {
            (model.rest[a].y - 0.5 * width)
                .abs()
                .total_cmp(&(model.rest[b].y - 0.5 * width).abs())
        })
        .ok_or("no particle on the free edge")?;
    let p = sim.state.positions[tip];
    Ok(DroopResult {
        spacing_m: spacing,
        tip_drop_m: -p.y,
        tip_reach_m: p.x - edge,
        settled,
        particles: model.particle_count(),
    })
}

// ---------------------------------------------------------------------------
// The report of `muslin validate`
// ---------------------------------------------------------------------------

/// One line of the validation report.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub scene: String,
    pub fabric: String,
    /// What is compared, with its unit.
    pub quantity: String,
    pub simulated: f64,
    pub reference: f64,
    /// `(simulated − reference) / |reference|`.
    pub relative_error: f64,
    /// Largest |relative error| that passes, where the check has a gate.
    pub tolerance: Option<f64>,
    /// Within tolerance (None: reported, not gated).
    pub pass: Option<bool>,
    /// Where the reference comes from.
    pub reference_source: String,
    pub note: String,
}

impl Check {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scene: &str,
        fabric: &str,
        quantity: &str,
        simulated: f64,
        reference: f64,
        tolerance: Option<f64>,
        reference_source: &str,
        note: String,
    ) -> Check {
        let relative_error = (simulated - reference) / reference.abs();
        Check {
            scene: scene.into(),
            fabric: fabric.into(),
            quantity: quantity.into(),
            simulated,
            reference,
            relative_error,
            tolerance,
            pass: tolerance.map(|t| relative_error.abs() <= t),
            reference_source: reference_source.into(),
            note,
        }
    }
}

/// Spearman's rank correlation of two equally long samples (ties share
/// their mean rank).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    fn ranks(v: &[f64]) -> Vec<f64> {
        let mut order: Vec<usize> = (0..v.len()).collect();
        order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
        let mut r = vec![0.0; v.len()];
        let mut k = 0;
        while k < order.len() {
            let mut m = k;
            while m + 1 < order.len() && v[order[m + 1]] == v[order[k]] {
                m += 1;
            }
            for &i in &order[k..=m] {
                r[i] = 0.5 * (k + m) as f64 + 1.0;
            }
            k = m + 1;
        }
        r
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let n = a.len() as f64;
    let mean = (n + 1.0) / 2.0;
    let cov: f64 = ra
        .iter()
        .zip(&rb)
        .map(|(x, y)| (x - mean) * (y - mean))
        .sum();
    let var = |r: &[f64]| r.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
    cov / (var(&ra) * var(&rb)).sqrt()
}

/// Which fabrics and spacings a validation run uses.
#[derive(Clone, Copy, Debug)]
pub struct ValidationPlan {
    /// Cantilever strip spacing [m].
    pub cantilever_spacing: f64,
    /// Cusick specimen spacing [m].
    pub cusick_spacing: f64,
    /// Hanging sheet spacing [m].
    pub sheet_spacing: f64,
}

impl ValidationPlan {
    /// `muslin validate`'s spacings: 1.25 mm strip (20 particles across
    /// the 25 mm strip), 2.5 mm Cusick (its drape coefficients still move
    /// from 5 to 2.5 mm, and their order across Petrak 2025's fabrics is
    /// right only at 2.5: docs/fabrics.md), 10 mm sheet.
    pub fn full() -> ValidationPlan {
        ValidationPlan {
            cantilever_spacing: 0.00125,
            cusick_spacing: 0.0025,
            sheet_spacing: 0.01,
        }
    }
}

/// Tolerance of the cantilever check (the 10 %).
pub const CANTILEVER_TOLERANCE: f64 = 0.10;
/// Tolerance of the hanging sheet's sag: 1 % (the reference leaves out
/// bending, whose bending length of 1–3 cm against a 25 cm sag is a small
/// correction).
pub const SAG_TOLERANCE: f64 = 0.01;

/// The cantilever check of one library fabric.
pub fn cantilever_check(f: &LibraryFabric, spacing: f64) -> Check {
    match cantilever(&f.fabric, spacing, STRIP_WIDTH, 0.0) {
        Ok(r) => Check::new(
            "cantilever (ASTM D1388, 41.5°)",
            &f.name,
            "bending length [m]",
            r.bending_length_m,
            r.reference_m,
            Some(CANTILEVER_TOLERANCE),
            "(B / (w g))^(1/3) from the fabric's bending rigidity and areal density",
            format!(
                "overhang {:.1} mm at 41.5° ({} runs), spacing {:.2} mm{}",
                r.overhang_m * 1e3,
                r.runs.len(),
                spacing * 1e3,
                if r.runs.iter().all(|r| r.settled) {
                    ""
                } else {
                    ", NOT all settled"
                }
            ),
        ),
        Err(e) => failed("cantilever (ASTM D1388, 41.5°)", &f.name, &e),
    }
}

/// A check whose simulation failed: NaN values, failing.
fn failed(scene: &str, fabric: &str, why: &str) -> Check {
    Check {
        scene: scene.into(),
        fabric: fabric.into(),
        quantity: "simulation".into(),
        simulated: f64::NAN,
        reference: f64::NAN,
        relative_error: f64::NAN,
        tolerance: Some(0.0),
        pass: Some(false),
        reference_source: String::new(),
        note: why.into(),
    }
}

/// The hanging-sheet check of one library fabric.
pub fn sag_check(f: &LibraryFabric, spacing: f64) -> Check {
    match hanging_sheet(&f.fabric, spacing) {
        Ok(r) => Check::new(
            "hanging sheet (1 m strip, ends 0.8 m apart)",
            &f.name,
            "mid-span sag [m]",
            r.sag_m,
            r.reference_m,
            Some(SAG_TOLERANCE),
            "Irvine 1981 elastic catenary, EA = stretch_warp × width",
            format!(
                "spacing {:.0} mm{}",
                spacing * 1e3,
                if r.settled { "" } else { ", NOT settled" }
            ),
        ),
        Err(e) => failed("hanging sheet", &f.name, &e),
    }
}

/// The Cusick check of one of Petrak et al. 2025's fabrics: the drape
/// coefficient against the measured one (reported, not gated: the
/// reference is a transcription and the tester's scatter is several
/// points), the node count in the note; with the simulated DC for
/// [`cusick_order_check`].
pub fn cusick_check(
    p: &muslin_core::library::Petrak2025Fabric,
    spacing: f64,
) -> (Check, Option<f64>) {
    use muslin_core::library::PETRAK2025_CITATION;
    let f = p.fabric();
    match cusick(&f.fabric, spacing) {
        Ok(r) => (
            Check::new(
                "Cusick drape (30 cm on 18 cm)",
                &f.name,
                "drape coefficient [%]",
                r.drape_coefficient_pct,
                p.drape_measured_pct,
                None,
                PETRAK2025_CITATION,
                format!(
                    "{} nodes; CLO3D simulated {:.1} %; spacing {:.1} mm, {} particles{}",
                    r.nodes,
                    p.drape_clo3d_pct,
                    spacing * 1e3,
                    r.particles,
                    if r.settled { "" } else { ", NOT settled" }
                ),
            ),
            Some(r.drape_coefficient_pct),
        ),
        Err(e) => (failed("Cusick drape", &f.name, &e), None),
    }
}

/// Gate of the Cusick order across fabrics: Spearman ρ of simulated vs
/// measured DC at least this.
pub const CUSICK_ORDER_MIN: f64 = 0.8;

/// The order of the simulated drape coefficients against the measured
/// ones: Spearman ρ, reference 1, passing at [`CUSICK_ORDER_MIN`].
pub fn cusick_order_check(simulated: &[f64], measured: &[f64]) -> Check {
    let rho = spearman(simulated, measured);
    let mut c = Check::new(
        "Cusick drape (30 cm on 18 cm)",
        "petrak2025/M1-M6",
        "Spearman rank correlation of DC, simulated vs measured",
        rho,
        1.0,
        None,
        muslin_core::library::PETRAK2025_CITATION,
        format!("1 = the measured order; passes at ρ ≥ {CUSICK_ORDER_MIN}"),
    );
    c.tolerance = Some(1.0 - CUSICK_ORDER_MIN);
    c.pass = Some(rho >= CUSICK_ORDER_MIN);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inextensible_catenary_limit() {
        // L = 2a sinh(S / 2a), sag = a (cosh(S / 2a) − 1); for S/L = 0.8,
        // a = 0.2923 L (solved independently), sag = 0.2906 L... check by
        // the identity sag² = (L/2)² − a² ... (a + sag)² − a² = (L/2)².
        let sag = elastic_catenary_sag(1.0, 0.8, 1e12, 1.0);
        // For the catenary: (a + d)² = a² + (L/2)², and L/2 = a sinh(S/2a).
        let a = ((0.5f64).powi(2) - sag * sag) / (2.0 * sag);
        assert!(
            (a * (0.4 / a).sinh() - 0.5).abs() < 1e-6,
            "a {a}, sag {sag}"
        );
    }

    #[test]
    fn nodes_of_a_sine_profile() {
        let profile: Vec<f64> = (0..360)
            .map(|i| 0.12 + 0.02 * (6.0 * (i as f64).to_radians()).cos())
            .collect();
        assert_eq!(count_nodes(&profile, NODE_PROMINENCE), 6);
        let flat = vec![0.15; 360];
        assert_eq!(count_nodes(&flat, NODE_PROMINENCE), 0);
    }

    #[test]
    fn spearman_of_orders() {
        assert!((spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
    }
}
