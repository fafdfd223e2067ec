//! The validation scenes (docs/fabrics.md, "Validation"): the engine's
//! static drapes against analytical and measured references, and the same
//! drape at 5, 10 and 20 mm spacing. Runtimes on the 2-core VM are in
//! docs/fabrics.md.

use muslin_core::library::{self, PETRAK2025};
use muslin_formats::validate::{
    self, CANTILEVER_TOLERANCE, CUSICK_ORDER_MIN, SAG_TOLERANCE, STRIP_WIDTH,
};

fn fabric(name: &str) -> muslin_core::Fabric {
    library::find(name).unwrap().fabric
}

/// ASTM D1388: the simulated bending length of the standard 25 mm strip is
/// within 10 % of `(B / (w g))^(1/3)` (the gate), and in fact within
/// 3 %: at 2.5 mm it reads −0.6 % (gray interlock), docs/fabrics.md. It read
/// 9–14 % short before the bending energy charged saddles and free edges,
/// and the clamp line was taken half a spacing behind the last pinned row.
#[test]
fn cantilever_bending_length_within_10_percent() {
    for name in ["wang2011/gray-interlock", "wang2011/royal-target"] {
        let r = validate::cantilever(&fabric(name), 0.0025, STRIP_WIDTH, 0.0).unwrap();
        let error = (r.bending_length_m - r.reference_m) / r.reference_m;
        println!(
            "{name}: c = {:.2} mm, reference {:.2} mm, {:+.1} %",
            r.bending_length_m * 1e3,
            r.reference_m * 1e3,
            100.0 * error
        );
        assert!(error.abs() <= CANTILEVER_TOLERANCE, "{name}: {error:+.3}");
        assert!(error.abs() <= 0.03, "{name}: {error:+.3} (was within 1 %)");
    }
}

/// The cantilever measures what it should: the bending length grows as
/// B^(1/3) — doubling B lengthens the simulated c by 2^(1/3) = 1.26 within
/// 3 %, whatever the engine's offset from the reference.
#[test]
fn cantilever_bending_length_scales_as_the_cube_root_of_rigidity() {
    let base = fabric("wang2011/royal-target");
    let stiffer = muslin_core::Fabric {
        bending: 2.0 * base.bending,
        ..base.clone()
    };
    let a = validate::cantilever(&base, 0.0025, STRIP_WIDTH, 0.0).unwrap();
    let b = validate::cantilever(&stiffer, 0.0025, STRIP_WIDTH, 0.0).unwrap();
    let ratio = b.bending_length_m / a.bending_length_m;
    println!(
        "c {:.2} → {:.2} mm, ratio {ratio:.4}",
        a.bending_length_m * 1e3,
        b.bending_length_m * 1e3
    );
    assert!((ratio / 2f64.cbrt() - 1.0).abs() < 0.03, "ratio {ratio}");
}

/// The hanging sheet's mid-span sag is Irvine's elastic catenary within
/// 1 % (measured: 0.04 %), on a soft knit and two stiff wovens.
#[test]
fn hanging_sheet_sag_matches_the_elastic_catenary() {
    for name in [
        "wang2011/gray-interlock",
        "wang2011/royal-target",
        "wang2011/11oz-black-denim",
    ] {
        let r = validate::hanging_sheet(&fabric(name), 0.01).unwrap();
        let error = (r.sag_m - r.reference_m) / r.reference_m;
        println!(
            "{name}: sag {:.4} m, catenary {:.4} m, {:+.3} %",
            r.sag_m,
            r.reference_m,
            100.0 * error
        );
        assert!(r.settled, "{name} did not settle");
        assert!(error.abs() < SAG_TOLERANCE, "{name}: {error:+.4}");
    }
}

/// The grain line turns the fabric: navy sparkle sweat stretches 3.8×
/// more easily along the weft (6.5 vs 25.0 N/m); cut along the weft
/// (grain_angle 90°) the strip sags as the weft's catenary, along the warp
/// as the warp's, and the two differ.
#[test]
fn grain_line_selects_warp_or_weft_stiffness() {
    let f = fabric("wang2011/navy-sparkle-sweat");
    let warp = validate::hanging_sheet_on_grain(&f, 0.01, false).unwrap();
    let weft = validate::hanging_sheet_on_grain(&f, 0.01, true).unwrap();
    println!(
        "warp: sag {:.4} (catenary {:.4}); weft: sag {:.4} (catenary {:.4}) m",
        warp.sag_m, warp.reference_m, weft.sag_m, weft.reference_m
    );
    for r in [&warp, &weft] {
        assert!(r.settled);
        assert!(
            (r.sag_m / r.reference_m - 1.0).abs() < SAG_TOLERANCE,
            "{r:?}"
        );
    }
    assert!(weft.sag_m > warp.sag_m + 0.005, "{warp:?} {weft:?}");
}

