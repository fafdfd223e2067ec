// A coarser triangle list over the same particles, drawn while a recording
// plays: a software GL's cost per frame grows with the garment's triangles
// (docs/viewer.md), and motion hides the detail.
//
// Vertex clustering on the mesh's own connectivity: particles are taken in
// order, the boundary ones first, and each particle not yet in a cluster
// starts one with its untaken neighbours (its 1-ring). A triangle whose
// three particles fall in three different clusters becomes the triangle of
// the clusters' first particles; the others vanish. Connectivity, not
// distance, so folds and layers that touch are never merged, and the
// coarse triangles use the particles' own positions: no new vertices, the
// same position and normal buffers.

export interface Coarse {
  /** Particle indices, 3 per triangle. */
  index: Uint32Array;
  /** Per coarse triangle, a fine triangle it stands for (its colour). */
  source: Uint32Array;
}

export function coarsen(triangles: Uint32Array, n: number): Coarse {
  const t = triangles.length / 3;
  // Neighbours (compressed rows) and boundary particles (on an edge of a
  // single triangle).
  const degree = new Uint32Array(n + 1);
  for (let k = 0; k < 3 * t; k++) degree[triangles[k] + 1] += 2;
  for (let i = 0; i < n; i++) degree[i + 1] += degree[i];
  const fill = degree.slice(0, n);
  const neighbours = new Uint32Array(degree[n]);
  const edgeUses = new Map<number, number>();
  for (let f = 0; f < t; f++) {
    for (let e = 0; e < 3; e++) {
      const a = triangles[3 * f + e], b = triangles[3 * f + ((e + 1) % 3)];
      neighbours[fill[a]++] = b;
      neighbours[fill[b]++] = a;
      const key = Math.min(a, b) * n + Math.max(a, b);
      edgeUses.set(key, (edgeUses.get(key) ?? 0) + 1);
    }
  }
  const boundary = new Uint8Array(n);
  for (const [key, uses] of edgeUses) {
    if (uses === 1) {
      boundary[Math.floor(key / n)] = 1;
      boundary[key % n] = 1;
    }
  }
  const cluster = new Int32Array(n).fill(-1);
  for (const pass of [1, 0]) {
    for (let i = 0; i < n; i++) {
      if (cluster[i] >= 0 || boundary[i] !== pass) continue;
      cluster[i] = i;
      for (let k = degree[i]; k < degree[i + 1]; k++) {
        const j = neighbours[k];
        if (cluster[j] < 0) cluster[j] = i;
      }
    }
  }
  const index: number[] = [];
  const source: number[] = [];
  // A triangle of clusters once (exact integer keys up to n = 2·10⁵).
  const seen = new Set<number | string>();
  const exact = n <= 200000;
  for (let f = 0; f < t; f++) {
    const a = cluster[triangles[3 * f]], b = cluster[triangles[3 * f + 1]], c = cluster[triangles[3 * f + 2]];
    if (a === b || b === c || a === c) continue;
    const lo = Math.min(a, b, c), hi = Math.max(a, b, c), mid = a + b + c - lo - hi;
    const key = exact ? (lo * n + mid) * n + hi : `${lo},${mid},${hi}`;
    if (seen.has(key)) continue;
    seen.add(key);
    index.push(a, b, c);
    source.push(f);
  }
  return { index: Uint32Array.from(index), source: Uint32Array.from(source) };
}
