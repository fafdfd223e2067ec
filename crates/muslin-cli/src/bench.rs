//! `muslin bench`: the engine issue's benchmark cases, timed end to end,
//! printed as a table and optionally written as JSON rows.
//!
//! Each case is a built-in scene (muslin_formats::scenes). Timings are
//! medians of `--repeat` runs; brute force (1×1×1 grid) is timed over the
//! last `--brute-force-steps` steps of the run (the state of the earlier
//! steps comes from an automatic-grid run) and scaled to the case's step
//! count, labelled `scaled_from_steps`. The
//! scaling case runs in a child process so its peak memory is its own.

use crate::CliError;
use muslin_core::{GridSpec, Simulation};
use muslin_formats::scenes::{self, BuiltScene, StepPlan};
use muslin_formats::LengthUnit;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Write the results as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Only the cases whose name contains this (torso, chair, mean_all, spread,
    /// scaling, peers, implicit, sew, self).
    #[arg(long)]
    pub case: Option<String>,
    /// Runs per row; the median is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Steps of the brute-force (1×1×1) rows before scaling.
    #[arg(long, default_value_t = 20)]
    pub brute_force_steps: u64,
}

/// One row of the benchmark (JSON keys are a promise to scripts).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BenchRow {
    pub case: String,
    /// `[Nx, Ny, Nz]` of the (first) object's grid, and whether it was automatic.
    pub grid: [usize; 3],
    pub grid_auto: bool,
    pub particles: usize,
    pub faces: usize,
    pub steps: u64,
    /// Whole steps [s] (median over runs), scaled to `steps` when
    /// `scaled_from_steps` is set.
    pub total_s: f64,
    /// Collision detection + correction [s].
    pub collision_s: f64,
    pub forces_s: f64,
    pub integration_s: f64,
    pub ms_per_step: f64,
    /// Model build (meshing, grid) [s].
    pub build_s: f64,
    pub scaled_from_steps: Option<u64>,
    pub runs: usize,
    pub threads: usize,
    pub penetrations: usize,
    pub max_contacts: usize,
    /// Lowest particle distance to the object's surface [m] at the end.
    pub min_surface_distance_m: f64,
    pub thickness_m: f64,
    /// Peak resident memory of the process [MB] (its own process for the
    /// scaling case).
    pub peak_rss_mb: Option<f64>,
    /// Set when the run blew up (its timings then cover fewer steps).
    pub blow_up: Option<String>,
    /// "leapfrog" or "implicit".
    #[serde(default)]
    pub solver: String,
    /// Step [s].
    #[serde(default)]
    pub dt_s: f64,
    /// Implicit solver: mean CG iterations per step.
    #[serde(default)]
    pub cg_iterations_mean: Option<f64>,
    /// Simulated time [s] and whether the run settled (rows timed to
    /// settled run until the settle criterion holds).
    #[serde(default)]
    pub simulated_time_s: f64,
    #[serde(default)]
    pub settled: bool,
    /// Seams, and those still open at the end (assembly rows).
    #[serde(default)]
    pub seams: usize,
    #[serde(default)]
    pub open_seams: usize,
    /// Cloth-against-cloth stage [s] (0 when off), and its ratio to the
    /// object collision stages (`collision_s`).
    #[serde(default)]
    pub self_collision_s: f64,
    #[serde(default)]
    pub self_to_object_collision: Option<f64>,
    /// Intersecting cloth triangle pairs at the end (exact test).
    #[serde(default)]
    pub self_intersections: usize,
}

struct Case {
    name: String,
    make: Box<dyn Fn(GridSpec) -> Result<BuiltScene, CliError>>,
    grids: Vec<GridSpec>,
}

