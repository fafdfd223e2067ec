//! The paper's time step (method.md): leapfrog integration, then the two
//! collision stages — finding the particles that hit an object this step,
//! and correcting their positions and velocities — with sliding and friction
//! for the particles that rest on a face.
//!
//! Stages, each timed in [`StepReport::stages`]:
//! 1. forces: `F(r(n), v(n))`, see [`crate::forces`];
//! 2. integration: contacts first — a particle pressed on face q has the
//!    force replaced by its projection on q's plane, less friction — then
//!    `v(n+1) = v(n) + h M⁻¹ F`, `r(n+1) = r(n) + h v(n+1)`;
//! 3. collision detection: sliding particles still over q are kept on q's
//!    plane at the thickness and tested against q's neighbours only; every
//!    other particle in an object's box tests its trajectory against the
//!    faces of the grid cells it crosses;
//! 4. correction: a hit particle moves to the face normal through the hit
//!    point, at the thickness on the side it came from; its velocity is
//!    recomputed from the corrected position and loses its inward part.

use crate::cloth::{self, ClothScratch};
use crate::collision::query::FaceHit;
use crate::collision::{Contact, ObjectHit};
use crate::fabric::Friction;
use crate::forces::{
    compute_forces, job_len, job_len_at_least, seam_targets, ForceScratch, Surroundings,
};
use crate::implicit::{self, friction_velocity, ImplicitScratch, ImplicitSettings};
use crate::model::Model;
use crate::state::{deterministic_sum, State};
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Stage names, in pipeline order, as they appear in reports.
pub const STAGES: [&str; 5] = [
    "forces",
    "integration",
    "collision_detection",
    "correction",
    "self_collision",
];

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    /// Particles resting or sliding on a face after the step.
    pub contacts: usize,
    /// Particles whose position was corrected this step.
    pub corrected: usize,
    /// Largest particle speed after the step [m/s].
    pub max_speed: f64,
    /// Kinetic energy after the step [J].
    pub kinetic_energy: f64,
    /// Seconds spent in each of [`STAGES`].
    pub stages: [f64; 5],
    /// Implicit solver: CG iterations of the step's linear solve (0 for
    /// leapfrog).
    pub iterations: u32,
    /// Implicit solver: the solve's final relative residual.
    pub residual: f64,
    /// False when a force or position stopped being finite: the step was
    /// undone (positions are those before it, velocities zero).
    pub finite: bool,
    /// Cloth–cloth contacts (vertex–triangle and edge–edge pairs pushed
    /// apart) this step; 0 when self-collision is off.
    pub cloth_contacts: usize,
    /// Particles the self-collision fail-safe held at their start.
    pub cloth_held: usize,
}

/// Workspace of the solver: holds no state, can be freed at any time.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    forces: Vec<DVec3>,
    force_scratch: ForceScratch,
    implicit: ImplicitScratch,
    hits: Vec<Option<ObjectHit>>,
    /// Per particle, a lower bound of its distance to every object face
    /// beyond the thickness [m], shrunk by each step's travel; the search is
    /// skipped while it exceeds the travel. A cache: any value ≤ the truth
    /// (0 included) gives the same result. It holds for the position in
    /// `safe_at` only: a particle found anywhere else at a step's start
    /// (corrected, pushed by the cloth stage, the state rolled back when an
    /// implicit step is split, set from Python) is searched.
    safe: Vec<f64>,
    safe_at: Vec<DVec3>,
    cloth: ClothScratch,
    /// Per particle, in contact with an object at the step's start (for
    /// self-collision).
    resting: Vec<bool>,
    /// Per seam pair, where it meets when routed around an object.
    seam_targets: Vec<Option<DVec3>>,
}

/// How many times a corrected trajectory is tested again (a particle pushed
/// out of one face into a neighbour, in a concave corner).
const MAX_CORRECTIONS: usize = 3;

/// How velocities and positions are advanced, chosen per scene; the forces
/// before and the collision stages after are the same for both.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Integrator {
    /// The paper's explicit leapfrog (method.md): the default.
    #[default]
    Leapfrog,
    /// Backward Euler with a Newton step and PCG ([`crate::implicit`]), for
    /// large steps with stiff fabrics.
    Implicit(ImplicitSettings),
}

