//! Fabric measurements as a lab reports them, converted to muslin's SI
//! parameters ([`Fabric`]): Kawabata KES-F, CSIRO FAST and the cantilever
//! bending length (ASTM D1388, BS 3356, Shirley tester).
//!
//! Each input struct keeps the instrument's own units, named in every field,
//! so a data sheet can be copied as it is; the conversion to SI happens here
//! and only here. Unit identities (exact):
//!
//! - 1 gf = 9.80665e-3 N; 1 gf/cm = 0.980665 N/m;
//! - 1 gf·cm²/cm (KES B) = 9.80665e-5 N·m;
//! - 1 gf/(cm·deg) (KES G) = 0.980665 N/m per degree = 56.19 N/m per radian;
//! - 1 mg/cm² (KES W) = 10 g/m² = 0.01 kg/m².
//!
//! muslin's model is linear (one stiffness per direction, isotropic bending),
//! so the conversions reduce each curve to one number; how, and what is lost,
//! is said at each function and in docs/fabrics.md.

use crate::fabric::Fabric;
use serde::{Deserialize, Serialize};

/// Standard gravity [m/s²] (the g of `B = w g c³`).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// One gram-force [N].
pub const GRAM_FORCE: f64 = 9.80665e-3;

/// KES-FB1's tensile test stops at 500 gf/cm [N/m].
pub const KES_MAX_TENSILE_LOAD: f64 = 500.0 * GRAM_FORCE * 100.0;

/// FAST-3's E100 is the extension at 100 gf/cm [N/m].
pub const FAST_E100_LOAD: f64 = 100.0 * GRAM_FORCE * 100.0;

/// The cantilever tester's incline [degrees] (Shirley tester, ASTM D1388
/// option A).
pub const CANTILEVER_INCLINE_DEG: f64 = 41.5;

/// Bending rigidity from a bending length: Peirce's `B = w g c³` [N·m], for
/// areal density `density` [kg/m²] and bending length `bending_length` [m].
pub fn bending_from_length(bending_length: f64, density: f64) -> f64 {
    density * STANDARD_GRAVITY * bending_length.powi(3)
}

/// Bending length of a fabric: `c = (B / (w g))^(1/3)` [m], for bending
/// rigidity `bending` [N·m] and areal density `density` [kg/m²].
pub fn bending_length(bending: f64, density: f64) -> f64 {
    (bending / (density * STANDARD_GRAVITY)).cbrt()
}

/// Bending length from a cantilever reading: Peirce's
/// `c = l · [cos(θ/2) / (8 tan θ)]^(1/3)` [m] for the overhang `overhang`
/// [m] at which the strip's tip touches the incline of `incline_deg`
/// degrees. At the standard 41.5° the factor is 0.509 (ASTM D1388 rounds it
/// to ½).
pub fn bending_length_from_overhang(overhang: f64, incline_deg: f64) -> f64 {
    let t = incline_deg.to_radians();
    overhang * ((0.5 * t).cos() / (8.0 * t.tan())).cbrt()
}

/// Checks that every value of a data sheet is a positive number; names the
/// first that is not (`what.field`).
fn positive(what: &str, values: &[(&str, f64)]) -> Result<(), String> {
    match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some((name, v)) => Err(format!("{what}.{name} must be a positive number, got {v}")),
        None => Ok(()),
    }
}

/// A cantilever test (ASTM D1388 option A, BS 3356): bending lengths in the
/// two directions and the areal density.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cantilever {
    /// Bending length along the warp [cm] (strip cut along the warp).
    pub bending_length_warp_cm: f64,
    /// Bending length along the weft [cm].
    pub bending_length_weft_cm: f64,
    /// Areal density [g/m²].
    pub weight_gsm: f64,
}

impl Cantilever {
    pub fn validate(&self) -> Result<(), String> {
        positive(
            "cantilever",
            &[
                ("bending_length_warp_cm", self.bending_length_warp_cm),
                ("bending_length_weft_cm", self.bending_length_weft_cm),
                ("weight_gsm", self.weight_gsm),
            ],
        )
    }