fn cases() -> Vec<Case> {
    let fixed = |d: [usize; 3]| GridSpec::Fixed(d);
    let paper_torso = vec![
        fixed([1, 1, 1]),
        fixed([5, 5, 5]),
        fixed([15, 23, 7]),
        fixed([50, 70, 30]),
        fixed([100, 250, 50]),
        GridSpec::Auto,
    ];
    let chair_grids = vec![
        fixed([1, 1, 1]),
        fixed([50, 50, 50]),
        fixed([100, 250, 50]),
        GridSpec::Auto,
    ];
    vec![
        Case {
            name: "torso".into(),
            make: Box::new(|g| Ok(scenes::torso(g))),
            grids: paper_torso,
        },
        Case {
            name: "chair_oak".into(),
            make: Box::new(|g| {
                Ok(scenes::chair_sized(
                    "objects/oakChair.obj",
                    LengthUnit::Centimetre,
                    g,
                )?)
            }),
            grids: chair_grids.clone(),
        },
        Case {
            name: "chair_mean_all".into(),
            make: Box::new(|g| {
                Ok(scenes::chair_sized(
                    "bodies/mean_all.obj",
                    LengthUnit::Metre,
                    g,
                )?)
            }),
            grids: chair_grids,
        },
        Case {
            name: "peers_sphere".into(),
            make: Box::new(|_| Ok(scenes::peers()?)),
            grids: vec![GridSpec::Auto],
        },
        Case {
            name: "peers_sphere_implicit".into(),
            make: Box::new(|_| Ok(scenes::peers_implicit()?)),
            grids: vec![GridSpec::Auto],
        },
        Case {
            name: "sew_shirt_implicit".into(),
            make: Box::new(|_| Ok(muslin_formats::sew::benchmark_shirt(false, 0.01)?)),
            grids: vec![GridSpec::Auto],
        },
        Case {
            name: "sew_shirt_leapfrog".into(),
            make: Box::new(|_| Ok(muslin_formats::sew::benchmark_shirt(true, 0.01)?)),
            grids: vec![GridSpec::Auto],
        },
    ]
    .into_iter()
    .chain(SPREAD_GROUPS.iter().flat_map(|&(group, garment, bands)| {
        SPREAD_SPACINGS.iter().map(move |&spacing| Case {
            name: format!("{group}_{spacing:.4}"),
            make: Box::new(move |_| {
                Ok(muslin_formats::sew::benchmark_garment(
                    garment, false, spacing, bands,
                )?)
            }),
            grids: vec![GridSpec::Auto],
        })
    }))
    .chain([
        Case {
            name: "self_torso".into(),
            make: Box::new(|g| Ok(scenes::with_self_collision(scenes::torso(g)))),
            grids: vec![GridSpec::Auto],
        },
        Case {
            name: "self_pile_50k".into(),
            make: Box::new(|_| Ok(scenes::pile(50_000))),
            grids: vec![GridSpec::Auto],
        },
        Case {
            name: "scaling".into(),
            make: Box::new(|_| Ok(scenes::scaling(100_000, 1_000_000))),
            grids: vec![GridSpec::Auto],
        },
    ])
    .collect()
}

/// Particle spacings [m] of the `spread_*` rows: a garment sewn with
/// self-collision at 2 cm ± 5 %. Whether a seam closes depends on the
/// trajectory's details (docs/benchmarks.md): one spacing says little, the
/// share of seams closed over these says how robust the sewing is.
const SPREAD_SPACINGS: [f64; 5] = [0.019, 0.0195, 0.02, 0.0205, 0.021];