impl Integrator {
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Leapfrog => "leapfrog",
            Integrator::Implicit(_) => "implicit",
        }
    }
}

/// Advances `state` by one step of `dt` [s].
pub fn step(
    model: &Model,
    state: &mut State,
    scratch: &mut Scratch,
    dt: f64,
    integrator: &Integrator,
) -> StepReport {
    let n = model.particle_count();
    let mut report = StepReport {
        finite: true,
        ..Default::default()
    };
    scratch.forces.resize(n, DVec3::ZERO);
    scratch.hits.resize(n, None);

    if model.self_collision.is_some() {
        scratch.resting.clear();
        scratch
            .resting
            .extend(state.contacts.iter().map(Option::is_some));
    }
    let t0 = Instant::now();
    // Garment assembly sews first (weightless, damped), then drapes.
    seam_targets(
        model,
        &state.positions,
        state.time,
        &state.seams_closed_at,
        &mut scratch.seam_targets,
    );
    let around =
        Surroundings::at(model, state.time, &state.seams_closed_at).routed(&scratch.seam_targets);
    compute_forces(
        model,
        &state.positions,
        &state.velocities,
        around,
        &state.seams_closed_at,
        &mut scratch.force_scratch,
        &mut scratch.forces,
    );
    let t1 = Instant::now();
    report.stages[0] = (t1 - t0).as_secs_f64();

    let all_finite = match integrator {
        Integrator::Leapfrog => leapfrog(model, state, &scratch.forces, around.friction, dt),
        Integrator::Implicit(settings) => {
            let solve = implicit::integrate(
                model,
                state,
                &scratch.forces,
                &mut scratch.implicit,
                settings,
                around,
                dt,
            );
            report.iterations = solve.iterations;
            report.residual = solve.residual;
            solve.finite
        }
    };
    let t2 = Instant::now();
    report.stages[1] = (t2 - t1).as_secs_f64();
    if !all_finite {
        state.positions.copy_from_slice(&state.positions_prev);
        state.velocities.fill(DVec3::ZERO);
        report.finite = false;
        return report;
    }
    collide(model, state, scratch, dt, &mut report, t2);
    // Cloth against cloth, on the positions the object stages left: pairs
    // pushed apart (a particle resting on the body at the step's start
    // stays, so a layer that fell through it onto the body goes back on
    // top), then the crossing fail-safe.
    if let Some(cloth) = &model.self_collision {
        let t = Instant::now();
        let thickness = model.fabric.thickness;
        let (x0, contacts) = (&state.positions_prev, &state.contacts);
        scratch.cloth.open_bands.clear();
        if cloth.settings.seam_bands {
            scratch
                .cloth
                .open_bands
                .extend(state.bands_closed_at.iter().map(Option::is_none));
        }
        let mut r = cloth::push(
            model,
            x0,
            &mut state.positions,
            &mut state.velocities,
            &scratch.resting,
            dt,
            &mut scratch.cloth,
            |i, x| {
                let mut x = match detect_all(model, x0[i], x, thickness, contacts[i]).0 {
                    Some(hit) => corrected_position(model, &hit, x),
                    None => x,
                };
                if model.inside_an_object(x) {
                    return None; // undo the push
                }
                // Out of every face's thickness shell: the detection misses a
                // trajectory that starts inside one (seen: a pushed flap on a
                // box side went through it the next step).
                for o in &model.objects {
                    if let Some(q) = o.closest_within(x, thickness) {
                        let d = x - q;
                        let len = d.length();
                        if len > 0.0 && len < thickness {
                            x = q + d * (thickness / len);
                        }
                    }
                }
                Some(x)
            },
        );
        cloth::fail_safe(
            model,
            cloth,
            x0,
            &mut state.positions,
            &mut state.velocities,
            &mut scratch.cloth,
            &mut r,
        );
        let mut sewing = vec![false; model.particle_count()];
        for (k, pair) in model.seams.pairs.iter().enumerate() {
            if state.seams_closed_at[model.seams.seam_of[k] as usize].is_none() {
                for &i in pair {
                    sewing[i as usize] = true;
                }
            }
        }
        cloth::record_touching(
            model,
            cloth,
            &state.positions,
            &scratch.cloth,
            &sewing,
            &mut state.touching,
        );
        report.cloth_contacts = r.contacts;
        report.cloth_held = r.held;
        report.stages[4] = t.elapsed().as_secs_f64();
    }
    finish(model, state, &mut report, dt);
    report
}

