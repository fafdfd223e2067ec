//! The run loop: steps a model's state, accumulates stage timings, decides
//! when the cloth has settled, and makes the end-of-run report.

use crate::collision::query::{raycast_face, PackedFace};
use crate::model::Model;
use crate::solver::{self, Integrator, Scratch, StepReport, STAGES};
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
    pub stage_seconds: [f64; 5],
    pub wall_seconds: f64,
    pub calm_time: f64,
    pub max_contacts: usize,
    pub corrected_total: u64,
    pub solve: SolveTotals,
    pub substeps: u64,
    pub last: StepReport,
    pub cloth: ClothTotals,
}

/// Cloth–cloth contacts over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct ClothTotals {
    /// Sum over steps of the step's cloth–cloth contacts.
    pub contacts: u64,
    /// Most in one step.
    pub max_contacts: usize,
    /// Particles held at their start by the fail-safe, all steps.
    pub held: u64,
}

/// The implicit solver's linear solves over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct SolveTotals {
    pub iterations: u64,
    pub max_iterations: u32,
    /// Largest final relative residual of a step.
    pub max_residual: f64,
    /// Steps that stopped at the iteration cap.
    pub capped_steps: u64,
}

/// A model with its state, stepped by the chosen integrator.
pub struct Simulation {
    pub model: Model,
    pub state: State,
    /// Step [s].
    pub dt: f64,
    pub integrator: Integrator,
    pub settle: SettleCriterion,
    scratch: Scratch,
    stage_seconds: [f64; 5],
    wall_seconds: f64,
    calm_time: f64,
    max_contacts: usize,
    corrected_total: u64,
    solve: SolveTotals,
    /// Implicit steps split in halves (each split counts once).
    substeps: u64,
    last: StepReport,
    cloth: ClothTotals,
    pub blow_up: Option<BlowUp>,
}

/// Largest change of an edge's strain in one implicit step before the step
/// is split.
pub const MAX_STRAIN_CHANGE: f64 = 0.5;

