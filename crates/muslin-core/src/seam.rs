//! Seams: the particles of two sewn edges, paired one to one (both edges are
//! sampled with the same count, so a difference in length — ease — spreads
//! evenly along the seam, and the longer edge is eased in: [`Sewing::gather`]),
//! pulled together and then held.
//!
//! Each pair `(a, b)` is a zero-length spring of stiffness `k` [N/m]
//! between the two particles. While the seam is open it pulls to a length
//! that shrinks from the pair's distance at the start at
//! [`Sewing::closing_speed`], so the pieces come together over many steps
//! (all at once, the GarmentCode shirt's seams closed in one 1/60 s step
//! and its pieces crossed each other), and its force is bounded: the seam
//! pulls with at most the line force `ε_pull k_fabric` [N/m] along
//! its length (each pair its share, the pair spacing times that), and at
//! most the force that accelerates the lighter particle at `a_max`. With
//! `ε_pull` = 3 the pull moves whole panels, not only their edges: with
//! 0.2 (the tension that strains the fabric 20 %) a flat panel's edge was
//! drawn to its partner while the panel stayed, and the strained cloth
//! between pulled shoulder straps down off the shoulders (measured on the
//! GarmentCodeData samples: docs/benchmarks.md, "Sewing with a strong
//! pull"). The implicit solver takes the bounded pull as the spring that
//! gives it at the current gap (stiffness `F_max/(|d| − L)`, L the length
//! it pulls to), so a step closes at most to L and throws no edge past it.
//! An open pair whose straight line runs through the body is pulled to a
//! meeting point beside the body instead ([`Seams::pair_force`]). Once
//! every pair of the seam is within the closing gap the seam is closed for good:
//! the bound is lifted and the spring holds the two edges joined, with a
//! gap of the fabric's own stretch under the load.
//! (Joining happens at [`Sewing::join_gap`], a little wider than the
//! reported closing gap, so the last millimetres are the spring's.)
//! `k` is the fabric's larger stretch stiffness times a factor (4: a row of
//! stitches through two layers of cloth is stiffer than one layer beside
//! it; measured, at 1 × the closed seams of six of the 30 GarmentCodeData
//! samples gaped 3–8 mm under the garment's weight), so at any spacing a
//! closed seam stays shut; leapfrog's stable step counts it.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A seam pair's force and its stiffness ([`Seams::pair_force`]), in two
/// parts: the spring between the two particles and a pull of both toward a
/// meeting point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// On the first particle [N]; the second gets its negative.
    pub force: DVec3,
    /// Its stiffness k [N/m]: `−∂force/∂x_a = k I`, the blocks
    /// `[[k, −k], [−k, k]]` over the pair.
    pub stiffness: f64,
    /// On both particles, toward the meeting point [N].
    pub lift: DVec3,
    /// Its stiffness l [N/m] (the point held fixed): the blocks
    /// `[[l, l], [l, l]]`.
    pub lift_stiffness: f64,
}

