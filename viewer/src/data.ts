// The run data the CLI embeds in the page (`<script type="application/json"
// id="muslin-data">`), format "muslin-viewer-1"; docs/viewer.md describes it.
// Arrays are base64 of little-endian typed arrays.

export interface PieceInfo {
  name: string;
  /** [first, end) triangle indices of the piece. */
  triangles: [number, number];
  particles: [number, number];
}

export interface Seam {
  name: string;
  length_m?: number;
  gap_m?: number;
  closed?: boolean;
  /** Optional particle pairs [a, b, a, b, ...] joined by the seam, for drawing it. */
  particles?: number[];
}

export interface FramesData {
  count: number;
  particles: number;
  steps: number[];
  times_s: number[];
  /** Position = origin + q * quantum, per axis [m]; q is a u16. */
  origin: [number, number, number];
  quantum: [number, number, number];
  /** "u16-zigzag-delta2-planes-zlib": q per frame minus its prediction
   * from the two frames before, 2·q[f-1] − q[f-2] (frame 1: q[0]; frame 0:
   * 0), wrapping, zigzag-coded, split into a low-byte plane then a
   * high-byte plane for all frames, zlib-compressed. */
  encoding: string;
  data: string;
}

export interface RunData {
  format: string;
  cloth: {
    /** Final positions [m], Float32 × 3N. */
    positions: string;
    /** Uint32 × 3T. */
    triangles: string;
    pieces: PieceInfo[];
    /** Rest lengths of each triangle's edges (v0v1, v1v2, v2v0) [m], Float32 × 3T. */
    rest_edges: string | null;
    /** Contact pressure on each particle in the final state [Pa], Float32 × N. */
    contact_pressure: string | null;
  };
  object: { positions: string; triangles: string; groups: { name: string; triangles: [number, number] }[] } | null;
  frames: FramesData | null;
  seams: Seam[] | null;
  report: Record<string, unknown>;
}

/** The bytes of a base64 string: `Uint8Array.fromBase64` where the browser
 * has it (Chromium 140+, Firefox 133+, Safari 18.2+), else through fetch of
 * a data: URL (slower, still native). */
export async function bytes(b64: string): Promise<ArrayBuffer> {
  const fromBase64 = (Uint8Array as unknown as { fromBase64?: (s: string) => Uint8Array }).fromBase64;
  if (typeof fromBase64 === "function") return fromBase64(b64).buffer as ArrayBuffer;
  return (await fetch("data:application/octet-stream;base64," + b64)).arrayBuffer();
}

export async function float32(b64: string): Promise<Float32Array> {
  return new Float32Array(await bytes(b64));
}

export async function uint32(b64: string): Promise<Uint32Array> {
  return new Uint32Array(await bytes(b64));
}

/** Decoded frames: quantised positions of every frame, Uint16 × (count·3N). */
export interface Frames {
  count: number;
  particles: number;
  steps: number[];
  times: number[];
  origin: [number, number, number];
  quantum: [number, number, number];
  q: Uint16Array;
}

/** Lets the page handle input and draw between slices of decoding. */
function yieldToPage(): Promise<void> {
  const scheduler = (globalThis as { scheduler?: { yield?: () => Promise<void> } }).scheduler;
  if (scheduler?.yield) return scheduler.yield();
  return new Promise((resolve) => {
    const channel = new MessageChannel();
    channel.port1.onmessage = () => resolve();
    channel.port2.postMessage(null);
  });
}

/** Base64 → inflate (streamed, DecompressionStream) → undo the zigzag
 * residuals, a slice of frames at a time (the page stays responsive; the
 * viewer starts this after the first drawn scene). */
export async function decodeFrames(f: FramesData): Promise<Frames> {
  if (f.encoding !== "u16-zigzag-delta2-planes-zlib") {
    throw new Error(`unknown frame encoding ${f.encoding}`);
  }
  const deflated = new Uint8Array(await bytes(f.data));
  const body = new Response(deflated).body;
  if (!body) throw new Error("frames: empty data");
  const raw = new Uint8Array(await new Response(body.pipeThrough(new DecompressionStream("deflate"))).arrayBuffer());
  const per = 3 * f.particles;
  const total = per * f.count;
  if (raw.length !== 2 * total) throw new Error(`frames: expected ${2 * total} bytes, found ${raw.length}`);
  const q = new Uint16Array(total);
  // Residual + prediction (Uint16Array stores wrap, as the writer's
  // wrapping arithmetic): frame 0 is predicted 0, frame 1 as frame 0,
  // later ones as 2·q[f-1] − q[f-2].
  const slice = Math.max(1, Math.floor(2e6 / Math.max(1, per)));
  for (let frame = 0; frame < f.count; frame++) {
    if (frame % slice === slice - 1) await yieldToPage();
    const start = frame * per, end = start + per;
    if (frame === 0) {
      for (let k = start; k < end; k++) {
        const z = raw[k] | (raw[total + k] << 8);
        q[k] = (z >>> 1) ^ -(z & 1);
      }
    } else if (frame === 1) {
      for (let k = start; k < end; k++) {
        const z = raw[k] | (raw[total + k] << 8);
        q[k] = q[k - per] + ((z >>> 1) ^ -(z & 1));
      }
    } else {
      for (let k = start; k < end; k++) {
        const z = raw[k] | (raw[total + k] << 8);
        q[k] = 2 * q[k - per] - q[k - 2 * per] + ((z >>> 1) ^ -(z & 1));
      }
    }
  }
  return { count: f.count, particles: f.particles, steps: f.steps, times: f.times_s, origin: f.origin, quantum: f.quantum, q };
}

/** Positions [m] of frame `i` into `out` (Float32 × 3N). */
export function framePositions(frames: Frames, i: number, out: Float32Array): void {
  const per = 3 * frames.particles;
  const base = i * per;
  const [ox, oy, oz] = frames.origin;
  const [sx, sy, sz] = frames.quantum;
  const q = frames.q;
  for (let k = 0; k < per; k += 3) {
    out[k] = ox + q[base + k] * sx;
    out[k + 1] = oy + q[base + k + 1] * sy;
    out[k + 2] = oz + q[base + k + 2] * sz;
  }
}