/// How many times an implicit step may be halved ([`Simulation::step`]).
pub const MAX_SPLITS: u32 = 5;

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
            integrator: Integrator::Leapfrog,
            settle: SettleCriterion::default(),
            scratch: Scratch::default(),
            stage_seconds: [0.0; 5],
            wall_seconds: 0.0,
            calm_time: 0.0,
            max_contacts: 0,
            corrected_total: 0,
            solve: SolveTotals::default(),
            substeps: 0,
            last: StepReport::default(),
            cloth: ClothTotals::default(),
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
            solve: self.solve,
            substeps: self.substeps,
            last: self.last,
            cloth: self.cloth,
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
        if s.seams_closed_at.len() != self.model.seams.len() {
            return Err(format!(
                "the checkpoint holds {} seams, the scene has {}: it belongs to another scene",
                s.seams_closed_at.len(),
                self.model.seams.len()
            ));
        }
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
        if s.touching
            .iter()
            .any(|t| t.ids.iter().any(|&i| i as usize >= n))
        {
            return Err("the checkpoint names particles the scene does not have".into());
        }
        self.state = c.state;
        if self.state.bands_closed_at.len() != self.model.seams.len() {
            // A checkpoint from before the seam bands: every band closed.
            self.state.bands_closed_at = vec![Some(self.state.time); self.model.seams.len()];
        }
        self.dt = c.dt;
        self.stage_seconds = c.stage_seconds;
        self.wall_seconds = c.wall_seconds;
        self.calm_time = c.calm_time;
        self.max_contacts = c.max_contacts;
        self.corrected_total = c.corrected_total;
        self.solve = c.solve;
        self.substeps = c.substeps;
        self.last = c.last;
        self.cloth = c.cloth;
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
        if let Integrator::Implicit(settings) = self.integrator {
            return format!(
                "the implicit solver's step {:.3e} s diverged (CG tolerance {}, at most {} \
                 iterations): use a smaller dt or more iterations; look at the worst particles \
                 (a piece placed inside an object, pinned neighbours)",
                self.dt, settings.tolerance, settings.max_iterations
            );
        }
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
        let r = match self.integrator {
            Integrator::Leapfrog => solver::step(
                &self.model,
                &mut self.state,
                &mut self.scratch,
                self.dt,
                &self.integrator,
            ),
            Integrator::Implicit(_) => {
                let before = self.state.clone();
                let r = self.advance(self.dt, 0, &before);
                let (step, time) = (before.step, before.time);
                if !r.finite || r.max_speed > RUNAWAY_SPEED {
                    // Substeps may have gone bad before the last one noticed:
                    // the last good state is the one before the whole step.
                    // (Its velocities are kept for the blow-up report's
                    // worst particles; below they are zeroed.)
                    // (Into the same buffers: views of them stay valid.)
                    let velocities = std::mem::take(&mut self.state.velocities);
                    self.state.clone_from(&before);
                    self.state.positions_prev.clone_from(&before.positions);
                    self.state.velocities = velocities;
                }
                // Substeps count as one step of dt.
                self.state.step = step + 1;
                self.state.time = time + self.dt;
                r
            }
        };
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
        self.close_seams();
        self.max_contacts = self.max_contacts.max(r.contacts);
        self.corrected_total += r.corrected as u64;
        self.cloth.contacts += r.cloth_contacts as u64;
        self.cloth.max_contacts = self.cloth.max_contacts.max(r.cloth_contacts);
        self.cloth.held += r.cloth_held as u64;
        if let Integrator::Implicit(settings) = self.integrator {
            let t = &mut self.solve;
            t.iterations += r.iterations as u64;
            t.max_iterations = t.max_iterations.max(r.iterations);
            t.max_residual = t.max_residual.max(r.residual);
            t.capped_steps += (r.iterations >= settings.max_iterations) as u64;
        }
        let per_kg = r.kinetic_energy / self.model.total_mass();
        let sewing = self
            .model
            .seams
            .sewing(self.state.time, &self.state.seams_closed_at);
        if per_kg < self.settle.kinetic_energy && !sewing {
            self.calm_time += self.dt;
        } else {
            self.calm_time = 0.0;
        }
        self.last = r;
        r
    }

    /// One implicit step of `dt` [s], split in two halves (recursively, at
    /// most [`MAX_SPLITS`] times) when it changes an edge's length by more
    /// than [`MAX_STRAIN_CHANGE`] of its rest length or stops being finite:
    /// one Newton step is trusted only while the deformation it makes is
    /// small, where its linearisation holds (a collision correction that
    /// holds a particle back while its neighbours move on is where it fails:
    /// sewing around an armpit, measured).
    /// `start` is the state the step starts from (the caller's copy).
    fn advance(&mut self, dt: f64, depth: u32, start: &State) -> StepReport {
        let r = solver::step(
            &self.model,
            &mut self.state,
            &mut self.scratch,
            dt,
            &self.integrator,
        );
        if depth >= MAX_SPLITS {
            return r;
        }
        let (x, x0) = (&self.state.positions, &self.state.positions_prev);
        let far = r.finite
            && self.model.edges.iter().any(|&([a, b], rest)| {
                let (a, b) = (a as usize, b as usize);
                let change = (x[a] - x[b]).length() - (x0[a] - x0[b]).length();
                change.abs() > MAX_STRAIN_CHANGE * rest
            });
        if r.finite && !far {
            return r;
        }
        let spent = r.stages;
        // The whole step, kept in case the halves do worse.
        let whole = (r.finite && r.max_speed <= RUNAWAY_SPEED).then(|| (r, self.state.clone()));
        self.state.clone_from(start);
        self.substeps += 1;
        let first = self.advance(0.5 * dt, depth + 1, start);
        let second = first.finite.then(|| {
            let middle = self.state.clone();
            self.advance(0.5 * dt, depth + 1, &middle)
        });
        let last = second.unwrap_or(first);
        if !last.finite || last.max_speed > RUNAWAY_SPEED {
            if let Some((mut kept, state)) = whole {
                // Halving made it worse (a stiff spring on a light particle:
                // the shorter steps damp less; measured 32 m/s whole, 10⁸ m/s
                // in sixteenths): the whole step stands.
                self.state = state;
                for (k, total) in kept.stages.iter_mut().enumerate() {
                    *total += first.stages[k] + second.map_or(0.0, |r| r.stages[k]);
                }
                return kept;
            }
        }
        let Some(mut r) = second else {
            return first;
        };
        for (k, total) in r.stages.iter_mut().enumerate() {
            *total += first.stages[k] + spent[k];
        }
        r.iterations += first.iterations;
        r.residual = r.residual.max(first.residual);
        r.corrected += first.corrected;
        r.cloth_contacts = r.cloth_contacts.max(first.cloth_contacts);
        r.cloth_held += first.cloth_held;
        r
    }

    /// Joins the open seams whose pairs are all within the joining gap, and
    /// closes the band of each seam within the closing gap whose two sides
    /// no longer intersect.
    fn close_seams(&mut self) {
        let seams = &self.model.seams;
        let x = &self.state.positions;
        for (s, closed_at) in self.state.seams_closed_at.iter_mut().enumerate() {
            if closed_at.is_none() && seams.gap(s, x) <= seams.sewing.join_gap {
                *closed_at = Some(self.state.time);
            }
        }
        if let Some(cloth) = self
            .model
            .self_collision
            .as_ref()
            .filter(|c| c.settings.seam_bands)
        {
            for (s, band) in self.state.bands_closed_at.iter_mut().enumerate() {
                if band.is_none()
                    && seams.gap(s, x) <= seams.sewing.close_gap
                    && !cloth.band_tangled(&self.model, s, x)
                {
                    *band = Some(self.state.time);
                }
            }
        }
    }

    /// Per seam: name, lengths, current gap, closed or not, and for one
    /// still open, the cloth between its pairs ([`Simulation::blocked_pairs`]).
    pub fn seam_reports(&self) -> Vec<SeamReport> {
        let seams = &self.model.seams;
        (0..seams.len())
            .map(|s| {
                let gap = seams.gap(s, &self.state.positions);
                let (blocked_pairs, blocked_by) = self.blocked_pairs(s);
                SeamReport {
                    name: seams.names[s].clone(),
                    length_m: seams.lengths[s][0],
                    other_length_m: seams.lengths[s][1],
                    pairs: (seams.starts[s + 1] - seams.starts[s]) as usize,
                    gap_m: gap,
                    closed: gap <= seams.sewing.close_gap,
                    joined_at_s: self.state.seams_closed_at[s],
                    band_closed_at_s: self.state.bands_closed_at.get(s).copied().flatten(),
                    blocked_pairs,
                    blocked_by,
                }
            })
            .collect()
    }

    /// The pairs of seam `s` farther apart than the closing gap whose
    /// straight line between the two particles passes through cloth (a
    /// triangle of neither particle), and the pieces of that cloth, in
    /// piece order. Such a seam is jammed: a fold of a piece, or another
    /// piece, lies between its edges, and the seam's pull presses it
    /// together instead of closing (measured on the 1 cm GarmentCode shirt:
    /// a sleeve's edge that came at its partner from the far side of the
    /// partner's piece, docs/benchmarks.md). A brute-force test of each such
    /// pair against every triangle's box, then the triangle: end of run only.
    pub fn blocked_pairs(&self, s: usize) -> (usize, Vec<String>) {
        let (model, x) = (&self.model, &self.state.positions);
        let seams = &model.seams;
        let close = seams.sewing.close_gap;
        let mut blocked = 0;
        let mut pieces = vec![false; model.pieces.len()];
        for &[a, b] in &seams.pairs[seams.starts[s] as usize..seams.starts[s + 1] as usize] {
            let (pa, pb) = (x[a as usize], x[b as usize]);
            if (pa - pb).length() <= close {
                continue;
            }
            let (lo, hi) = (pa.min(pb), pa.max(pb));
            let crosses = |tri: &[u32; 3]| {
                if tri.contains(&a) || tri.contains(&b) {
                    return false;
                }
                let [p, q, r] = tri.map(|i| x[i as usize]);
                if p.max(q).max(r).cmplt(lo).any() || p.min(q).min(r).cmpgt(hi).any() {
                    return false;
                }
                let face = PackedFace::new(p, q, r);
                raycast_face(&face, pa, pb - pa).is_some_and(|(u, _)| u < 1.0)
            };
            let mut hit = false;
            for (on, piece) in pieces.iter_mut().zip(&model.pieces) {
                if model.triangles[piece.triangles.clone()].iter().any(crosses) {
                    (*on, hit) = (true, true);
                }
            }
            blocked += hit as usize;
        }
        let names = (model.pieces.iter().zip(pieces))
            .filter(|(_, on)| *on)
            .map(|(c, _)| c.name.clone())
            .collect();
        (blocked, names)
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

    /// Kinetic plus potential (gravity, stretch, shear, bending) energy [J].
    pub fn total_energy(&self) -> f64 {
        let kinetic = deterministic_sum(self.model.particle_count(), |i| {
            0.5 * self.model.mass[i] * self.state.velocities[i].length_squared()
        });
        kinetic
            + self
                .model
                .potential_energy(&self.state.positions, &self.state.seams_closed_at)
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
            fallen_particles: self.fallen_particles(),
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
            solver: self.integrator.name(),
            seams: self.seam_reports(),
            linear_solve: match self.integrator {
                Integrator::Leapfrog => None,
                Integrator::Implicit(settings) => Some(LinearSolveReport {
                    tolerance: settings.tolerance,
                    max_iterations_setting: settings.max_iterations,
                    iterations: self.solve.iterations,
                    mean_iterations: self.solve.iterations as f64 / self.state.step.max(1) as f64,
                    max_iterations: self.solve.max_iterations,
                    max_residual: self.solve.max_residual,
                    capped_steps: self.solve.capped_steps,
                    split_steps: self.substeps,
                    last_iterations: self.last.iterations,
                    last_residual: self.last.residual,
                }),
            },
            blow_up: self.blow_up.clone(),
            self_intersections: self.self_intersections(),
            self_collision: self
                .model
                .self_collision
                .as_ref()
                .map(|c| SelfCollisionReport {
                    thickness_m: c.thickness,
                    friction: c.settings.friction,
                    contacts_last_step: self.last.cloth_contacts,
                    contacts_max_step: self.cloth.max_contacts,
                    contacts_mean_step: self.cloth.contacts as f64 / self.state.step.max(1) as f64,
                    held_particles: self.cloth.held,
                    untangle: self.model.untangle,
                }),
            fit: crate::fit::fit_report(&self.model, &self.state),
        }
    }

    /// Particles lower than every object's lowest point along gravity (see
    /// [`RunReport::fallen_particles`]).
    pub fn fallen_particles(&self) -> usize {
        let down = self.model.gravity.normalize_or_zero();
        if down == glam::DVec3::ZERO || self.model.objects.is_empty() {
            return 0;
        }
        // A box's lowest point along `down`: its centre's, plus the half
        // size along each axis that `down` has a part on.
        let lowest = (self.model.objects.iter())
            .map(|o| down.dot(o.bounds.center()) + down.abs().dot(0.5 * o.bounds.size()))
            .fold(f64::NEG_INFINITY, f64::max);
        (self.state.positions.iter())
            .filter(|&&x| down.dot(x) > lowest)
            .count()
    }

    /// Intersecting cloth triangle pairs now (exact test; see
    /// [`crate::cloth::count_self_intersections`]).
    pub fn self_intersections(&self) -> usize {
        crate::cloth::count_self_intersections(&self.model, &self.state.positions)
    }
}