/// How seams are sewn. SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sewing {
    /// An open seam pulls with at most the tension that strains the fabric
    /// this much (dimensionless; a bound on the sewing force, not a strain
    /// the seam reaches: the pair's own spring gives less once the gap is
    /// under `pull_strain / stiffness_factor` pair spacings).
    pub pull_strain: f64,
    /// …and gives no particle more than this acceleration [m/s²]. The
    /// default, 10⁶, does not bind at garment spacings. Measured
    /// (docs/benchmarks.md): with the old 0.2 pull, 1 000 left
    /// GarmentCodeData waistband side seams 20–110 mm open; with a pull of
    /// 5, 2·10⁴ (binding only on sliver particles) took the samples passing
    /// from 13 to 8.
    pub max_acceleration: f64,
    /// Pair stiffness as a multiple of the fabric's larger stretch stiffness
    /// (dimensionless).
    pub stiffness_factor: f64,
    /// A seam counts as closed (in the report) when all its pairs are this
    /// close [m].
    pub close_gap: f64,
    /// A seam is joined — its bound lifted, held like a closed one — once
    /// all its pairs are this close [m] (the last millimetres are the
    /// unbounded spring's).
    pub join_gap: f64,
    /// Gravity while seams are still open, as a fraction of full gravity:
    /// garment CAD sews first and drapes after (0 = sew weightless).
    pub gravity_while_sewing: f64,
    /// Extra medium damping while seams are still open [1/s]: sewing is a
    /// slow, guided process, not a snap.
    pub damping_while_sewing: f64,
    /// Pieces slide into place without friction while sewing (the fabric's
    /// friction acts from the drape on): measured, friction 0.5 held the
    /// shirt's shoulder seams 15 cm open on mean_all.
    pub frictionless_sewing: bool,
    /// Open seams close at this speed [m/s]: each pair's spring pulls to a
    /// length that shrinks from its distance at the start to zero at this
    /// rate, so the pieces come together over many steps, each a fraction
    /// of a particle spacing, and the cloth collision can follow them.
    /// 0: the springs pull to zero length from the start. Measured on the
    /// GarmentCode shirt (docs/benchmarks.md, "Sewing at a closing
    /// speed"): pulled at once, every seam closed within the first 1/60 s
    /// step, its pieces crossing in 1 117 triangle pairs (self-collision
    /// off), and with self-collision on the crossing fail-safe then held
    /// most particles every step (a 2 cm sew ran past 600 s). At 0.25 m/s
    /// it sews with self-collision in 33 s at 2 cm and 203 s at 1 cm; at
    /// 0.5 m/s in 18 s at 2 cm but over 300 s at 1 cm, and at 1 m/s
    /// seams stayed 4–18 mm open at 2 cm.
    pub closing_speed: f64,
    /// The sewing stage ends after this much simulated time [s] even with
    /// seams still open: they keep pulling (bounded), under gravity, and are
    /// reported with their gaps.
    pub max_sewing_time: f64,
    /// A seam's longer edge is eased into the shorter, as a gathering
    /// stitch holds it: the rest shape of the triangles along the longer
    /// edge is shortened along the edge by the ratio of the two lengths
    /// ([`crate::model`]). Off: the longer edge must be compressed to close
    /// (measured: sleeve caps 2:1 on GarmentCodeData samples stayed
    /// 60–150 mm open).
    pub gather: bool,
    /// The particles the builder is given to hold ([`crate::ModelBuilder::held`]:
    /// a pattern's waist, [`crate::assembly::HELD_LABELS`]) are held at
    /// the height they were placed at while seams are open, each by a
    /// spring as stiff as a closed seam's pair ([`crate::Model::hold_axis`]:
    /// across, the waist is free to close round the body); only edges no
    /// stitch sews are given ([`crate::assembly`]). Off: a waist
    /// sewn to heavier pieces is pulled to them (measured: a waistband 11 cm
    /// down onto the hips).
    pub hold: bool,
    /// A joined seam bends as the cloth beside it: stencils across its line
    /// (`model::add_seam_bending`). Off: a seam is a free hinge. Off by
    /// default; the builder switches it on with seam bands
    /// ([`crate::SelfCollision::seam_bands`], whose folds through each
    /// other it is to unfold): measured alone, it left
    /// the GarmentCode hoody unsettled in 3 of 5 runs at 2 cm against 1 of
    /// 5 (docs/benchmarks.md, "Bending across seams; seam bands").
    pub seam_bending: bool,
}

impl Default for Sewing {
    /// A pull of 3, ×4, 3 mm (the assembly issue's closed-seam tolerance),
    /// closing at 0.25 m/s, weightless sewing for at most 3 s, longer
    /// edges gathered, waists held.
    fn default() -> Self {
        Sewing {
            pull_strain: 3.0,
            max_acceleration: 1.0e6,
            stiffness_factor: 4.0,
            close_gap: 0.003,
            join_gap: 0.01,
            gravity_while_sewing: 0.0,
            damping_while_sewing: 4.0,
            frictionless_sewing: true,
            closing_speed: 0.25,
            max_sewing_time: 3.0,
            gather: true,
            hold: true,
            seam_bending: false,
        }
    }
}

impl Sewing {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("pull_strain", self.pull_strain),
            ("max_acceleration", self.max_acceleration),
            ("stiffness_factor", self.stiffness_factor),
            ("close_gap", self.close_gap),
            ("join_gap", self.join_gap),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("sewing.{name} must be a positive number, got {v}"));
            }
        }
        for (name, v) in [
            ("gravity_while_sewing", self.gravity_while_sewing),
            ("damping_while_sewing", self.damping_while_sewing),
            ("max_sewing_time", self.max_sewing_time),
            ("closing_speed", self.closing_speed),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("sewing.{name} must be zero or positive, got {v}"));
            }
        }
        Ok(())
    }
}

/// A particle of a piece's outline, for the builder: the piece's index and
/// the index of the point in its contour's outer ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutlinePoint {
    pub piece: usize,
    pub point: usize,
}

/// A seam as the builder takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct SeamSpec {
    pub name: String,
    pub pairs: Vec<[OutlinePoint; 2]>,
    /// Rest lengths of its two edges [m].
    pub lengths: [f64; 2],
}

