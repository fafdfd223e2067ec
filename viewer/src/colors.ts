// Colours: fabric per piece, and the sequential map of the strain and
// contact modes (blue → cyan → green → yellow → red).

export const BODY = 0x9a9a9a;
export const SEAM_FABRIC: [number, number, number] = [0.85, 0.83, 0.78];
export const SEAM_CLOSED = 0x1f9d3a;
export const SEAM_OPEN = 0xe02020;

/** Piece colours (linear-ish RGB in 0..1); the first is a clear blue. */
export const PIECES: [number, number, number][] = [
  [0.16, 0.36, 0.85],
  [0.86, 0.4, 0.16],
  [0.18, 0.66, 0.38],
  [0.62, 0.22, 0.66],
  [0.85, 0.7, 0.12],
  [0.12, 0.62, 0.7],
  [0.78, 0.2, 0.33],
  [0.45, 0.35, 0.2],
];

const STOPS: [number, number, number][] = [
  [0.17, 0.24, 0.6],
  [0.18, 0.62, 0.82],
  [0.42, 0.75, 0.29],
  [0.95, 0.76, 0.18],
  [0.84, 0.19, 0.12],
];

/** The map's colour at t in [0, 1] (clamped) into out[o..o+3]. */
export function ramp(t: number, out: Float32Array | number[], o: number): void {
  const x = Math.min(1, Math.max(0, t)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  const a = STOPS[i];
  const b = STOPS[i + 1];
  out[o] = a[0] + (b[0] - a[0]) * f;
  out[o + 1] = a[1] + (b[1] - a[1]) * f;
  out[o + 2] = a[2] + (b[2] - a[2]) * f;
}

/** CSS gradient of the map, bottom (0) to top (1). */
export function rampCss(): string {
  const stops = STOPS.map((c, i) => {
    const [r, g, b] = c.map((v) => Math.round(v * 255));
    return `rgb(${r},${g},${b}) ${((i / (STOPS.length - 1)) * 100).toFixed(0)}%`;
  });
  return `linear-gradient(to top, ${stops.join(", ")})`;
}

/** A "nice" upper bound ≥ v: 1, 2 or 5 × 10^k. */
export function niceCeil(v: number): number {
  if (!(v > 0)) return 1;
  const e = Math.pow(10, Math.floor(Math.log10(v)));
  for (const m of [1, 2, 5, 10]) if (m * e >= v * 0.999) return m * e;
  return 10 * e;
}