pub fn count_penetrations(model: &Model, state: &State) -> usize {
    use rayon::prelude::*;
    let th = model.fabric.thickness;
    (0..model.particle_count())
        .into_par_iter()
        .filter(|&i| {
            let p = state.positions[i];
            if model.inside_an_object(p) {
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
    /// Particles lower at the end than every object's lowest point (its
    /// bounding box's, along gravity): cloth that slid off the objects or
    /// missed them. 0 without objects or gravity.
    pub fallen_particles: usize,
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
    /// "leapfrog" or "implicit".
    pub solver: &'static str,
    /// Per seam (empty without seams).
    pub seams: Vec<SeamReport>,
    /// The implicit solver's CG solves; absent for leapfrog.
    pub linear_solve: Option<LinearSolveReport>,
    /// Pairs of cloth triangles that intersect at the end (exact test),
    /// whether self-collision was on or not.
    pub self_intersections: usize,
    /// Cloth against cloth; absent when switched off.
    pub self_collision: Option<SelfCollisionReport>,
    /// Strain per face and contact with the objects, per piece and per face
    /// ([`crate::fit`]).
    pub fit: crate::fit::FitReport,
}

/// Cloth against cloth over a run (report.json `self_collision`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SelfCollisionReport {
    /// Distance kept between layers [m].
    pub thickness_m: f64,
    /// Coulomb coefficient between layers.
    pub friction: f64,
    /// Cloth–cloth contacts (pairs pushed apart) in the last step.
    pub contacts_last_step: usize,
    pub contacts_max_step: usize,
    pub contacts_mean_step: f64,
    /// Particles held at their start by the crossing fail-safe, all steps.
    pub held_particles: u64,
    /// The untangling of the initial placement by layer order.
    pub untangle: crate::cloth::UntangleReport,
}

/// One seam at the end of a run (report.json `seams`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeamReport {
    pub name: String,
    /// Rest length of its first edge [m].
    pub length_m: f64,
    /// Rest length of its second edge [m] (differs by the ease).
    pub other_length_m: f64,
    pub pairs: usize,
    /// Largest distance between paired particles [m].
    pub gap_m: f64,
    /// The gap is within the closing gap.
    pub closed: bool,
    /// When the seam first closed and was joined [s], if it did.
    pub joined_at_s: Option<f64>,
    /// With seam bands ([`crate::SelfCollision::seam_bands`]): when its
    /// band closed [s] — the gap within the closing gap and the two sides
    /// of the seam no longer through each other; None while they may still
    /// pass, and without seam bands.
    pub band_closed_at_s: Option<f64>,
    /// Pairs farther apart than the closing gap with cloth on the straight
    /// line between them, and the pieces that cloth belongs to
    /// ([`Simulation::blocked_pairs`]): 0 and empty for a closed seam.
    pub blocked_pairs: usize,
    pub blocked_by: Vec<String>,
}

/// The implicit solver's linear solves over a run (report.json `linear_solve`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinearSolveReport {
    pub tolerance: f64,
    pub max_iterations_setting: u32,
    /// CG iterations, all steps.
    pub iterations: u64,
    pub mean_iterations: f64,
    pub max_iterations: u32,
    pub max_residual: f64,
    /// Steps whose solve stopped at the cap before the tolerance.
    pub capped_steps: u64,
    /// Times a step was split in halves (it moved a particle too far).
    pub split_steps: u64,
    pub last_iterations: u32,
    pub last_residual: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::sewn_rectangles;
    use crate::{Fabric, ModelBuilder, Placement};
    use glam::{DQuat, DVec3};

    /// Two 0.1 × 0.15 m panels sewn along an edge, 0.1 m apart, and with
    /// `wall` a third panel standing across the gap between the edges.
    fn open_seam(wall: bool) -> Simulation {
        let mut a = sewn_rectangles(&[
            ("left", 0.1, 0.15),
            ("right", 0.1, 0.15),
            ("wall", 0.3, 0.25),
        ]);
        a.pieces[1].placement = Placement {
            position: DVec3::new(0.2, 0.0, 0.0),
            ..Placement::default()
        };
        // Upright in the plane x = 0.15 (or beside the panels, x = 0.5).
        a.pieces[2].placement = Placement {
            position: DVec3::new(if wall { 0.15 } else { 0.5 }, -0.05, 0.15),
            rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
        };
        let mut builder = ModelBuilder::new(Fabric::default());
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        Simulation::new(builder.build().unwrap(), 0.01)
    }

    #[test]
    fn an_open_seam_names_the_cloth_between_its_edges() {
        let sim = open_seam(true);
        let r = &sim.seam_reports()[0];
        assert!(!r.closed && r.gap_m > 0.09, "{r:?}");
        assert_eq!(r.blocked_pairs, r.pairs, "{r:?}");
        assert_eq!(r.blocked_by, ["wall"]);
    }

    #[test]
    fn an_open_seam_with_nothing_between_its_edges_is_not_blocked() {
        let sim = open_seam(false);
        let r = &sim.seam_reports()[0];
        assert!(!r.closed && r.gap_m > 0.09, "{r:?}");
        assert_eq!(r.blocked_pairs, 0, "{r:?}");
        assert!(r.blocked_by.is_empty());
    }
}
