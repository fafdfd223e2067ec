//! What changes each step: positions, velocities, contacts.

use crate::cloth::Touch;
use crate::collision::Contact;
use crate::model::Model;
use glam::DVec3;

/// The simulation state, structure of arrays, one entry per particle.
///
/// `clone_from` keeps every buffer's allocation (the lengths are the
/// model's, fixed): the Python bindings hand out numpy views of
/// `positions`, `velocities` and `contact_forces`, which stay valid as long
/// as these buffers are never replaced.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Positions [m], shape (particle_count,).
    pub positions: Vec<DVec3>,
    /// Positions at the start of the last step [m]: the trajectory segment
    /// `positions_prev → positions` is what collision detection tests.
    pub positions_prev: Vec<DVec3>,
    /// Velocities [m/s].
    pub velocities: Vec<DVec3>,
    /// The face each particle rests or slides on, if any.
    pub contacts: Vec<Option<Contact>>,
    /// The last face each particle touched (kept after it leaves), for the
    /// penetration count of open objects.
    pub last_contacts: Vec<Option<Contact>>,
    /// Normal contact force on each particle in the last step [N].
    pub contact_forces: Vec<f64>,
    /// Per seam, the simulated time it closed at [s], if it has.
    #[serde(default)]
    pub seams_closed_at: Vec<Option<f64>>,
    /// Per seam, the simulated time its band closed at [s] ([`crate::cloth`]:
    /// until then the two sides of an open seam pass through each other);
    /// empty in a checkpoint from before the bands: every band closed.
    #[serde(default)]
    pub bands_closed_at: Vec<Option<f64>>,
    /// The cloth–cloth pairs within the thickness at the end of the last
    /// step (self-collision on; the next implicit step holds them apart,
    /// [`crate::implicit`]); empty in a checkpoint from before them.
    #[serde(default)]
    pub touching: Vec<Touch>,
    /// Simulated time [s].
    pub time: f64,
    /// Steps taken.
    pub step: u64,
}

impl Clone for State {
    fn clone(&self) -> State {
        State {
            positions: self.positions.clone(),
            positions_prev: self.positions_prev.clone(),
            velocities: self.velocities.clone(),
            contacts: self.contacts.clone(),
            last_contacts: self.last_contacts.clone(),
            contact_forces: self.contact_forces.clone(),
            seams_closed_at: self.seams_closed_at.clone(),
            bands_closed_at: self.bands_closed_at.clone(),
            touching: self.touching.clone(),
            time: self.time,
            step: self.step,
        }
    }

    /// Field by field, into the existing buffers (no reallocation when the
    /// lengths match).
    fn clone_from(&mut self, source: &State) {
        self.positions.clone_from(&source.positions);
        self.positions_prev.clone_from(&source.positions_prev);
        self.velocities.clone_from(&source.velocities);
        self.contacts.clone_from(&source.contacts);
        self.last_contacts.clone_from(&source.last_contacts);
        self.contact_forces.clone_from(&source.contact_forces);
        self.seams_closed_at.clone_from(&source.seams_closed_at);
        self.bands_closed_at.clone_from(&source.bands_closed_at);
        self.touching.clone_from(&source.touching);
        self.time = source.time;
        self.step = source.step;
    }
}

impl State {
    pub fn new(model: &Model) -> State {
        let n = model.particle_count();
        State {
            positions: model.initial_positions.clone(),
            positions_prev: model.initial_positions.clone(),
            velocities: vec![DVec3::ZERO; n],
            contacts: vec![None; n],
            last_contacts: vec![None; n],
            contact_forces: vec![0.0; n],
            seams_closed_at: vec![None; model.seams.len()],
            bands_closed_at: vec![None; model.seams.len()],
            touching: Vec::new(),
            time: 0.0,
            step: 0,
        }
    }

    /// FNV-1a hash of the bits of positions and velocities: equal hashes,
    /// equal states (for the determinism tests).
    pub fn hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: f64| {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for (p, v) in self.positions.iter().zip(&self.velocities) {
            for x in [p.x, p.y, p.z, v.x, v.y, v.z] {
                eat(x);
            }
        }
        h
    }
}

/// Sums `f(i)` over `0..n` in fixed chunks, in order: the same bits whatever
/// the thread count (a plain parallel sum would depend on the split).
pub fn deterministic_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    let partial: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum())
        .collect();
    partial.iter().sum()
}
