//! The fabric library: named fabrics with SI parameters and the source of
//! every number (docs/fabrics.md). Names are `group/fabric`:
//!
//! - `wang2011/…`: the 10 fabrics measured by Wang, O'Brien & Ramamoorthi,
//!   "Data-driven elastic models for cloth: modeling and measurement",
//!   ACM TOG 30(4):71, SIGGRAPH 2011, doi:10.1145/2010324.1964966, as
//!   distributed with ARCSim ([`WANG2011`], mapped by [`Wang2011Measurement::fabric`]);
//! - `petrak2025/M1…M6`: the 6 woven fabrics of Petrak et al. 2025
//!   (Sustainability 17(4):1388), KES-FB measured, converted to CLO3D by the
//!   authors, with measured Cusick drape coefficients ([`PETRAK2025`]);
//! - everyday presets `cotton`, `denim`, `silk`, `jersey`, `leather`.
//!
//! Trust labels on every source, as in shared/validation/drape_reference.md:
//! [P] primary data released by the authors, [T] a third party's
//! transcription of a published table, [D] derived here (arithmetic in the
//! code), [M] general background knowledge, not confirmed by a retrieved
//! source. Parameters no measurement gives (damping, drag) are muslin's and
//! say so.

use crate::fabric::{Fabric, Friction};
use crate::measurement;

/// A named fabric with its parameters and where each came from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LibraryFabric {
    /// `group/fabric` or a preset name.
    pub name: String,
    /// What it is (fibre, construction, use).
    pub description: String,
    pub fabric: Fabric,
    /// Bending rigidity measured along the warp, the bias (45°) and the
    /// weft [N·m], where the source gives directions. muslin's bending is
    /// isotropic: `fabric.bending` is the mean of warp and weft.
    pub bending_directions: Option<[f64; 3]>,
    /// (field, source with its trust label), one per field of `fabric`.
    pub sources: Vec<(&'static str, String)>,
}

/// Thickness given to fabrics whose source has none [m]: GarmentCode's
/// simulator setting `fabric_thickness: 0.1` cm
/// (shared/assets/fabrics/garmentcode_warp_default_sim_props.yaml) [P].
pub const DEFAULT_THICKNESS: f64 = 0.001;

/// Friction against objects where the source has none: GarmentCode's
/// `fabric_friction: 0.5` (same file) [P], as Coulomb μ.
pub const DEFAULT_FRICTION: f64 = 0.5;

const SOURCE_GARMENTCODE_THICKNESS: &str =
    "GarmentCode simulator default fabric_thickness 0.1 cm (garmentcode_warp_default_sim_props.yaml) [P]; the source gives no thickness";
const SOURCE_GARMENTCODE_FRICTION: &str =
    "GarmentCode simulator default fabric_friction 0.5 (garmentcode_warp_default_sim_props.yaml) [P], as Coulomb mu";
const SOURCE_MUSLIN_DAMPING: &str =
    "muslin default, not measured (the sewing runs' value: 0.002 N·s/m strain-rate, 0.5 /s medium, drag 1)";

/// The engine parameters no fabric measurement gives: the sewing runs'
/// damping and drag (not measured).
fn unmeasured() -> Fabric {
    Fabric {
        thickness: DEFAULT_THICKNESS,
        stretch_damping: 0.002,
        damping: 0.5,
        drag: 1.0,
        friction: Friction::coulomb(DEFAULT_FRICTION),
        ..Fabric::default()
    }
}

fn damping_sources(sources: &mut Vec<(&'static str, String)>) {
    for field in ["stretch_damping", "damping", "drag"] {
        sources.push((field, SOURCE_MUSLIN_DAMPING.into()));
    }
}

/// One of Wang et al. 2011's measured fabrics, as in its ARCSim material
/// file (shared/assets/fabrics/wang2011/NAME.json), in ARCSim's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wang2011Measurement {
    pub name: &'static str,
    pub use_and_fibre: &'static str,
    /// Areal density [kg/m²].
    pub density: f64,
    /// ARCSim stretching samples `[c11, c12, c22, c33]` [N/m, before
    /// ARCSim's ×2]: row 0 at zero strain (every direction), rows 1–5 at
    /// Green strain 1/6 along 0°, 22.5°, 45°, 67.5°, 90° from the u axis.
    pub stretching: [[f64; 4]; 6],
    /// ARCSim bending samples [N·m, before the hinge's ¼]: rows warp (0°),
    /// bias (45°), weft (90°); columns at curvature 0, 10, 20, 30, 40 1/m.
    pub bending: [[f64; 5]; 3],
}

