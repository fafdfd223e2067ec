//! The run loop: steps a model's state, accumulates stage timings, decides
//! when the cloth has settled, and makes the end-of-run report.

use crate::model::Model;
use crate::solver::{self, Scratch, StepReport, STAGES};
use crate::state::{deterministic_sum, State};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// When a drape counts as settled: the kinetic energy per kilogram of fabric
/// stays below `kinetic_energy` [J/kg] for `duration` [s] of simulated time.
/// Per kilogram, so the criterion is the same for any spacing or piece size
/// (1e-4 J/kg is an RMS speed of 1.4 cm/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleCriterion {
    pub kinetic_energy: f64,
    pub duration: f64,
}

impl Default for SettleCriterion {
    fn default() -> Self {
        SettleCriterion {
            kinetic_energy: 1e-4,
            duration: 0.2,
        }
    }
}

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlowUp {
    pub step: u64,
    pub reason: String,
}

/// A model with its state, stepped by the leapfrog solver.
pub struct Simulation {
    pub model: Model,
    pub state: State,
    /// Step [s].
    pub dt: f64,
    pub settle: SettleCriterion,
    scratch: Scratch,
    stage_seconds: [f64; 4],
    wall_seconds: f64,
    calm_time: f64,
    max_contacts: usize,
    corrected_total: u64,
    last: StepReport,
    pub blow_up: Option<BlowUp>,
}

/// Speed above which a particle is taken to have blown up [m/s]: nothing in
/// a drape moves like this (free fall from 10 m reaches 14 m/s).
pub const RUNAWAY_SPEED: f64 = 200.0;

impl Simulation {
    pub fn new(model: Model, dt: f64) -> Simulation {
        let state = State::new(&model);
        Simulation {
            model,
            state,
            dt,
            settle: SettleCriterion::default(),
            scratch: Scratch::default(),
            stage_seconds: [0.0; 4],
            wall_seconds: 0.0,
            calm_time: 0.0,
            max_contacts: 0,
            corrected_total: 0,
            last: StepReport::default(),
            blow_up: None,
        }
    }

    /// One step; returns its report. Does nothing after a blow-up.
    pub fn step(&mut self) -> StepReport {
        if self.blow_up.is_some() {
            return self.last;
        }
        let t = Instant::now();
        let r = solver::step(&self.model, &mut self.state, &mut self.scratch, self.dt);
        self.wall_seconds += t.elapsed().as_secs_f64();
        for (total, s) in self.stage_seconds.iter_mut().zip(r.stages) {
            *total += s;
        }
        if !r.finite {
            self.blow_up = Some(BlowUp {
                step: self.state.step,
                reason: "a force or position became NaN or infinite; the step is too large \
                         for the stiffness (see stable_dt_estimate_s)"
                    .into(),
            });
        } else if r.max_speed > RUNAWAY_SPEED {
            // Undo the step: the positions it started from are the last good state.
            self.state.positions.clone_from(&self.state.positions_prev);
            self.state.velocities.fill(glam::DVec3::ZERO);
            self.blow_up = Some(BlowUp {
                step: self.state.step,
                reason: format!(
                    "a particle reached {:.0} m/s (limit {RUNAWAY_SPEED} m/s); the step is \
                     probably too large for the stiffness",
                    r.max_speed
                ),
            });
        }
        self.max_contacts = self.max_contacts.max(r.contacts);
        self.corrected_total += r.corrected as u64;
        let per_kg = r.kinetic_energy / self.model.total_mass();
        if per_kg < self.settle.kinetic_energy {
            self.calm_time += self.dt;
        } else {
            self.calm_time = 0.0;
        }
        self.last = r;
        r
    }

    /// Steps `n` times (stops early on a blow-up), calling `progress` after each.
    pub fn run(&mut self, n: u64, progress: impl FnMut(&Simulation) + Send) {
        self.run_while(n, false, progress);
    }

    /// Steps until settled or `max_steps`; returns whether it settled.
    pub fn run_until_settled(
        &mut self,
        max_steps: u64,
        progress: impl FnMut(&Simulation) + Send,
    ) -> bool {
        self.run_while(max_steps, true, progress);
        self.is_settled()
    }

    /// The step loop runs on a worker of the thread pool, so that the
    /// parallel loops of each step start without handing the work to
    /// another thread and waiting for it to wake.
    fn run_while(
        &mut self,
        max_steps: u64,
        until_settled: bool,
        mut progress: impl FnMut(&Simulation) + Send,
    ) {
        rayon::scope(|_| {
            for _ in 0..max_steps {
                self.step();
                progress(self);
                if self.blow_up.is_some() || (until_settled && self.is_settled()) {
                    break;
                }
            }
        });
    }

