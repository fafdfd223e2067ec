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
  /** "u16-zigzag-delta-planes-zlib": q per frame, minus the previous frame's
   * (wrapping), zigzag-coded, split into a low-byte plane then a high-byte
   * plane for all frames, zlib-compressed. */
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

/** Base64 → inflate → undo the zigzag deltas: q of every frame. Self-contained
 * (only globals), as its source is also the body of the decoding worker. */
async function decodeQuantised(b64: string, particles: number, count: number): Promise<Uint16Array> {
  const fromBase64 = (Uint8Array as unknown as { fromBase64?: (s: string) => Uint8Array<ArrayBuffer> }).fromBase64;
  const deflated: BodyInit =
    typeof fromBase64 === "function" ? fromBase64(b64) : await (await fetch("data:application/octet-stream;base64," + b64)).blob();
  const body = new Response(deflated).body;
  if (!body) throw new Error("frames: empty data");
  const raw = new Uint8Array(await new Response(body.pipeThrough(new DecompressionStream("deflate"))).arrayBuffer());
  const per = 3 * particles;
  const total = per * count;
  if (raw.length !== 2 * total) throw new Error(`frames: expected ${2 * total} bytes, found ${raw.length}`);
  const q = new Uint16Array(total);
  // Frame 0 is its own delta; each later one adds to the previous frame
  // (Uint16Array stores wrap, as the writer's wrapping_sub).
  for (let k = 0; k < per; k++) {
    const z = raw[k] | (raw[total + k] << 8);
    q[k] = (z >>> 1) ^ -(z & 1);
  }
  for (let k = per; k < total; k++) {
    const z = raw[k] | (raw[total + k] << 8);
    q[k] = q[k - per] + ((z >>> 1) ^ -(z & 1));
  }
  return q;
}

/** Decodes in a worker (off the main thread, which meanwhile builds and
 * draws the final state); here where no worker can be started. */
function decodeInWorker(f: FramesData): Promise<Uint16Array> {
  const source =
    `const decode = ${decodeQuantised.toString()};\n` +
    `onmessage = async (e) => { try { const q = await decode(e.data.data, e.data.particles, e.data.count); postMessage({ q }, [q.buffer]); }` +
    ` catch (err) { postMessage({ error: String(err && err.message || err) }); } };`;
  const url = URL.createObjectURL(new Blob([source], { type: "text/javascript" }));
  return new Promise<Uint16Array>((resolve, reject) => {
    let worker: Worker;
    try {
      worker = new Worker(url);
    } catch {
      URL.revokeObjectURL(url);
      reject(new Error("no worker"));
      return;
    }
    const done = () => { worker.terminate(); URL.revokeObjectURL(url); };
    worker.onmessage = (e: MessageEvent<{ q?: Uint16Array; error?: string }>) => {
      done();
      if (e.data.q) resolve(e.data.q);
      else reject(new Error(e.data.error ?? "frames: the decoding worker failed"));
    };
    worker.onerror = (e) => { e.preventDefault(); done(); reject(new Error("no worker")); };
    worker.postMessage({ data: f.data, particles: f.particles, count: f.count });
  });
}

export async function decodeFrames(f: FramesData): Promise<Frames> {
  if (f.encoding !== "u16-zigzag-delta-planes-zlib") {
    throw new Error(`unknown frame encoding ${f.encoding}`);
  }
  let q: Uint16Array;
  try {
    q = await decodeInWorker(f);
  } catch (e) {
    // A worker that could not start (or failed to load); decoding errors are the data's.
    if (!(e instanceof Error && e.message === "no worker")) throw e;
    q = await decodeQuantised(f.data, f.particles, f.count);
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