impl Wang2011Measurement {
    /// Tensile stiffness along the warp and the weft and the shear
    /// stiffness at zero strain [N/m], muslin's definitions.
    ///
    /// ARCSim's membrane energy per area is
    /// `½ (k0 G00² + 2 k1 G00 G11 + k2 G11² + k3 G01²)` with `k = 2 c` (its
    /// `evaluate_stretching_sample` doubles the table) and G the Green
    /// strain. For small strain `G00 = ε_warp`, `G11 = ε_weft`,
    /// `G01 = γ/2`, so against muslin's
    /// `½ k_warp ε_warp² + ½ k_weft ε_weft² + ½ k_shear γ²`:
    /// `k_warp = 2 c11`, `k_weft = 2 c22`,
    /// `k_shear = 2 c33 / 4 = c33 / 2`. The Poisson coupling c12 has no
    /// counterpart in muslin and is dropped; negative samples are clamped
    /// to 0 as ARCSim does.
    pub fn stretch(&self) -> (f64, f64, f64) {
        let [c11, _, c22, c33] = self.stretching[0];
        (2.0 * c11.max(0.0), 2.0 * c22.max(0.0), 0.5 * c33.max(0.0))
    }

    /// Bending rigidity along warp, bias and weft at zero curvature [N·m].
    ///
    /// ARCSim's hinge energy is `ke · l² / (2 (A0 + A1)) · θ² / 4` per edge
    /// (physics.cpp `bending_energy`). On a mesh of equilateral triangles
    /// wrapped on a cylinder of curvature κ this sums to `(ke / 4) · ½ κ²`
    /// per area in every direction (computed numerically: 0.2436–0.2468 ×
    /// ke for 0°–90°), so a continuum rigidity `B = ke / 4`.
    pub fn bending_directions(&self) -> [f64; 3] {
        [0, 1, 2].map(|row| 0.25 * self.bending[row][0].max(0.0))
    }

    /// Bending length `(B / (w g))^(1/3)` of the warp/weft mean [m].
    pub fn bending_length(&self) -> f64 {
        let [warp, _, weft] = self.bending_directions();
        measurement::bending_length(0.5 * (warp + weft), self.density)
    }

    /// The fabric, with the sources of each number.
    pub fn fabric(&self) -> LibraryFabric {
        let (stretch_warp, stretch_weft, shear) = self.stretch();
        let directions = self.bending_directions();
        let fabric = Fabric {
            density: self.density,
            stretch_warp,
            stretch_weft,
            shear,
            bending: 0.5 * (directions[0] + directions[2]),
            ..unmeasured()
        };
        let wang =
            "Wang, O'Brien & Ramamoorthi 2011 (doi:10.1145/2010324.1964966), ARCSim material file";
        let mut sources = vec![
            ("density", format!("{wang}: density [P]")),
            ("thickness", SOURCE_GARMENTCODE_THICKNESS.to_string()),
            (
                "stretch_warp",
                format!("{wang}: 2 × c11 at zero strain [P, mapping D]"),
            ),
            (
                "stretch_weft",
                format!("{wang}: 2 × c22 at zero strain [P, mapping D]"),
            ),
            (
                "shear",
                format!("{wang}: c33 / 2 at zero strain [P, mapping D]"),
            ),
            (
                "bending",
                format!("{wang}: mean of warp and weft ke / 4 at zero curvature [P, mapping D]"),
            ),
            ("friction", SOURCE_GARMENTCODE_FRICTION.to_string()),
        ];
        damping_sources(&mut sources);
        LibraryFabric {
            name: format!("wang2011/{}", self.name),
            description: format!("{} (Wang et al. 2011)", self.use_and_fibre),
            fabric,
            bending_directions: Some(directions),
            sources,
        }
    }
}