/// The leapfrog update, with sliding and friction for contacts; returns
/// whether every force and position stayed finite.
fn leapfrog(
    model: &Model,
    state: &mut State,
    forces: &[DVec3],
    friction: Friction,
    dt: f64,
) -> bool {
    let n = model.particle_count();
    state
        .positions
        .par_iter_mut()
        .zip(state.positions_prev.par_iter_mut())
        .zip(state.velocities.par_iter_mut())
        .zip(state.contacts.par_iter_mut())
        .zip(state.contact_forces.par_iter_mut())
        .enumerate()
        .with_min_len(job_len(n))
        .map(|(i, ((((x, x_prev), v), contact), normal_force))| {
            *x_prev = *x;
            let w = model.inverse_mass[i];
            *normal_force = 0.0;
            if w == 0.0 {
                *v = DVec3::ZERO;
                return true;
            }
            let f = forces[i];
            let mut v_new = *v + f * (dt * w);
            if let Some(c) = *contact {
                let normal =
                    model.objects[c.object as usize].faces[c.face as usize].normal * c.side;
                let f_n = f.dot(normal);
                if f_n < 0.0 {
                    // Sliding (method.md): the force is replaced by its
                    // projection on the face's plane, less friction; the
                    // particle keeps no velocity into the face.
                    let pressing = -f_n;
                    *normal_force = pressing;
                    let f_t = f - normal * f_n;
                    let v_n = v.dot(normal).max(0.0);
                    let v_t = *v - normal * v.dot(normal);
                    let trial = v_t + f_t * (dt * w);
                    v_new = normal * v_n + friction_velocity(friction, v_t, trial, pressing, dt, w);
                } else {
                    *contact = None; // pulled off the face
                }
            }
            *v = v_new;
            *x += v_new * dt;
            x.is_finite() && f.is_finite()
        })
        .reduce(|| true, |a, b| a && b)
}