    pub fn is_settled(&self) -> bool {
        self.blow_up.is_none() && self.calm_time >= self.settle.duration
    }

    pub fn last_step(&self) -> &StepReport {
        &self.last
    }

    /// Particles inside a closed object, or behind the face they last touched
    /// of an open one by more than the thickness (within 5 thicknesses of it,
    /// over the face).
    pub fn penetrations(&self) -> usize {
        count_penetrations(&self.model, &self.state)
    }

    /// Largest and mean relative stretch of the cloth's edges, |l / l₀ − 1|.
    pub fn strain(&self) -> (f64, f64) {
        let edges = &self.model.edges;
        let p = &self.state.positions;
        let strain = |i: usize| {
            let ([a, b], rest) = edges[i];
            ((p[a as usize] - p[b as usize]).length() / rest - 1.0).abs()
        };
        let max = (0..edges.len()).map(strain).fold(0.0, f64::max);
        let mean = deterministic_sum(edges.len(), strain) / edges.len().max(1) as f64;
        (max, mean)
    }

    pub fn report(&self) -> RunReport {
        let (max_strain, mean_strain) = self.strain();
        let stages = STAGES
            .iter()
            .zip(self.stage_seconds)
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        RunReport {
            steps: self.state.step,
            simulated_time_s: self.state.time,
            dt_s: self.dt,
            stable_dt_estimate_s: self.model.stable_step_estimate(),
            wall_s: self.wall_seconds,
            stages,
            particles: self.model.particle_count(),
            triangles: self.model.triangles.len(),
            faces: self.model.object_face_count(),
            objects: self
                .model
                .objects
                .iter()
                .map(|o| ObjectReport {
                    name: o.name.clone(),
                    faces: o.faces.len(),
                    closed: o.closed,
                    grid: o.grid.dims,
                    grid_entries: o.grid.entry_count(),
                })
                .collect(),
            penetrations: self.penetrations(),
            max_strain,
            mean_strain,
            settled: self.is_settled(),
            contacts: self.last.contacts,
            max_contacts: self.max_contacts,
            corrections: self.corrected_total,
            max_speed: self.last.max_speed,
            kinetic_energy_j: self.last.kinetic_energy,
            lowest_y_m: self
                .state
                .positions
                .iter()
                .map(|p| p.y)
                .fold(f64::INFINITY, f64::min),
            blow_up: self.blow_up.clone(),
        }
    }
}

pub fn count_penetrations(model: &Model, state: &State) -> usize {
    use rayon::prelude::*;
    let th = model.fabric.thickness;
    (0..model.particle_count())
        .into_par_iter()
        .filter(|&i| {
            let p = state.positions[i];
            if model.objects.iter().any(|o| o.contains(p)) {
                return true;
            }
            match state.last_contacts[i] {
                Some(c) if !model.objects[c.object as usize].closed => {
                    let face = &model.objects[c.object as usize].faces[c.face as usize];
                    let d = face.plane_distance(p) * c.side;
                    d < -th && d > -5.0 * th && face.contains_projection(p)
                }
                _ => false,
            }
        })
        .count()
}

/// Per object, what the report says of it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectReport {
    pub name: String,
    pub faces: usize,
    pub closed: bool,
    pub grid: [usize; 3],
    pub grid_entries: usize,
}

/// The end-of-run report (report.json). Keys are a promise to scripts: add,
/// never rename.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    pub steps: u64,
    pub simulated_time_s: f64,
    pub dt_s: f64,
    pub stable_dt_estimate_s: f64,
    pub wall_s: f64,
    /// Stage name → seconds, over the whole run.
    pub stages: BTreeMap<String, f64>,
    pub particles: usize,
    /// Cloth triangles.
    pub triangles: usize,
    /// Object faces, all objects.
    pub faces: usize,
    pub objects: Vec<ObjectReport>,
    pub penetrations: usize,
    pub max_strain: f64,
    pub mean_strain: f64,
    pub settled: bool,
    /// Particles in contact at the end.
    pub contacts: usize,
    pub max_contacts: usize,
    /// Position corrections over the run.
    pub corrections: u64,
    /// [m/s]
    pub max_speed: f64,
    pub kinetic_energy_j: f64,
    pub lowest_y_m: f64,
    pub blow_up: Option<BlowUp>,
}
