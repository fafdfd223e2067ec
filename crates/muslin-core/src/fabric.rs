//! Fabric parameters: what a fabric is, in SI units, per unit of fabric.
//!
//! Every stiffness here is a property of the cloth, not of a spring, so the
//! drape does not change character when the particle spacing changes: the
//! model (see [`crate::model`]) turns them into per-element constants from
//! the rest areas of the mesh.

use serde::{Deserialize, Serialize};

/// How the tangential resistance of a sliding contact is computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum Friction {
    /// The paper's model (method.md, "Friction"): a force opposite the force
    /// projected on the face, of magnitude `fraction` × its magnitude
    /// (0 = frictionless, 1 = the projected force is cancelled).
    Paper { fraction: f64 },
    /// Coulomb friction against the normal force: the contact sticks while
    /// the tangential force stays below `static_coefficient` × normal force,
    /// and slides against `kinetic_coefficient` × normal force otherwise.
    Coulomb {
        static_coefficient: f64,
        kinetic_coefficient: f64,
    },
}

impl Friction {
    /// Coulomb friction with one coefficient for sticking and sliding.
    pub fn coulomb(mu: f64) -> Friction {
        Friction::Coulomb {
            static_coefficient: mu,
            kinetic_coefficient: mu,
        }
    }
}

/// A fabric, as measured. All fields SI; see each field's unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fabric {
    /// Areal density [kg/m²] (100 g/m² = 0.1 kg/m²).
    pub density: f64,
    /// Thickness [m]: particles are held this far off object faces.
    pub thickness: f64,
    /// Tensile stiffness along the warp (the piece's u axis) [N/m]: force per
    /// unit width per unit strain.
    pub stretch_warp: f64,
    /// Tensile stiffness along the weft (the piece's v axis) [N/m].
    pub stretch_weft: f64,
    /// In-plane shear stiffness [N/m]: shear force per unit length per radian.
    pub shear: f64,
    /// Bending rigidity [N·m]: bending moment per unit width per unit
    /// curvature (Kawabata's B; 1 gf·cm²/cm = 9.81e-6 N·m).
    pub bending: f64,
    /// Internal (strain-rate) damping [N·s/m]: resists the rate of stretch
    /// and shear, like a dashpot beside each stretch and shear spring.
    pub stretch_damping: f64,
    /// Damping by the surrounding medium [1/s]: the paper's `C r'` term,
    /// taken proportional to mass (`C = damping × m`).
    pub damping: f64,
    /// Air drag coefficient (dimensionless): force
    /// `½ ρ_air C_d A (v·n)|v·n|` against the motion normal to the cloth.
    pub drag: f64,
    /// Friction against solid objects.
    pub friction: Friction,
}

impl Default for Fabric {
    /// A light, soft jersey-like knit (150 g/m², 2 mm, 10 N/m: the
    /// low-strain region of a knit's tensile curve) whose stiffness lets the
    /// paper's explicit leapfrog run at 1/600 s steps at 3 cm spacing (the
    /// peers' scene; at 20 N/m its free corners go unstable there). Leapfrog's stable step scales with
    /// `spacing × √(density / stiffness)`: real wovens (hundreds of N/m)
    /// need much smaller steps or the implicit solver.
    fn default() -> Fabric {
        Fabric {
            density: 0.15,
            thickness: 0.002,
            stretch_warp: 10.0,
            stretch_weft: 10.0,
            shear: 2.5,
            bending: 2.0e-6,
            stretch_damping: 0.0005,
            damping: 0.1,
            drag: 1.0,
            friction: Friction::coulomb(0.5),
        }
    }
}

/// Density of air at 20 °C [kg/m³].
pub const AIR_DENSITY: f64 = 1.204;

impl Fabric {
    /// Checks every parameter is finite and in range; returns the name and
    /// the rule of the first that is not.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("density", self.density),
            ("thickness", self.thickness),
            ("stretch_warp", self.stretch_warp),
            ("stretch_weft", self.stretch_weft),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("fabric.{name} must be a positive number, got {v}"));
            }
        }
        let non_negative = [
            ("shear", self.shear),
            ("bending", self.bending),
            ("stretch_damping", self.stretch_damping),
            ("damping", self.damping),
            ("drag", self.drag),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("fabric.{name} must be zero or positive, got {v}"));
            }
        }
        match self.friction {
            Friction::Paper { fraction } => {
                if !(0.0..=1.0).contains(&fraction) {
                    return Err(format!(
                        "fabric.friction.fraction must be in [0, 1], got {fraction}"
                    ));
                }
            }
            Friction::Coulomb {
                static_coefficient,
                kinetic_coefficient,
            } => {
                let valid = |mu: f64| mu.is_finite() && mu >= 0.0;
                if !valid(static_coefficient) || !valid(kinetic_coefficient) {
                    return Err("fabric.friction coefficients must be zero or positive".into());
                }
            }
        }
        Ok(())
    }
}