/// The paper's two collision stages on the step just integrated, and the
/// step's statistics.
fn collide(
    model: &Model,
    state: &mut State,
    scratch: &mut Scratch,
    dt: f64,
    report: &mut StepReport,
    t2: Instant,
) {
    let n = model.particle_count();
    let thickness = model.fabric.thickness;
    // Detection: the hits of this step's trajectories.
    let hits = &mut scratch.hits;
    scratch.safe.resize(n, 0.0);
    scratch.safe_at.resize(n, DVec3::NAN);
    hits.par_iter_mut()
        .zip(state.positions.par_iter_mut())
        .zip(state.contacts.par_iter())
        .zip(scratch.safe.par_iter_mut())
        .zip(scratch.safe_at.par_iter_mut())
        .enumerate()
        .with_min_len(job_len_at_least(n, COLLISION_MIN_JOB))
        .for_each(|(i, ((((hit, x), contact), safe), safe_at))| {
            *hit = None;
            if model.inverse_mass[i] == 0.0 {
                return;
            }
            let p0 = state.positions_prev[i];
            if *safe_at != p0 {
                *safe = 0.0;
            }
            if contact.is_none() {
                // Known to be farther than `safe` + thickness from every face
                // at the step's start: a shorter move cannot reach one.
                let travel = (*x - p0).length();
                if *safe > travel {
                    *safe -= travel;
                    *safe_at = *x;
                    return;
                }
            }
            if let Some(c) = *contact {
                // Still over face q? Keep it on q's plane at the thickness.
                let face = &model.objects[c.object as usize].faces[c.face as usize];
                let d = face.plane_distance(*x) * c.side;
                let on_plane = *x - face.normal * (d * c.side);
                if d <= thickness * (1.0 + 1e-9) && face.contains_projection(on_plane) {
                    *x = on_plane + face.normal * (c.side * thickness);
                }
            }
            let (found, clearance) = detect_all(model, p0, *x, thickness, *contact);
            *hit = found;
            *safe = if contact.is_none() {
                clearance - thickness
            } else {
                0.0
            };
            *safe_at = *x;
        });
    let t3 = Instant::now();
    report.stages[2] = (t3 - t2).as_secs_f64();

    // Correction, and re-detection of corrected trajectories.
    let corrected = state
        .positions
        .par_iter_mut()
        .zip(state.velocities.par_iter_mut())
        .zip(state.contacts.par_iter_mut())
        .zip(state.last_contacts.par_iter_mut())
        .zip(state.contact_forces.par_iter_mut())
        .zip(hits.par_iter())
        .enumerate()
        .with_min_len(job_len_at_least(n, COLLISION_MIN_JOB))
        .map(|(i, (((((x, v), contact), last), normal_force), hit))| {
            let Some(mut hit) = *hit else {
                if let Some(c) = *contact {
                    // No hit: a sliding particle that left q's plane is free.
                    let face = &model.objects[c.object as usize].faces[c.face as usize];
                    let d = face.plane_distance(*x) * c.side;
                    if d > thickness * (1.0 + 1e-6) || !face.contains_projection(*x) {
                        *contact = None;
                    }
                }
                return 0usize;
            };
            let p0 = state.positions_prev[i];
            let v_before = *v;
            let mut resolved = false;
            let end = *x;
            for _ in 0..MAX_CORRECTIONS {
                let target = corrected_position(model, &hit, end);
                *x = target;
                *contact = Some(hit.contact);
                match detect_all(model, p0, target, thickness, Some(hit.contact)).0 {
                    Some(next)
                        if !(next.contact == hit.contact
                            && (corrected_position(model, &next, end) - target).length()
                                <= 1e-12) =>
                    {
                        hit = next;
                    }
                    _ => {
                        resolved = true;
                        break;
                    }
                }
            }
            if !resolved {
                // Still colliding after the corrections (pushed out of one
                // face into the next, in a concave corner): the thickness
                // outside the surface point nearest the trajectory's end, if
                // that is outside every object; else where the step started,
                // which was.
                match out_of_corner(model, hit.contact.object, p0, end) {
                    Some((out, c)) => {
                        *x = out;
                        *contact = Some(c);
                    }
                    None => *x = p0,
                }
            }
            // Velocity from the corrected position (leapfrog), without its
            // part into the face.
            let normal = hit.hit.direction;
            let mut v_new = (*x - p0) / dt;
            let v_n = v_new.dot(normal);
            if v_n < 0.0 {
                v_new -= normal * v_n;
            }
            *normal_force += model.mass[i] * (v_new - v_before).dot(normal).max(0.0) / dt;
            *v = v_new;
            *last = *contact;
            1usize
        })
        .sum::<usize>();
    // Fail-safe: a particle near a closed object's surface that ends the
    // step inside it, having started outside, stays at its start. The
    // trajectory tests should have stopped it; seen once, on the demo's
    // skirt sliding round the form's side, where an implicit substep ended
    // a particle a thickness inside the surface (and the next steps then
    // kept it on that side). Only particles within twice the thickness of a
    // face are tested (`safe` is the clearance bound of the detection): one
    // farther inside did not cross the surface in this step without a hit.
    let restored = if model.objects.iter().any(|o| o.closed) {
        state
            .positions
            .par_iter_mut()
            .zip(state.velocities.par_iter_mut())
            .zip(state.contacts.par_iter_mut())
            .zip(scratch.safe.par_iter())
            .enumerate()
            .with_min_len(job_len_at_least(n, COLLISION_MIN_JOB))
            .map(|(i, (((x, v), contact), &safe))| {
                let p0 = state.positions_prev[i];
                let near = contact.is_some() || safe < thickness;
                if model.inverse_mass[i] == 0.0 || !near || *x == p0 {
                    return 0usize;
                }
                if model.inside_an_object(*x) && !model.inside_an_object(p0) {
                    *x = p0;
                    *v = DVec3::ZERO;
                    *contact = None;
                    1
                } else {
                    0
                }
            })
            .sum::<usize>()
    } else {
        0
    };
    report.stages[3] = t3.elapsed().as_secs_f64();
    report.corrected = corrected + restored;
}

