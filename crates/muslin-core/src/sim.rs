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
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BlowUp {
    pub step: u64,
    pub reason: String,
    /// The particles moving fastest when it was detected (index, speed
    /// [m/s], position [m]), worst first.
    pub worst_particles: Vec<(usize, f64, [f64; 3])>,
}

/// Everything a run needs to continue exactly where it stopped: the state
/// and the run's counters. Resuming from it gives the same bits as never
/// stopping (tested).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Checkpoint {
    pub state: State,
    pub dt: f64,
    pub stage_seconds: [f64; 4],
    pub wall_seconds: f64,
    pub calm_time: f64,
    pub max_contacts: usize,
    pub corrected_total: u64,
    pub last: StepReport,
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

    /// The run so far, to continue later with [`Simulation::restore`].
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            state: self.state.clone(),
            dt: self.dt,
            stage_seconds: self.stage_seconds,
            wall_seconds: self.wall_seconds,
            calm_time: self.calm_time,
            max_contacts: self.max_contacts,
            corrected_total: self.corrected_total,
            last: self.last,
        }
    }

    /// Continues from a checkpoint of a run of the same model; fails when the
    /// checkpoint's particle count is not the model's.
    pub fn restore(&mut self, c: Checkpoint) -> Result<(), String> {
        let n = self.model.particle_count();
        let s = &c.state;
        let lengths = [
            s.positions.len(),
            s.positions_prev.len(),
            s.velocities.len(),
            s.contacts.len(),
            s.last_contacts.len(),
            s.contact_forces.len(),
        ];
        if lengths.iter().any(|&l| l != n) {
            return Err(format!(
                "the checkpoint holds {} particles, the scene has {n}: it belongs to another scene",
                s.positions.len()
            ));
        }
        let faces = |o: u32| self.model.objects.get(o as usize).map(|o| o.faces.len());
        let valid = |c: &Option<crate::collision::Contact>| match c {
            None => true,
            Some(c) => faces(c.object).is_some_and(|f| (c.face as usize) < f),
        };
        if !s.contacts.iter().chain(&s.last_contacts).all(valid) {
            return Err("the checkpoint names object faces the scene does not have".into());
        }
        self.state = c.state;
        self.dt = c.dt;
        self.stage_seconds = c.stage_seconds;
        self.wall_seconds = c.wall_seconds;
        self.calm_time = c.calm_time;
        self.max_contacts = c.max_contacts;
        self.corrected_total = c.corrected_total;
        self.last = c.last;
        self.blow_up = None;
        Ok(())
    }

    /// The fastest particles (index, speed, position), at most `count`.
    fn worst_particles(&self, count: usize) -> Vec<(usize, f64, [f64; 3])> {
        let mut speeds: Vec<(usize, f64)> = self
            .state
            .velocities
            .iter()
            .map(|v| {
                if v.is_finite() {
                    v.length()
                } else {
                    f64::INFINITY
                }
            })
            .enumerate()
            .collect();
        speeds.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        speeds
            .into_iter()
            .take(count)
            .map(|(i, v)| (i, v, self.state.positions[i].to_array()))
            .collect()
    }

    /// Why a run probably blew up, in words a user can act on.
    fn likely_cause(&self) -> String {
        let estimate = self.model.stable_step_estimate();
        if self.dt > estimate {
            format!(
                "the step {:.3e} s is above the stable estimate {estimate:.3e} s for this \
                 fabric's stiffness and particle mass: use a smaller dt or a softer fabric",
                self.dt
            )
        } else {
            format!(
                "the step {:.3e} s is within the stable estimate {estimate:.3e} s; look at the \
                 worst particles (pinned neighbours, a piece placed inside an object)",
                self.dt
            )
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
            // The solver undid the step; the state is the last good one.
            self.blow_up = Some(BlowUp {
                step: self.state.step + 1,
                reason: format!(
                    "a force or position became NaN or infinite; {}",
                    self.likely_cause()
                ),
                worst_particles: self.worst_particles(5),
            });
        } else if r.max_speed > RUNAWAY_SPEED {
            let worst = self.worst_particles(5);
            // Undo the step: the positions it started from are the last good state.
            self.state.positions.clone_from(&self.state.positions_prev);
            self.state.velocities.fill(glam::DVec3::ZERO);
            self.blow_up = Some(BlowUp {
                step: self.state.step,
                reason: format!(
                    "a particle reached {:.0} m/s (limit {RUNAWAY_SPEED} m/s); {}",
                    r.max_speed,
                    self.likely_cause()
                ),
                worst_particles: worst,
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

    fn run_while(
        &mut self,
        max_steps: u64,
        until_settled: bool,
        mut progress: impl FnMut(&Simulation) + Send,
    ) {
        self.run_control(max_steps, until_settled, |s| {
            progress(s);
            true
        });
    }

    /// Steps at most `max_steps` times, until settled if asked, stopping
    /// early on a blow-up or when `control` (called after each step)
    /// returns false. The loop runs on a worker of the thread pool, so that
    /// the parallel loops of each step start without handing the work to
    /// another thread and waiting for it to wake.
    pub fn run_control(
        &mut self,
        max_steps: u64,
        until_settled: bool,
        mut control: impl FnMut(&Simulation) -> bool + Send,
    ) {
        rayon::scope(|_| {
            for _ in 0..max_steps {
                self.step();
                let go_on = control(self);
                if !go_on || self.blow_up.is_some() || (until_settled && self.is_settled()) {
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
            state_hash: format!("{:016x}", self.state.hash()),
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
    /// FNV-1a of the final positions' and velocities' bits (hex): equal
    /// hashes, equal results (e.g. a resumed run and its uninterrupted twin).
    pub state_hash: String,
    pub blow_up: Option<BlowUp>,
}