    /// `fabric` with its density and bending rigidity from this test: the
    /// rigidity is the mean of the warp and weft `w g c³` (muslin's bending
    /// is isotropic).
    pub fn apply(&self, fabric: &Fabric) -> Fabric {
        let density = self.weight_gsm * 1e-3;
        let b = |c_cm: f64| bending_from_length(c_cm * 1e-2, density);
        Fabric {
            density,
            bending: 0.5 * (b(self.bending_length_warp_cm) + b(self.bending_length_weft_cm)),
            ..fabric.clone()
        }
    }
}

/// A Kawabata KES-F data sheet (KES-FB1 tensile and shear, FB2 bending, FB3
/// compression for thickness, weight), in its units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kes {
    /// W: weight [mg/cm²].
    pub weight_mg_per_cm2: f64,
    /// T: thickness at 0.5 gf/cm² [mm].
    pub thickness_mm: f64,
    /// B warp, weft: bending rigidity [gf·cm²/cm].
    pub bending_warp: f64,
    pub bending_weft: f64,
    /// G warp, weft: shear rigidity [gf/(cm·deg)].
    pub shear_warp: f64,
    pub shear_weft: f64,
    /// EMT warp, weft: extension at 500 gf/cm [%].
    pub emt_warp_pct: f64,
    pub emt_weft_pct: f64,
}

impl Kes {
    pub fn validate(&self) -> Result<(), String> {
        positive(
            "kes",
            &[
                ("weight_mg_per_cm2", self.weight_mg_per_cm2),
                ("thickness_mm", self.thickness_mm),
                ("bending_warp", self.bending_warp),
                ("bending_weft", self.bending_weft),
                ("shear_warp", self.shear_warp),
                ("shear_weft", self.shear_weft),
                ("emt_warp_pct", self.emt_warp_pct),
                ("emt_weft_pct", self.emt_weft_pct),
            ],
        )
    }

    /// `fabric` with this sheet's density, thickness, stretch, shear and
    /// bending (damping, drag and friction kept):
    ///
    /// - `stretch = 500 gf/cm / EMT` [N/m]: the secant stiffness of KES's
    ///   tensile curve. It runs to 490 N/m, far above a drape's loads (a few
    ///   N/m); wovens are stiffer at small strain past their crimp, knits
    ///   softer, so this is the number to override when the curve is known;
    /// - `shear = mean(G) × 56.19` [N/m per radian];
    /// - `bending = mean(B) × 9.80665e-5` [N·m] (muslin's bending is
    ///   isotropic; KES's own summary is the same mean).
    pub fn apply(&self, fabric: &Fabric) -> Fabric {
        let per_radian = 180.0 / std::f64::consts::PI;
        Fabric {
            density: self.weight_mg_per_cm2 * 0.01,
            thickness: self.thickness_mm * 1e-3,
            stretch_warp: KES_MAX_TENSILE_LOAD / (self.emt_warp_pct * 0.01),
            stretch_weft: KES_MAX_TENSILE_LOAD / (self.emt_weft_pct * 0.01),
            shear: 0.5 * (self.shear_warp + self.shear_weft) * GRAM_FORCE * 100.0 * per_radian,
            bending: 0.5 * (self.bending_warp + self.bending_weft) * GRAM_FORCE * 1e-2,
            ..fabric.clone()
        }
    }
}

/// A CSIRO FAST data sheet (FAST-1 thickness, FAST-2 bending, FAST-3
/// extension), in its units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fast {
    /// W: areal density [g/m²].
    pub weight_gsm: f64,
    /// T2: thickness at 2 gf/cm² [mm].
    pub thickness_mm: f64,
    /// B warp, weft: bending rigidity [µN·m].
    pub bending_warp_unm: f64,
    pub bending_weft_unm: f64,
    /// E100 warp, weft: extension at 100 gf/cm [%].
    pub e100_warp_pct: f64,
    pub e100_weft_pct: f64,
    /// EB5: bias extension at 5 gf/cm [%].
    pub eb5_pct: f64,
}