/// Fewest particles per parallel job of the collision stages: a particle's
/// trajectory test or correction costs about 0.5 µs (the peers' sphere at
/// 1/60 s), ten times a membrane's, so splitting pays from about a
/// thousand particles, well below the force loops' threshold ([`job_len`]).
const COLLISION_MIN_JOB: usize = 1024;

/// The step's statistics, and the clock.
fn finish(model: &Model, state: &mut State, report: &mut StepReport, dt: f64) {
    let n = model.particle_count();
    let v = &state.velocities;
    let (max_speed2, contacts) = v
        .par_iter()
        .zip(state.contacts.par_iter())
        .with_min_len(job_len(n))
        .map(|(v, c)| (v.length_squared(), c.is_some() as usize))
        .reduce(|| (0.0, 0), |a, b| (a.0.max(b.0), a.1 + b.1));
    report.max_speed = max_speed2.sqrt();
    report.contacts = contacts;
    report.kinetic_energy = deterministic_sum(n, |i| 0.5 * model.mass[i] * v[i].length_squared());
    state.time += dt;
    state.step += 1;
}

/// The correction (method.md): onto the face normal, at distance `thickness`
/// on the side the particle came from. The paper takes the normal through
/// the trajectory's intersection point; we take it through the end point's
/// projection when that lies over the face (ours), so a particle that
/// touches down while moving along the face keeps its tangential motion —
/// with the paper's point, a particle re-entering contact from the
/// thickness layer (t ≈ 0) would stop dead, an artificial stickiness seen as
/// cloth sliding 14 % slow across face edges. Friction then acts through
/// the contact, in the next step.
fn corrected_position(model: &Model, hit: &ObjectHit, end: DVec3) -> DVec3 {
    let th = model.fabric.thickness;
    let FaceHit {
        point,
        direction,
        side,
        ..
    } = hit.hit;
    let face = &model.objects[hit.contact.object as usize].faces[hit.contact.face as usize];
    let normal = face.normal * side;
    if (direction - normal).length_squared() < 1e-12 {
        let projected = end - face.normal * face.plane_distance(end);
        if face.contains_projection(projected) {
            return projected + normal * th;
        }
        // The end is beyond the face's edge: the thickness off the face
        // nearest to it. (At the intersection point, a particle resting at
        // the thickness over a face and moving on over its neighbour, a
        // little into the layer, was hit at t = 0 and put back where it
        // started, every step: rand_8TL4C2FDT9's side seam opened 4.3 mm
        // that way, one particle of a joined pair frozen for 100 steps.)
        let entry = point + normal * th;
        return out_of_corner(model, hit.contact.object, entry, end).map_or(entry, |o| o.0);
    }
    point + direction * th
}

/// The thickness off the face of `object` nearest to the trajectory's end
/// `end`, on the side of `from` (a point the particle was at, outside), and
/// that contact; none when that point is inside an object (or no face is
/// near). Where a particle goes whose corrections did not converge
/// ([`MAX_CORRECTIONS`]; put back at its start instead, one pressed into a
/// crease of the body, the GarmentCode hoody's neck, was put back each step
/// while its neighbours moved on, and the garment did not settle:
/// docs/benchmarks.md, "Out of a crease"), and one whose end is beyond the
/// edge of the face it hit ([`corrected_position`]).
fn out_of_corner(model: &Model, object: u32, from: DVec3, end: DVec3) -> Option<(DVec3, Contact)> {
    let thickness = model.fabric.thickness;
    let o = &model.objects[object as usize];
    let (face, q) = o.nearest_face_within(end, (end - from).length() + 2.0 * thickness)?;
    let f = &o.faces[face as usize];
    let side = if f.plane_distance(from) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let out = q + f.normal * (side * thickness);
    (!model.inside_an_object(out)).then_some((out, Contact { object, face, side }))
}