/// The model's seams: pairs of global particle indices.
#[derive(Clone, Debug, Default)]
pub struct Seams {
    pub names: Vec<String>,
    /// Rest lengths of each seam's two edges [m].
    pub lengths: Vec<[f64; 2]>,
    /// `starts[s]..starts[s + 1]` are seam s's pairs.
    pub starts: Vec<u32>,
    pub pairs: Vec<[u32; 2]>,
    /// The seam of each pair.
    pub seam_of: Vec<u32>,
    /// Per pair: spring stiffness [N/m], force bound while open [N], and
    /// distance at the start [m].
    pub stiffness: Vec<f64>,
    pub max_force: Vec<f64>,
    pub start_gap: Vec<f64>,
    pub sewing: Sewing,
}

impl Seams {
    /// Whether a state at `time` [s] with these closing times is still in
    /// the sewing stage: some seam open, within the stage's time.
    pub fn sewing(&self, time: f64, closed_at: &[Option<f64>]) -> bool {
        !self.is_empty()
            && time < self.sewing.max_sewing_time
            && closed_at.iter().any(Option::is_none)
    }

    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The length open pair p is pulled to at `time` [s]: its distance at
    /// the start less [`Sewing::closing_speed`] × time, down to zero [m].
    pub fn rest_length(&self, p: usize, time: f64) -> f64 {
        let speed = self.sewing.closing_speed;
        if speed > 0.0 {
            (self.start_gap[p] - speed * time).max(0.0)
        } else {
            0.0
        }
    }

    /// Pair p's force and stiffness at `time` [s]. A closed pair: the
    /// zero-length spring `−k d`, `d = x_a − x_b`. An open one: the spring
    /// to its [`Seams::rest_length`] `L`, `−k (|d| − L) d̂` (none while
    /// `|d| ≤ L`), and at the bound the spring that pulls with `F_max` at
    /// this gap, stiffness `F_max/(|d| − L)`. The implicit solver takes the
    /// stiffness isotropic, so a step closes the pair at most to `L` and
    /// throws no edge past it. (The constant-magnitude pull's own Jacobian,
    /// `(F_max/|d|)(I − d̂ d̂ᵀ)`, has no stiffness along the gap and left
    /// the pull explicit: measured, it threw GarmentCodeData panel edges at
    /// 11 m/s in one 1/60 s step.)
    ///
    /// `target`: an open pair whose straight line passes through the body
    /// ([`crate::forces::seam_targets`]) pulls each of its particles toward
    /// that meeting point outside the body, to `L/2` from it, instead of
    /// toward each other, with the same bound on the farther one: a
    /// shoulder strap is drawn up over the shoulder rather than through it.
    #[inline]
    pub fn pair_force(
        &self,
        p: usize,
        positions: &[DVec3],
        closed: bool,
        target: Option<DVec3>,
        time: f64,
    ) -> PairForce {
        let [a, b] = self.pairs[p];
        let (xa, xb) = (positions[a as usize], positions[b as usize]);
        let d = xa - xb;
        let k = self.stiffness[p];
        let rest = if closed {
            0.0
        } else {
            self.rest_length(p, time)
        };
        // The stiffness at `stretch` [m] beyond the rest length: k, or the
        // secant that gives the bound.
        let secant = |stretch: f64| {
            if closed || k * stretch <= self.max_force[p] {
                k
            } else {
                self.max_force[p] / stretch
            }
        };
        match target {
            Some(t) if !closed => {
                let half = 0.5 * rest;
                let (ta, tb) = (t - xa, t - xb);
                let (ra, rb) = (ta.length(), tb.length());
                let reach = ra.max(rb);
                if reach <= half {
                    return PairForce::default();
                }
                let s = secant(reach - half);
                let pull = |r: f64| s * (1.0 - half / r.max(1e-300)).max(0.0);
                let (fa, fb) = (ta * pull(ra), tb * pull(rb));
                // f_a on a and f_b on b, split into the pair's spring and a
                // common pull toward t.
                PairForce {
                    force: (fa - fb) * 0.5,
                    stiffness: 0.5 * s,
                    lift: (fa + fb) * 0.5,
                    lift_stiffness: 0.5 * s,
                }
            }
            _ => {
                let length = d.length();
                if length <= rest {
                    return PairForce::default();
                }
                let s = secant(length - rest);
                PairForce {
                    force: -d * (s * (1.0 - rest / length)),
                    stiffness: s,
                    ..PairForce::default()
                }
            }
        }
    }

    /// Largest pair distance of seam s [m].
    pub fn gap(&self, s: usize, positions: &[DVec3]) -> f64 {
        let (a, b) = (self.starts[s] as usize, self.starts[s + 1] as usize);
        self.pairs[a..b]
            .iter()
            .map(|[i, j]| (positions[*i as usize] - positions[*j as usize]).length())
            .fold(0.0, f64::max)
    }
}