/// Resolution independence: the same fabric at 5, 10 and 20 mm gives the
/// same drape. Stated tolerances: 1 % for the hanging sheet's sag
/// (stretch-dominated), 10 % for the tip drop of a leather sheet clamped
/// along one edge (bending-dominated: at 20 mm its 10 cm overhang is five
/// particles; measured +7.7 % at 20 mm, +3.0 % at 10 mm against 5 mm).
#[test]
fn same_drape_at_5_10_and_20_mm() {
    let interlock = fabric("wang2011/gray-interlock");
    let sags: Vec<f64> = [0.005, 0.01, 0.02]
        .iter()
        .map(|&h| validate::hanging_sheet(&interlock, h).unwrap().sag_m)
        .collect();
    let leather = fabric("leather");
    let drops: Vec<f64> = [0.005, 0.01, 0.02]
        .iter()
        .map(|&h| {
            let r = validate::clamped_sheet(&leather, h, 0.1, 0.2).unwrap();
            assert!(r.settled);
            r.tip_drop_m
        })
        .collect();
    println!("sag {sags:?} m; tip drop {drops:?} m");
    for k in 1..3 {
        assert!((sags[k] / sags[0] - 1.0).abs() < 0.01, "sag {sags:?}");
        assert!(
            (drops[k] / drops[0] - 1.0).abs() < 0.10,
            "tip drop {drops:?}"
        );
    }
}

/// Cusick drape (30 cm on 18 cm): the drape coefficient rises with the
/// bending length across fabrics far apart (silk 1.2 cm and jersey 1.4 cm,
/// then cotton 2.1 cm, then leather 3.3 cm), every one has nodes, and none
/// is outside 0–100 %. Silk and jersey are too close in bending length for
/// their order to be bending's: the knit's soft shear drapes it lower
/// (10 mm: silk 29.5 %, jersey 27.5 %), so only the next two steps count.
#[test]
fn cusick_drape_rises_with_bending_length() {
    let mut last = f64::NEG_INFINITY;
    for group in [&["silk", "jersey"][..], &["cotton"], &["leather"]] {
        let before = last;
        for name in group {
            let r = validate::cusick(&fabric(name), 0.01).unwrap();
            println!(
                "{name}: DC {:.1} %, {} nodes",
                r.drape_coefficient_pct, r.nodes
            );
            assert!(r.settled, "{name} did not settle");
            assert!((0.0..=100.0).contains(&r.drape_coefficient_pct));
            assert!(r.nodes >= 3, "{name}: {} nodes", r.nodes);
            assert!(
                r.drape_coefficient_pct > before,
                "{name} drapes less than a fabric of much shorter bending length"
            );
            last = last.max(r.drape_coefficient_pct);
        }
    }
}

/// Cusick drape on Petrak et al. 2025's six fabrics at 2.5 mm (11 510
/// particles): the simulated drape coefficients in the measured order
/// (Spearman ρ ≥ 0.8). Passes: ρ 0.83 (DC 19–36 % against 22–55 %
/// measured). At 5 mm ρ is 0.54 and at 10 mm −0.43: the coarse meshes
/// drape the fabrics of stiff shear too little (M2: 36.6 / 34.1 / 19.3 % at
/// 10 / 5 / 2.5 mm), docs/fabrics.md.
#[test]
#[ignore = "slow: about 25 minutes on 2 cores (six discs at 2.5 mm); run with --include-ignored"]
fn cusick_drape_order_matches_petrak2025() {
    // The spacing `muslin validate` runs the discs at.
    let spacing = validate::ValidationPlan::full().cusick_spacing;
    let (mut simulated, mut measured) = (Vec::new(), Vec::new());
    for p in &PETRAK2025 {
        let r = validate::cusick(&p.fabric().fabric, spacing).unwrap();
        println!(
            "{}: DC {:.1} % (measured {:.1} %), {} nodes",
            p.id, r.drape_coefficient_pct, p.drape_measured_pct, r.nodes
        );
        simulated.push(r.drape_coefficient_pct);
        measured.push(p.drape_measured_pct);
    }
    let rho = validate::spearman(&simulated, &measured);
    println!("Spearman {rho:.3}");
    assert!(rho >= CUSICK_ORDER_MIN, "rho {rho}");
}