/// The earliest hit of trajectory `p0 → p1` over all objects, and a lower
/// bound of the distance from `p1` to every object face when there is none.
fn detect_all(
    model: &Model,
    p0: DVec3,
    p1: DVec3,
    thickness: f64,
    hint: Option<Contact>,
) -> (Option<ObjectHit>, f64) {
    let mut best: Option<ObjectHit> = None;
    let mut clearance = f64::INFINITY;
    for (k, object) in model.objects.iter().enumerate() {
        let (hit, c) = object.detect(k as u32, p0, p1, thickness, hint);
        clearance = clearance.min(c);
        if let Some(h) = hit {
            if best.is_none_or(|b| h.precedes(&b, p1)) {
                best = Some(h);
            }
        }
    }
    (best, if best.is_some() { 0.0 } else { clearance })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{shapes, Contour, Fabric, ModelBuilder, Piece, Placement};

    /// A unit box centred at the origin (its top face at y = 0.5), `more`
    /// objects beside it, and a small cloth far from both.
    fn box_model(more: &[(DVec3, DVec3)]) -> Model {
        let mut piece = Piece::new("cloth", Contour::rectangle(0.1, 0.1), 0.05);
        piece.placement = Placement::horizontal(DVec3::new(3.0, 0.0, 0.0));
        let mut b = ModelBuilder::new(Fabric::default())
            .piece(piece)
            .object("box", shapes::box_mesh(DVec3::ONE, DVec3::ZERO));
        for (i, &(size, centre)) in more.iter().enumerate() {
            b = b.object(format!("more{i}"), shapes::box_mesh(size, centre));
        }
        b.build().unwrap()
    }

    #[test]
    fn a_particle_whose_corrections_fail_goes_the_thickness_out_of_the_nearest_face() {
        let model = box_model(&[]);
        let th = model.fabric.thickness;
        let p0 = DVec3::new(0.1, 0.6, 0.05);
        let end = DVec3::new(0.2, 0.45, 0.05); // 5 cm into the box, under its top
        let (out, contact) = out_of_corner(&model, 0, p0, end).unwrap();
        assert!(
            (out - DVec3::new(0.2, 0.5 + th, 0.05)).length() < 1e-12,
            "{out}"
        );
        let face = &model.objects[0].faces[contact.face as usize];
        assert!((face.normal * contact.side - DVec3::Y).length() < 1e-12);
        assert!(!model.inside_an_object(out));
    }

    /// The collision stage's loop for one particle: detect, correct, test
    /// the corrected trajectory again.
    fn corrected(model: &Model, p0: DVec3, end: DVec3) -> DVec3 {
        let th = model.fabric.thickness;
        let mut x = end;
        for _ in 0..=MAX_CORRECTIONS {
            match detect_all(model, p0, x, th, None).0 {
                Some(hit) => x = corrected_position(model, &hit, x),
                None => return x,
            }
        }
        panic!("no convergence from {p0} to {end}");
    }

    /// Regression: a particle resting at the thickness over one face of the
    /// box's top, moving on over the other (the top's two triangles meet on
    /// a diagonal) and a little into the layer, was hit at t = 0 on the
    /// first face and put back where it started.
    #[test]
    fn regression_a_particle_sliding_onto_the_next_face_is_not_stopped_dead() {
        let model = box_model(&[]);
        let th = model.fabric.thickness;
        // (0.2, 0) and (−0.2, 0) lie on either side of either diagonal.
        let p0 = DVec3::new(0.2, 0.5 + th, 0.0);
        let end = DVec3::new(-0.2, 0.5 + 0.8 * th, 0.0);
        let x = corrected(&model, p0, end);
        assert!(
            (x - DVec3::new(-0.2, 0.5 + th, 0.0)).length() < 1e-9,
            "ended at {x}"
        );
    }

    #[test]
    fn a_particle_whose_way_out_is_inside_another_object_has_none() {
        // A second box on the first, 0.1 mm above its top: the point the
        // thickness (2 mm) out of the top is in it.
        let model = box_model(&[(DVec3::new(1.0, 0.1, 1.0), DVec3::new(0.0, 0.5501, 0.0))]);
        let (p0, end) = (DVec3::new(0.1, 0.7, 0.05), DVec3::new(0.2, 0.45, 0.05));
        assert_eq!(out_of_corner(&model, 0, p0, end), None);
    }
}