/// The spread's groups of rows: (row prefix, GarmentCode garment, seam
/// bands on).
const SPREAD_GROUPS: [(&str, &str, bool); 4] = [
    ("spread_shirt", "shirt", false),
    ("spread_hoody", "hoody", false),
    ("spread_bands_shirt", "shirt", true),
    ("spread_bands_hoody", "hoody", true),
];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn run_row(case: &Case, grid: GridSpec, args: &BenchArgs) -> Result<BenchRow, CliError> {
    let brute = grid == GridSpec::Fixed([1, 1, 1]);
    let mut totals = Vec::new();
    let mut collisions = Vec::new();
    let mut forces = Vec::new();
    let mut integrations = Vec::new();
    let mut selfs = Vec::new();
    let mut builds = Vec::new();
    let mut last: Option<(Simulation, u64, u64)> = None;
    let runs = if brute { 1 } else { args.repeat.max(1) };
    for _ in 0..runs {
        // Free the previous run first: peak memory is one run's.
        drop(last.take());
        let scene = (case.make)(grid)?;
        let (mut planned, until_settled) = match scene.plan {
            StepPlan::Fixed(n) => (n, false),
            StepPlan::UntilSettled { max_steps } => (max_steps, true),
        };
        let t = Instant::now();
        let model = scene.builder.build()?;
        builds.push(t.elapsed().as_secs_f64());
        let (sim, steps) = if brute {
            // Brute force is timed over the run's last steps, when the cloth
            // touches the object, not its first ones, when nothing does: run
            // to there with the automatic grid, then carry the state over.
            let timed = args.brute_force_steps.min(planned);
            let lead = (case.make)(GridSpec::Auto)?.builder.build()?;
            let mut warm = scene.simulation(lead);
            warm.run(planned - timed, |_| {});
            let mut sim = scene.simulation(model);
            sim.state = warm.state;
            sim.run(timed, |_| {});
            (sim, timed)
        } else if until_settled {
            // Timed to settled: the row's steps are those it took.
            let mut sim = scene.simulation(model);
            sim.run_until_settled(planned, |_| {});
            planned = sim.state.step.max(1);
            (sim, planned)
        } else {
            let mut sim = scene.simulation(model);
            sim.run(planned, |_| {});
            (sim, planned)
        };
        let r = sim.report();
        let ran = (r.steps - (planned - steps)).max(1);
        let scale = planned as f64 / ran as f64;
        totals.push(r.wall_s * scale);
        collisions.push((r.stages["collision_detection"] + r.stages["correction"]) * scale);
        forces.push(r.stages["forces"] * scale);
        integrations.push(r.stages["integration"] * scale);
        selfs.push(r.stages["self_collision"] * scale);
        last = Some((sim, planned, ran));
    }
    let (sim, planned, ran) = last.expect("at least one run");
    let r = sim.report();
    let th = sim.model.fabric.thickness;
    let min_distance = sim
        .state
        .positions
        .iter()
        .filter_map(|&p| {
            sim.model
                .objects
                .iter()
                .filter_map(|o| o.distance_within(p, 0.05))
                .reduce(f64::min)
        })
        .fold(f64::INFINITY, f64::min);
    let total = median(totals);
    let (collision_s, self_collision_s) = (median(collisions), median(selfs));
    Ok(BenchRow {
        case: case.name.clone(),
        grid: r.objects[0].grid,
        grid_auto: grid == GridSpec::Auto,
        particles: r.particles,
        faces: r.faces,
        steps: planned,
        total_s: total,
        collision_s,
        forces_s: median(forces),
        integration_s: median(integrations),
        ms_per_step: 1e3 * total / planned as f64,
        build_s: median(builds),
        scaled_from_steps: brute.then_some(ran),
        runs,
        threads: rayon::current_num_threads(),
        penetrations: r.penetrations,
        max_contacts: r.max_contacts,
        min_surface_distance_m: min_distance,
        thickness_m: th,
        peak_rss_mb: peak_rss_mb(),
        blow_up: r.blow_up.map(|b| format!("step {}: {}", b.step, b.reason)),
        solver: r.solver.into(),
        dt_s: r.dt_s,
        cg_iterations_mean: r.linear_solve.as_ref().map(|l| l.mean_iterations),
        simulated_time_s: r.simulated_time_s,
        settled: r.settled,
        seams: r.seams.len(),
        open_seams: r.seams.iter().filter(|s| !s.closed).count(),
        self_collision_s,
        self_to_object_collision: r
            .self_collision
            .is_some()
            .then(|| self_collision_s / collision_s),
        self_intersections: r.self_intersections,
    })
}

/// Runs the scaling case in a child process (its own peak memory).
fn run_isolated(case: &str, args: &BenchArgs) -> Result<Vec<BenchRow>, CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError::failure(e.to_string()))?;
    let json =
        std::env::temp_dir().join(format!("muslin-bench-{}-{case}.json", std::process::id()));
    let status = std::process::Command::new(exe)
        .args(["bench", "--case", case, "--repeat"])
        .arg(args.repeat.to_string())
        .arg("--json")
        .arg(&json)
        .env("MUSLIN_BENCH_CHILD", "1")
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|e| CliError::failure(format!("cannot run the {case} case: {e}")))?;
    if !status.success() {
        return Err(CliError::failure(format!(
            "the {case} case failed ({status})"
        )));
    }
    let text = std::fs::read_to_string(&json).map_err(|e| CliError::failure(e.to_string()))?;
    let _ = std::fs::remove_file(&json);
    serde_json::from_str(&text).map_err(|e| CliError::failure(e.to_string()))
}

pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let child = std::env::var_os("MUSLIN_BENCH_CHILD").is_some();
    let mut rows = Vec::new();
    println!(
        "{:<16} {:>14} {:>4} {:>9} {:>8} {:>6} {:>9} {:>9} {:>8} {:>8} {:>6} {:>8}",
        "case",
        "grid",
        "auto",
        "particles",
        "faces",
        "steps",
        "total_s",
        "collis_s",
        "forces_s",
        "ms/step",
        "pen",
        "rss_MB"
    );
    for case in cases() {
        if let Some(filter) = &args.case {
            if !case.name.contains(filter.as_str()) {
                continue;
            }
        }
        let isolated = case.name == "scaling" && !child;
        let case_rows = if isolated {
            run_isolated(&case.name, args)?
        } else {
            case.grids
                .iter()
                .map(|&g| run_row(&case, g, args))
                .collect::<Result<Vec<_>, _>>()?
        };
        for row in case_rows {
            println!(
                "{:<16} {:>14} {:>4} {:>9} {:>8} {:>6} {:>9.3} {:>9.3} {:>8.3} {:>8.3} {:>6} {:>8}{}",
                row.case,
                format!("{}x{}x{}", row.grid[0], row.grid[1], row.grid[2]),
                if row.grid_auto { "yes" } else { "" },
                row.particles,
                row.faces,
                row.steps,
                row.total_s,
                row.collision_s,
                row.forces_s,
                row.ms_per_step,
                row.penetrations,
                row.peak_rss_mb.map(|m| format!("{m:.0}")).unwrap_or_default(),
                row.scaled_from_steps
                    .map(|s| format!("  (scaled from {s} steps)"))
                    .unwrap_or_default()
            );
            if let Some(it) = row.cg_iterations_mean {
                println!(
                    "  implicit, dt {:.4} s, {it:.1} CG iterations per step",
                    row.dt_s
                );
            }
            if row.case.starts_with("sew") || row.case.starts_with("spread") {
                println!(
                    "  {} at {:.2} s simulated (dt {:.2e} s), {} seams open",
                    if row.settled {
                        "settled"
                    } else {
                        "NOT settled"
                    },
                    row.simulated_time_s,
                    row.dt_s,
                    row.open_seams
                );
            }
            if let Some(ratio) = row.self_to_object_collision {
                println!(
                    "  self-collision {:.3} s ({:.2} ms/step) = {ratio:.2}× the object collision stages; \
                     {} intersecting triangle pairs at the end",
                    row.self_collision_s,
                    1e3 * row.self_collision_s / row.steps as f64,
                    row.self_intersections
                );
            }
            if let Some(b) = &row.blow_up {
                println!("  BLOW-UP: {b}");
            }
            rows.push(row);
        }
    }
    for (group, _, _) in SPREAD_GROUPS {
        let spread: Vec<&BenchRow> = rows
            .iter()
            .filter(|r| r.case.starts_with(&format!("{group}_")))
            .collect();
        if spread.is_empty() {
            continue;
        }
        let seams: usize = spread.iter().map(|r| r.seams).sum();
        let open: usize = spread.iter().map(|r| r.open_seams).sum();
        println!(
            "{group}: {} of {seams} seams closed over {} spacings; {} of {} runs with every seam closed, {} settled; {} intersecting triangle pairs in all ({} runs with any)",
            seams - open,
            spread.len(),
            spread.iter().filter(|r| r.open_seams == 0).count(),
            spread.len(),
            spread.iter().filter(|r| r.settled).count(),
            spread.iter().map(|r| r.self_intersections).sum::<usize>(),
            spread.iter().filter(|r| r.self_intersections > 0).count()
        );
    }
    let best_fixed = |case: &str| {
        rows.iter()
            .filter(|r| r.case == case && !r.grid_auto && r.scaled_from_steps.is_none())
            .map(|r| r.total_s)
            .fold(f64::INFINITY, f64::min)
    };
    for r in rows.iter().filter(|r| r.grid_auto) {
        let best = best_fixed(&r.case);
        let brute = rows
            .iter()
            .find(|b| b.case == r.case && b.grid == [1, 1, 1] && !b.grid_auto);
        if best.is_finite() {
            print!(
                "{}: automatic grid / best fixed grid = {:.2}",
                r.case,
                r.total_s / best
            );
            if let Some(b) = brute {
                print!("; brute force / automatic = {:.0}×", b.total_s / r.total_s);
            }
            println!();
        }
    }
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&rows).map_err(|e| CliError::failure(e.to_string()))?;
        muslin_formats::write_atomic_bytes(path, text.as_bytes()).map_err(CliError::output)?;
    }
    Ok(())
}