impl Fast {
    pub fn validate(&self) -> Result<(), String> {
        positive(
            "fast",
            &[
                ("weight_gsm", self.weight_gsm),
                ("thickness_mm", self.thickness_mm),
                ("bending_warp_unm", self.bending_warp_unm),
                ("bending_weft_unm", self.bending_weft_unm),
                ("e100_warp_pct", self.e100_warp_pct),
                ("e100_weft_pct", self.e100_weft_pct),
                ("eb5_pct", self.eb5_pct),
            ],
        )
    }

    /// `fabric` with this sheet's values: `stretch = 100 gf/cm / E100`
    /// [N/m] (secant to 98 N/m), FAST's shear rigidity `G = 123 / EB5`
    /// [N/m] (De Boos & Tester 1994), `bending = mean(B)` [N·m].
    pub fn apply(&self, fabric: &Fabric) -> Fabric {
        Fabric {
            density: self.weight_gsm * 1e-3,
            thickness: self.thickness_mm * 1e-3,
            stretch_warp: FAST_E100_LOAD / (self.e100_warp_pct * 0.01),
            stretch_weft: FAST_E100_LOAD / (self.e100_weft_pct * 0.01),
            shear: 123.0 / self.eb5_pct,
            bending: 0.5 * (self.bending_warp_unm + self.bending_weft_unm) * 1e-6,
            ..fabric.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peirce_factor_at_the_standard_incline() {
        // drape_reference.md §5: f(41.5°) = 0.509, f(43°) = 0.4996.
        assert!((bending_length_from_overhang(1.0, 41.5) - 0.509).abs() < 5e-4);
        assert!((bending_length_from_overhang(1.0, 43.0) - 0.4996).abs() < 5e-4);
    }

    #[test]
    fn bending_length_round_trip() {
        let b = bending_from_length(0.02, 0.2);
        assert!((bending_length(b, 0.2) - 0.02).abs() < 1e-15);
        // 200 g/m², 2 cm: 0.2 × 9.80665 × 8e-6 = 15.7 µN·m.
        assert!((b - 15.69064e-6).abs() < 1e-10);
    }

    #[test]
    fn kes_units() {
        let kes = Kes {
            weight_mg_per_cm2: 12.38,
            thickness_mm: 0.497,
            bending_warp: 0.118,
            bending_weft: 0.118,
            shear_warp: 1.0,
            shear_weft: 1.0,
            emt_warp_pct: 5.0,
            emt_weft_pct: 10.0,
        };
        let f = kes.apply(&Fabric::default());
        assert!((f.density - 0.1238).abs() < 1e-12);
        assert!((f.thickness - 0.497e-3).abs() < 1e-15);
        assert!((f.bending - 11.572e-6).abs() < 1e-9);
        assert!((f.shear - 56.187).abs() < 1e-2);
        assert!((f.stretch_warp - 9806.65).abs() < 1e-6);
        assert!((f.stretch_weft - 4903.325).abs() < 1e-6);
        assert!(kes.validate().is_ok());
        let bad = Kes {
            emt_weft_pct: 0.0,
            ..kes
        };
        assert!(bad.validate().unwrap_err().contains("kes.emt_weft_pct"));
    }

    #[test]
    fn fast_units() {
        let fast = Fast {
            weight_gsm: 200.0,
            thickness_mm: 0.4,
            bending_warp_unm: 10.0,
            bending_weft_unm: 6.0,
            e100_warp_pct: 2.0,
            e100_weft_pct: 4.0,
            eb5_pct: 1.23,
        };
        let f = fast.apply(&Fabric::default());
        assert!((f.density - 0.2).abs() < 1e-15);
        assert!((f.bending - 8e-6).abs() < 1e-18);
        assert!((f.stretch_warp - 4903.325).abs() < 1e-9);
        assert!((f.stretch_weft - 2451.6625).abs() < 1e-9);
        assert!((f.shear - 100.0).abs() < 1e-9);
    }

    #[test]
    fn cantilever_sheet() {
        let c = Cantilever {
            bending_length_warp_cm: 2.0,
            bending_length_weft_cm: 2.0,
            weight_gsm: 200.0,
        };
        let f = c.apply(&Fabric::default());
        assert!((f.bending - 15.69064e-6).abs() < 1e-10);
        assert!((bending_length(f.bending, f.density) - 0.02).abs() < 1e-12);
    }
}
