//! Colours, the same as the viewer's (viewer/src/colors.ts): linear RGB in
//! [0, 1], turned into sRGB bytes when a picture is encoded.

/// Objects: a neutral grey.
pub const BODY: [f32; 3] = [0.32, 0.32, 0.32];
/// Cloth without a value in the map (no contact): cream.
pub const NEUTRAL: [f32; 3] = [0.85, 0.83, 0.78];
/// Background, as sRGB bytes.
pub const BACKGROUND: [u8; 3] = [233, 233, 230];

/// Piece colours; the first is a clear blue.
pub const PIECES: [[f32; 3]; 8] = [
    [0.16, 0.36, 0.85],
    [0.86, 0.4, 0.16],
    [0.18, 0.66, 0.38],
    [0.62, 0.22, 0.66],
    [0.85, 0.7, 0.12],
    [0.12, 0.62, 0.7],
    [0.78, 0.2, 0.33],
    [0.45, 0.35, 0.2],
];

const STOPS: [[f32; 3]; 5] = [
    [0.17, 0.24, 0.6],
    [0.18, 0.62, 0.82],
    [0.42, 0.75, 0.29],
    [0.95, 0.76, 0.18],
    [0.84, 0.19, 0.12],
];

/// The map's colour at `t` in [0, 1] (clamped): blue, cyan, green, yellow, red.
pub fn ramp(t: f32) -> [f32; 3] {
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * f)
}

/// A "nice" upper bound ≥ v: 1, 2 or 5 × 10^k.
pub fn nice_ceil(v: f32) -> f32 {
    if v.is_nan() || v <= 0.0 {
        return 1.0;
    }
    let e = 10f32.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|&c| c >= v * 0.999)
        .unwrap_or(10.0 * e)
}

/// The 98th percentile of `values`, at least `floor`, rounded up by
/// [`nice_ceil`]: the top of a map's scale (as the viewer's).
pub fn scale_of(values: &[f32], floor: f32) -> f32 {
    let mut sorted: Vec<f32> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f32::total_cmp);
    let p98 = sorted
        .get((0.98 * sorted.len().saturating_sub(1) as f32) as usize)
        .copied()
        .unwrap_or(0.0);
    nice_ceil(p98.max(floor))
}

/// Linear [0, 1] to an sRGB byte.
pub fn srgb_byte(linear: f32) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}