/// Wang et al. 2011's 10 fabrics, transcribed from the ARCSim material
/// files in shared/assets/fabrics/wang2011/ (tests/library.rs checks every
/// number against them).
pub const WANG2011: [Wang2011Measurement; 10] = [
    Wang2011Measurement {
        name: "11oz-black-denim",
        use_and_fibre: "jeans 99% cotton 1% spandex",
        density: 0.324,
        stretching: [
            [205.352005, 10.234077, 1013.88629, 53.387184],
            [232.027634, 40.646339, 1052.84289, 64.980499],
            [224.592209, 40.384563, 1054.43444, 67.184807],
            [225.95105, 62.095657, 1059.59741, 83.99202],
            [226.039566, 40.502792, 1058.27771, 75.118423],
            [225.767487, 40.917892, 1051.55712, 71.810631],
        ],
        bending: [
            [
                6.4196457e-05,
                6.0286175e-05,
                6.0943428e-05,
                6.2433697e-05,
                1.9824701e-05,
            ],
            [
                7.3384567e-05,
                5.9671982e-05,
                6.1080757e-05,
                6.8242569e-05,
                3.6033474e-05,
            ],
            [
                9.6951576e-05,
                0.000107848228,
                0.000113060738,
                0.00012056974,
                7.9781021e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "camel-ponte-roma",
        use_and_fibre: "jacket 60% polyester 40% rayon",
        density: 0.284,
        stretching: [
            [31.146198, -12.802702, 44.028667, 31.896357],
            [78.707756, 26.754574, 268.680725, 27.743423],
            [67.368431, 77.767944, 182.273407, -14.661531],
            [113.367035, 54.802021, 175.126572, 44.65733],
            [144.29483, 111.404854, 138.42215, -29.861851],
            [143.933365, 49.654823, 191.777588, 39.491055],
        ],
        bending: [
            [
                3.6348366e-05,
                4.9585537e-05,
                4.574408e-05,
                4.7413387e-05,
                2.0726685e-05,
            ],
            [
                3.3013252e-05,
                2.9744385e-05,
                3.5103642e-05,
                3.4041019e-05,
                1.4439938e-05,
            ],
            [
                3.7157593e-05,
                3.4107452e-05,
                3.3229435e-05,
                3.4685535e-05,
                1.0439938e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "gray-interlock",
        use_and_fibre: "t-shirt 60% cotton 40% polyester",
        density: 0.187,
        stretching: [
            [16.593832, -14.69599, 34.477123, 36.860302],
            [46.364765, 53.694656, 261.013855, -29.691301],
            [49.28511, 87.5961, 206.373993, 22.768457],
            [123.98922, 105.18177, 365.966217, 44.217571],
            [139.686325, 73.59256, 413.553162, -174.43853],
            [127.44381, 85.848587, 405.872833, 32.238411],
        ],
        bending: [
            [
                2.3191698e-05,
                3.2932217e-05,
                3.4406498e-05,
                3.901442e-05,
                2.3382786e-05,
            ],
            [
                2.4749964e-05,
                1.8651314e-05,
                1.6370552e-05,
                2.5095791e-05,
                8.860165e-06,
            ],
            [
                1.4267624e-05,
                7.052906e-06,
                1.4515154e-05,
                2.4665127e-05,
                1.9383726e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "ivory-rib-knit",
        use_and_fibre: "underwear 95% cotton 5% spandex",
        density: 0.276,
        stretching: [
            [42.871021, -0.234556, 65.166023, 83.175644],
            [52.422512, 7.219094, 245.337158, -31.129513],
            [29.482058, -5.146112, 127.130753, 13.068157],
            [91.209549, 4.940307, 109.746452, 27.60943],
            [48.973385, -0.967226, 147.696823, -49.282963],
            [105.649139, 0.416488, 254.593491, 3.472504],
        ],
        bending: [
            [
                4.6237591e-05,
                6.3086697e-05,
                8.3192772e-05,
                9.7574425e-05,
                8.0726685e-05,
            ],
            [
                3.001593e-05,
                3.0097424e-05,
                3.0172081e-05,
                3.06483e-05,
                2.4726685e-05,
            ],
            [
                3.2243889e-05,
                3.7341282e-05,
                3.8817448e-05,
                3.9812527e-05,
                3.043782e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "navy-sparkle-sweat",
        use_and_fibre: "sweater 96% polyester 4% spandex",
        density: 0.224,
        stretching: [
            [12.486332, -19.875324, 3.272434, 17.616289],
            [32.172089, 56.01276, 283.46637, -2.438436],
            [48.565407, 94.126335, 180.101227, 4.43908],
            [77.093796, 2.958664, 91.25116, 6.1077],
            [126.205986, 84.471718, 305.131531, 38.495132],
            [92.34317, 117.527084, 243.264908, 47.338436],
        ],
        bending: [
            [
                5.9469658e-05,
                3.7500004e-05,
                3.5787308e-05,
                3.5737106e-05,
                2.1033506e-05,
            ],
            [
                4.0072277e-05,
                3.7446949e-05,
                3.5206612e-05,
                2.4871773e-05,
                9.033506e-06,
            ],
            [
                4.5625023e-05,
                3.9520981e-05,
                3.0734119e-05,
                2.3301662e-05,
                1.3033506e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "pink-ribbon-brown",
        use_and_fibre: "blanket 100% polyester",
        density: 0.228,
        stretching: [
            [151.503906, 106.02816, 244.830673, 30.250183],
            [164.124344, 33.689709, 268.195221, 30.074625],
            [152.584641, 107.251373, 210.614838, -62.760571],
            [209.604172, 175.223465, 220.19812, 129.643188],
            [98.879021, 107.085518, 326.209442, 44.475986],
            [96.805817, 54.626881, 359.792633, 30.340616],
        ],
        bending: [
            [
                0.000117070122,
                0.000202682922,
                0.000298615936,
                0.000244588867,
                0.00023843782,
            ],
            [
                8.7509773e-05,
                3.6396919e-05,
                0.000103628098,
                9.1630119e-05,
                9.7175949e-05,
            ],
            [
                5.9774277e-05,
                5.9260632e-05,
                6.4199661e-05,
                5.5017326e-05,
                5.9221714e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "royal-target",
        use_and_fibre: "pants 65% cotton 35% polyester",
        density: 0.22,
        stretching: [
            [2016.55456, 9.170511, 2034.97644, 104.759674],
            [2109.51684, 38.604588, 2173.93969, 19.129177],
            [2109.78002, 60.16531, 2155.51367, 27.81789],
            [2110.33349, 30.987429, 2135.0791, 121.482445],
            [2109.16015, 72.393326, 2124.13525, 40.810982],
            [2109.52612, 63.424015, 2152.73852, 39.885654],
        ],
        bending: [
            [
                0.000125409805,
                0.000167284561,
                0.00021541275,
                0.00021509079,
                0.000223861038,
            ],
            [
                0.000107997696,
                0.000120583267,
                0.000144141678,
                0.000140606689,
                0.000153048309,
            ],
            [
                0.000125409805,
                0.000167284561,
                0.00021541275,
                0.00021509079,
                0.000227861038,
            ],
        ],
    },
    Wang2011Measurement {
        name: "tango-red-jet-set",
        use_and_fibre: "jacket 100% polyester",
        density: 0.113,
        stretching: [
            [43.067627, 54.373299, 171.424835, 14.3147],
            [75.151695, 82.195221, 236.163773, -7.230383],
            [57.548206, 89.637825, 224.553848, 3.932043],
            [107.244377, 124.801788, 364.583557, 41.386868],
            [178.734039, 178.488907, 371.764618, -30.898058],
            [227.028687, -21.865427, 404.867188, 62.636021],
        ],
        bending: [
            [
                1.4293814e-05,
                8.949391e-06,
                3.0011126e-05,
                3.608149e-05,
                1.8363136e-05,
            ],
            [
                2.19517e-05,
                2.2446325e-05,
                1.8408735e-05,
                1.9598495e-05,
                1.2071854e-05,
            ],
            [
                2.0345654e-05,
                2.269688e-05,
                1.5698071e-05,
                1.3466827e-05,
                7.556618e-06,
            ],
        ],
    },
    Wang2011Measurement {
        name: "white-dots-on-blk",
        use_and_fibre: "tablecloth 100% polyester",
        density: 0.128,
        stretching: [
            [2002.08618, 0.345588, 2027.48559, 19.189022],
            [2107.22753, 36.371597, 2171.73339, 16.904713],
            [2107.29882, 57.936157, 2153.30712, 24.392872],
            [2107.73291, 28.389059, 2132.72607, 101.462021],
            [2106.9375, 70.149529, 2121.87353, 38.054455],
            [2107.30786, 61.21629, 2150.4768, 37.668823],
        ],
        bending: [
            [
                5.1713814e-05,
                3.6506981e-05,
                6.6360748e-05,
                5.2729267e-05,
                1.5221714e-05,
            ],
            [
                4.065947e-05,
                1.0401686e-05,
                2.084782e-05,
                3.0993469e-05,
                1.2726685e-05,
            ],
            [
                3.1282822e-05,
                2.2910311e-05,
                2.6350384e-05,
                3.0637762e-05,
                1.6726685e-05,
            ],
        ],
    },
    Wang2011Measurement {
        name: "white-swim-solid",
        use_and_fibre: "swimsuit 87% nylon 13% spandex",
        density: 0.204,
        stretching: [
            [47.971176, 6.834521, 104.615456, 60.773663],
            [40.369045, 23.092957, 169.66629, -24.68189],
            [40.291599, 48.142597, 138.261612, 9.002558],
            [51.393467, -32.966949, 79.881721, 35.973194],
            [51.500938, 1.86891, 63.693932, -37.540417],
            [68.621185, 40.13195, 124.468513, 36.199604],
        ],
        bending: [
            [
                6.0237942e-05,
                5.6357208e-05,
                6.9698593e-05,
                5.5305969e-05,
                3.4705532e-05,
            ],
            [
                5.8803211e-05,
                6.3121964e-05,
                6.1379181e-05,
                4.7971302e-05,
                1.9383726e-05,
            ],
            [
                5.1018833e-05,
                5.0741455e-05,
                5.0570576e-05,
                5.0006001e-05,
                2.4556618e-05,
            ],
        ],
    },
];

/// One of Petrak et al. 2025's woven fabrics: KES-FB measured, converted by
/// the authors to CLO3D inputs, with a measured Cusick drape coefficient.
/// Transcribed [T] by github KAFKA2306/image2outfit
/// (config/materials/kes-woven-fabrics-2025.v1.json, from the paper's
/// Tables 1, 2, 4, 5), as restated in shared/validation/drape_reference.csv;
/// not checked against the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Petrak2025Fabric {
    pub id: &'static str,
    pub composition: &'static str,
    /// [g/m²]
    pub weight_gsm: f64,
    /// [mm]
    pub thickness_mm: f64,
    /// CLO3D bending warp, weft [g·mm²/s²].
    pub bending_clo: [f64; 2],
    /// CLO3D shear [g/s²].
    pub shear_clo: f64,
    /// CLO3D stretch warp, weft [g/s²].
    pub stretch_clo: [f64; 2],
    /// Measured Cusick drape coefficient [%].
    pub drape_measured_pct: f64,
    /// CLO3D's simulated drape coefficient [%].
    pub drape_clo3d_pct: f64,
}

/// Petrak et al. 2025, doi:10.3390/su17041388 (author list and title not
/// verified) [T].
pub const PETRAK2025_CITATION: &str =
    "Petrak et al. 2025, Sustainability 17(4):1388, doi:10.3390/su17041388, via github KAFKA2306/image2outfit [T]";

pub const PETRAK2025: [Petrak2025Fabric; 6] = [
    Petrak2025Fabric {
        id: "M1",
        composition: "100% polyester, twill 3/1",
        weight_gsm: 135.17,
        thickness_mm: 0.31,
        bending_clo: [1950.0, 610.0],
        shear_clo: 41000.0,
        stretch_clo: [477226.0, 458614.0],
        drape_measured_pct: 22.3,
        drape_clo3d_pct: 34.9,
    },
    Petrak2025Fabric {
        id: "M2",
        composition: "100% polyester, plain",
        weight_gsm: 83.66,
        thickness_mm: 0.25,
        bending_clo: [850.0, 330.0],
        shear_clo: 46000.0,
        stretch_clo: [471944.0, 373515.0],
        drape_measured_pct: 22.8,
        drape_clo3d_pct: 31.3,
    },
    Petrak2025Fabric {
        id: "M3",
        composition: "75% wool 15% polyester 10% elastane, twill 2/1",
        weight_gsm: 178.70,
        thickness_mm: 0.40,
        bending_clo: [2140.0, 2000.0],
        shear_clo: 50000.0,
        stretch_clo: [449656.0, 439815.0],
        drape_measured_pct: 34.9,
        drape_clo3d_pct: 40.4,
    },
    Petrak2025Fabric {
        id: "M4",
        composition: "63% polyester 33% viscose 4% elastane, twill 2/1",
        weight_gsm: 286.13,
        thickness_mm: 0.61,
        bending_clo: [2970.0, 2400.0],
        shear_clo: 61000.0,
        stretch_clo: [403447.0, 401762.0],
        drape_measured_pct: 28.6,
        drape_clo3d_pct: 32.3,
    },
    Petrak2025Fabric {
        id: "M5",
        composition: "97% polyester 3% elastane, plain",
        weight_gsm: 242.00,
        thickness_mm: 0.56,
        bending_clo: [3220.0, 3880.0],
        shear_clo: 57000.0,
        stretch_clo: [407166.0, 415023.0],
        drape_measured_pct: 44.3,
        drape_clo3d_pct: 43.8,
    },
    Petrak2025Fabric {
        id: "M6",
        composition: "65% cotton 31% polyester 4% elastane, twill 2/1",
        weight_gsm: 253.36,
        thickness_mm: 0.62,
        bending_clo: [7430.0, 3700.0],
        shear_clo: 126000.0,
        stretch_clo: [473860.0, 404746.0],
        drape_measured_pct: 54.9,
        drape_clo3d_pct: 61.3,
    },
];

impl Petrak2025Fabric {
    /// The fabric. CLO3D's inputs read as SI values per unit width in
    /// grams and millimetres (drape_reference.md §2, an assumption [D]):
    /// bending [g·mm²/s²] × 1e-9 = [N·m], shear and stretch [g/s²] × 1e-3 =
    /// [N/m].
    pub fn fabric(&self) -> LibraryFabric {
        let (warp, weft) = (self.bending_clo[0] * 1e-9, self.bending_clo[1] * 1e-9);
        let fabric = Fabric {
            density: self.weight_gsm * 1e-3,
            thickness: self.thickness_mm * 1e-3,
            stretch_warp: self.stretch_clo[0] * 1e-3,
            stretch_weft: self.stretch_clo[1] * 1e-3,
            shear: self.shear_clo * 1e-3,
            bending: 0.5 * (warp + weft),
            ..unmeasured()
        };
        let clo =
            |what: &str| format!("{PETRAK2025_CITATION}: {what}, CLO3D units read as g, mm, s [D]");
        let mut sources = vec![
            ("density", format!("{PETRAK2025_CITATION}: weight")),
            ("thickness", format!("{PETRAK2025_CITATION}: thickness")),
            ("stretch_warp", clo("stretch warp")),
            ("stretch_weft", clo("stretch weft")),
            ("shear", clo("shear")),
            ("bending", clo("mean of bending warp and weft")),
            ("friction", SOURCE_GARMENTCODE_FRICTION.to_string()),
        ];
        damping_sources(&mut sources);
        LibraryFabric {
            name: format!("petrak2025/{}", self.id),
            description: format!("{} (Petrak et al. 2025)", self.composition),
            fabric,
            bending_directions: None,
            sources,
        }
    }
}

fn wang(name: &str) -> &'static Wang2011Measurement {
    WANG2011
        .iter()
        .find(|w| w.name == name)
        .expect("a Wang 2011 fabric of the table")
}

/// A preset that is one of the measured fabrics under an everyday name.
fn alias(name: &str, description: &str, of: LibraryFabric) -> LibraryFabric {
    let mut sources = of.sources;
    for (_, s) in &mut sources {
        *s = format!("as {}: {s}", of.name);
    }
    LibraryFabric {
        name: name.into(),
        description: format!("{description}; the parameters of {}", of.name),
        sources,
        ..of
    }
}

/// The everyday presets: `cotton`, `denim`, `silk`, `jersey`, `leather`.
fn presets() -> Vec<LibraryFabric> {
    const MATSUDAIRA: &str = "Matsudaira, Masuda, Wada & Yokura 2015, J. Textile Eng. 61(6):69-73, doi:10.4188/jte.61.69, fabric A (cotton broadcloth), via github antonbj3/3fold-motion-engine [T]";
    const PENAVA: &str = "Penava, Šimić-Penava & Knezić 2014, Fibres & Textiles in Eastern Europe 22,2(104), cotton plain weave E = 0.821 MPa × 0.318 mm [T, E unverified]";
    let kes_g = |g: f64| g * measurement::GRAM_FORCE * 100.0 * 180.0 / std::f64::consts::PI;
    let cotton = LibraryFabric {
        name: "cotton".into(),
        description: "cotton broadcloth, plain weave, 124 g/m² (shirting)".into(),
        fabric: Fabric {
            density: 0.1238,
            thickness: 0.497e-3,
            stretch_warp: 0.821e6 * 0.318e-3,
            stretch_weft: 0.821e6 * 0.318e-3,
            shear: kes_g(1.0),
            bending: 0.118 * measurement::GRAM_FORCE * 1e-2,
            ..unmeasured()
        },
        bending_directions: None,
        sources: vec![
            ("density", format!("{MATSUDAIRA}: W 12.38 mg/cm²")),
            ("thickness", format!("{MATSUDAIRA}: T 0.497 mm")),
            (
                "stretch_warp",
                format!("{PENAVA}; one value for both directions"),
            ),
            (
                "stretch_weft",
                format!("{PENAVA}; one value for both directions"),
            ),
            (
                "shear",
                "KES G of 1.0 gf/(cm·deg), a typical cotton shirting value [M]".into(),
            ),
            (
                "bending",
                format!("{MATSUDAIRA}: B 0.118 gf·cm²/cm (warp/weft mean)"),
            ),
            ("friction", SOURCE_GARMENTCODE_FRICTION.into()),
        ],
    };
    let silk = LibraryFabric {
        name: "silk".into(),
        description: "light woven silk (crêpe de Chine class), 60 g/m²".into(),
        fabric: Fabric {
            density: 0.060,
            thickness: 0.12e-3,
            stretch_warp: 200.0,
            stretch_weft: 150.0,
            shear: kes_g(0.3),
            bending: 1.0e-6,
            ..unmeasured()
        },
        bending_directions: None,
        sources: vec![
            ("density", "60 g/m² (16 momme silk) [M]".into()),
            ("thickness", "0.12 mm [M]".into()),
            ("stretch_warp", "200 N/m at small strain [M]".into()),
            ("stretch_weft", "150 N/m at small strain [M]".into()),
            ("shear", "KES G 0.3 gf/(cm·deg) [M]".into()),
            ("bending", "1 µN·m (bending length 1.2 cm) [M]; light woven silk drapes at DC 20-40 % (Matsudaira & Yang 2003 via ppf-contact-solver [T])".into()),
            ("friction", SOURCE_GARMENTCODE_FRICTION.into()),
        ],
    };
    let leather = LibraryFabric {
        name: "leather".into(),
        description: "garment (lamb/sheep) nappa leather, 0.8 mm".into(),
        fabric: Fabric {
            density: 0.55,
            thickness: 0.8e-3,
            stretch_warp: 2000.0,
            stretch_weft: 2000.0,
            shear: 400.0,
            bending: 2.0e-4,
            ..unmeasured()
        },
        bending_directions: None,
        sources: vec![
            ("density", "550 g/m² for 0.8 mm garment leather (density ~0.7 g/cm³) [M]".into()),
            ("thickness", "0.8 mm [M]".into()),
            ("stretch_warp", "2000 N/m (E ~2.5 MPa × 0.8 mm), no grain direction [M]".into()),
            ("stretch_weft", "2000 N/m, as warp [M]".into()),
            ("shear", "400 N/m [M]".into()),
            ("bending", "200 µN·m (bending length 3.3 cm) [M]; garment leather drapes at DC 47-70 % (Memon et al. 2021 via ppf-contact-solver [T])".into()),
            ("friction", SOURCE_GARMENTCODE_FRICTION.into()),
        ],
    };
    let mut out = vec![
        cotton,
        alias(
            "denim",
            "11 oz denim, 99 % cotton",
            wang("11oz-black-denim").fabric(),
        ),
        silk,
        alias(
            "jersey",
            "cotton/polyester t-shirt knit (interlock)",
            wang("gray-interlock").fabric(),
        ),
        leather,
    ];
    for preset in &mut out[..] {
        if !preset.sources.iter().any(|(f, _)| *f == "damping") {
            damping_sources(&mut preset.sources);
        }
    }
    out
}

/// Every fabric of the library, in a fixed order: the presets, Wang 2011,
/// Petrak 2025.
pub fn library() -> Vec<LibraryFabric> {
    let mut all = presets();
    all.extend(WANG2011.iter().map(Wang2011Measurement::fabric));
    all.extend(PETRAK2025.iter().map(Petrak2025Fabric::fabric));
    all
}

/// The fabric named `name`, if the library has it.
pub fn find(name: &str) -> Option<LibraryFabric> {
    library().into_iter().find(|f| f.name == name)
}

/// Every name, in library order.
pub fn names() -> Vec<String> {
    library().into_iter().map(|f| f.name).collect()
}
