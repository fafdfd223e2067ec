// The muslin viewer: the object (grey) and the garment of one run, orbit /
// zoom / pan, Front / Side / Back, playback of the recorded frames, and the
// colour modes fabric, strain, contact and seams. The test and benchmark
// hooks are `window.muslin` and `window.muslinReady` (docs/viewer.md).

import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { BODY, PIECES, SEAM_CLOSED, SEAM_FABRIC, SEAM_OPEN, niceCeil, ramp, rampCss } from "./colors";
import { decodeFrames, float32, framePositions, uint32, type Frames, type RunData, type Seam } from "./data";
import { coarsen } from "./coarse";

type Mode = "fabric" | "strain" | "contact" | "seams";
type View = "front" | "side" | "back";
const MODES: Mode[] = ["fabric", "strain", "contact", "seams"];
const VIEWS: View[] = ["front", "side", "back"];

declare global {
  interface Window {
    muslin?: Api;
    muslinReady?: boolean;
    /** Milliseconds from navigation start to the first rendered scene. */
    muslinLoadMs?: number;
    /** Milliseconds from navigation start to the recorded frames decoded (playable). */
    muslinFramesMs?: number;
  }
}

interface Api {
  setMode(mode: Mode): void;
  setView(view: View): void;
  setFrame(i: number): void;
  frameCount(): number;
  play(): void;
  pause(): void;
  /** Screen box of the garment in CSS pixels of the page, and of the canvas. */
  garmentBox(): { x0: number; y0: number; x1: number; y1: number; canvas: DOMRect };
  /** Plays one recorded frame per displayed frame for `seconds`; the display rate. */
  benchPlay(seconds: number): Promise<{ fps: number; shown: number }>;
  /** Which garment mesh is drawn: the full one, the coarse one, or "auto"
   * (coarse while playing a recording of more than 20 000 triangles);
   * returns the triangle counts. */
  detail(level: Detail): { full: number; coarse: number; auto: boolean };
}

type Detail = "full" | "coarse" | "auto";

const $ = (id: string) => document.getElementById(id) as HTMLElement;

function fmt(v: unknown, digits = 3): string {
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : v.toFixed(digits);
  if (v === null || v === undefined) return "—";
  return String(v);
}

function esc(s: string): string {
  return s.replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c] as string);
}

/** Whether WebGL runs on a software rasterizer (by the unmasked renderer
 * name, where the browser gives it). */
function softwareGl(): boolean {
  try {
    const gl = document.createElement("canvas").getContext("webgl2");
    if (!gl) return false;
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension("WEBGL_lose_context")?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software|basic render/i.test(name);
  } catch {
    return false;
  }
}

async function main(): Promise<void> {
  const raw = ($("muslin-data").textContent ?? "null").trim();
  const data = JSON.parse(raw) as RunData | null;
  if (!data) {
    $("panel").innerHTML =
      "<h2>muslin viewer</h2><p>No run data: this is the empty viewer page. Every muslin run writes DIR/index.html with its data.</p>";
    window.muslinReady = true;
    return;
  }
  // The frames (the bulk of a large run) are decoded after the final state
  // is drawn; the timeline waits for them.
  let frames: Frames | null = null;
  const [finalPositions, triangles] = await Promise.all([float32(data.cloth.positions), uint32(data.cloth.triangles)]);
  const restEdges = data.cloth.rest_edges ? await float32(data.cloth.rest_edges) : null;
  const pressure = data.cloth.contact_pressure ? await float32(data.cloth.contact_pressure) : null;
  const n = finalPositions.length / 3;
  const t = triangles.length / 3;

  // Timeline: the recorded frames, then the final state.
  const report = data.report ?? {};
  const finalStep = typeof report.steps === "number" ? report.steps : null;
  const frameCount = (data.frames?.count ?? 0) + 1;
  const isFinal = (i: number) => i === frameCount - 1;

  // --- scene -------------------------------------------------------------
  const stage = $("stage");
  // Multisampling and extra pixels cost most where the GL is software
  // (SwiftShader, llvmpipe: the demo plays at 5 fps with 4× MSAA there and
  // at 8 without): there, and for large recordings, none; software GL
  // draws at 1 device pixel per CSS pixel.
  const software = softwareGl();
  const triangleCount = data.cloth.triangles.length * 0.1875;
  const renderer = new THREE.WebGLRenderer({ antialias: triangleCount < 40000 && !software, preserveDrawingBuffer: true });
  renderer.setPixelRatio(software ? 1 : Math.min(2, window.devicePixelRatio || 1));
  stage.prepend(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe9e9e6);
  const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
  scene.add(camera);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 1.4));
  const headlight = new THREE.DirectionalLight(0xffffff, 1.6);
  headlight.position.set(0.3, 0.6, 1);
  camera.add(headlight);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;

  const bounds = new THREE.Box3();
  // While the coarse garment is drawn the body's depth is pushed back a
  // little: the coarse chords cut under cloth resting a thickness off the
  // body (on the demo's skirt, at 1 × 120 most of the body showing through
  // was gone).
  const bodyMaterial = new THREE.MeshLambertMaterial({ color: BODY, side: THREE.DoubleSide, polygonOffsetFactor: 1, polygonOffsetUnits: 120 });
  if (data.object) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(await float32(data.object.positions), 3));
    geometry.setIndex(new THREE.BufferAttribute(await uint32(data.object.triangles), 1));
    geometry.computeVertexNormals();
    geometry.computeBoundingBox();
    bounds.union(geometry.boundingBox as THREE.Box3);
    const body = new THREE.Mesh(geometry, bodyMaterial);
    scene.add(body);
  }

  // The garment: indexed, a vertex per particle, so a frame uploads 2 × 3N
  // floats (positions, smooth area-weighted normals). Colours stay one per
  // face: a `flat` varying takes the face's last (provoking) vertex, so
  // each face is given a last vertex of its own, one of its particles not
  // yet taken by another face, else a copy of a particle (appended after
  // the N particles, moved with it).
  const index = new Uint32Array(3 * t);
  const lastVertex = new Uint32Array(t);
  const taken = new Uint8Array(n);
  const copies: number[] = [];
  for (let f = 0; f < t; f++) {
    const a = triangles[3 * f], b = triangles[3 * f + 1], c = triangles[3 * f + 2];
    let order: [number, number, number];
    if (!taken[c]) order = [a, b, c];
    else if (!taken[a]) order = [b, c, a];
    else if (!taken[b]) order = [c, a, b];
    else {
      copies.push(c);
      order = [a, b, n + copies.length - 1];
    }
    if (order[2] < n) taken[order[2]] = 1;
    index.set(order, 3 * f);
    lastVertex[f] = order[2];
  }
  // The coarse mesh drawn while playing (coarse.ts): its faces' colours go
  // on last vertices of their own where a particle is free (no full face's
  // last vertex, no other coarse face's), else they show a neighbour's.
  const coarse = coarsen(triangles, n);
  const coarseT = coarse.index.length / 3;
  const coarseLast = new Int32Array(coarseT).fill(-1);
  {
    const used = new Uint8Array(n);
    for (let f = 0; f < t; f++) if (lastVertex[f] < n) used[lastVertex[f]] = 1;
    const ci = coarse.index;
    for (let f = 0; f < coarseT; f++) {
      const a = ci[3 * f], b = ci[3 * f + 1], c = ci[3 * f + 2];
      const free = [c, a, b].findIndex((v) => !used[v]);
      if (free < 0) continue;
      const order = [[a, b, c], [b, c, a], [c, a, b]][free];
      ci.set(order, 3 * f);
      used[order[2]] = 1;
      coarseLast[f] = order[2];
    }
  }
  const copyOf = Uint32Array.from(copies);
  const m = n + copyOf.length;
  const vertexPositions = new Float32Array(3 * m);
  const vertexNormals = new Float32Array(3 * m);
  const vertexColors = new Float32Array(3 * m);
  /** Positions of the particles (the first 3N floats of the vertex positions). */
  const current = vertexPositions.subarray(0, 3 * n);
  current.set(finalPositions);
  const clothGeometry = new THREE.BufferGeometry();
  const positionAttr = new THREE.BufferAttribute(vertexPositions, 3);
  const normalAttr = new THREE.BufferAttribute(vertexNormals, 3);
  const colorAttr = new THREE.BufferAttribute(vertexColors, 3);
  for (const a of [positionAttr, normalAttr, colorAttr]) a.setUsage(THREE.DynamicDrawUsage);
  clothGeometry.setAttribute("position", positionAttr);
  clothGeometry.setAttribute("normal", normalAttr);
  clothGeometry.setAttribute("color", colorAttr);
  clothGeometry.setIndex(new THREE.BufferAttribute(index, 1));
  const clothMaterial = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
  clothMaterial.onBeforeCompile = (shader) => {
    const flat = "#ifdef USE_COLOR\nflat varying vec3 vColor;\n#endif";
    shader.vertexShader = shader.vertexShader.replace("#include <color_pars_vertex>", flat);
    shader.fragmentShader = shader.fragmentShader.replace("#include <color_pars_fragment>", flat);
  };
  clothMaterial.customProgramCacheKey = () => "muslin-flat-face-colours";
  const cloth = new THREE.Mesh(clothGeometry, clothMaterial);
  cloth.frustumCulled = false;
  scene.add(cloth);
  const coarseGeometry = new THREE.BufferGeometry();
  coarseGeometry.setAttribute("position", positionAttr);
  coarseGeometry.setAttribute("normal", normalAttr);
  coarseGeometry.setAttribute("color", colorAttr);
  coarseGeometry.setIndex(new THREE.BufferAttribute(coarse.index, 1));
  const coarseCloth = new THREE.Mesh(coarseGeometry, clothMaterial);
  coarseCloth.frustumCulled = false;
  coarseCloth.visible = false;
  scene.add(coarseCloth);
  // Worth it where the triangles are many and small (a coarse version of
  // a coarse mesh shows its chords: the demo's bust).
  const coarseWhilePlaying = t > 20000 && coarseT < 0.6 * t;
  let detail: Detail = "auto";
  for (let k = 0; k < 3 * n; k += 3) {
    bounds.min.set(Math.min(bounds.min.x, current[k]), Math.min(bounds.min.y, current[k + 1]), Math.min(bounds.min.z, current[k + 2]));
    bounds.max.set(Math.max(bounds.max.x, current[k]), Math.max(bounds.max.y, current[k + 1]), Math.max(bounds.max.z, current[k + 2]));
  }

  // Seams with particle pairs are drawn as lines, moved with the frames.
  const seams: Seam[] = Array.isArray(data.seams) ? data.seams : [];
  const seamLines = new THREE.Group();
  scene.add(seamLines);
  for (const seam of seams) {
    if (!seam.particles || seam.particles.length < 2) continue;
    const g = new THREE.BufferGeometry();
    const attr = new THREE.BufferAttribute(new Float32Array(seam.particles.length * 3), 3);
    attr.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute("position", attr);
    const color = seam.closed === false ? SEAM_OPEN : SEAM_CLOSED;
    const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color, depthTest: false }));
    lines.frustumCulled = false;
    lines.userData.particles = seam.particles;
    seamLines.add(lines);
  }
  function updateSeamLines(): void {
    for (const child of seamLines.children) {
      const attr = (child as THREE.LineSegments).geometry.getAttribute("position") as THREE.BufferAttribute;
      const pts = attr.array as Float32Array;
      (child.userData.particles as number[]).forEach((p, i) => pts.set(current.subarray(3 * p, 3 * p + 3), 3 * i));
      attr.needsUpdate = true;
    }
  }

  function updateGeometry(): void {
    const p = vertexPositions;
    const nrm = vertexNormals;
    nrm.fill(0, 0, 3 * n);
    for (let f = 0; f < 3 * t; f += 3) {
      const a = 3 * triangles[f], b = 3 * triangles[f + 1], c = 3 * triangles[f + 2];
      const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
      const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      nrm[a] += nx; nrm[a + 1] += ny; nrm[a + 2] += nz;
      nrm[b] += nx; nrm[b + 1] += ny; nrm[b + 2] += nz;
      nrm[c] += nx; nrm[c + 1] += ny; nrm[c + 2] += nz;
    }
    for (let k = 0; k < 3 * n; k += 3) {
      const l = Math.sqrt(nrm[k] * nrm[k] + nrm[k + 1] * nrm[k + 1] + nrm[k + 2] * nrm[k + 2]);
      const s = l > 0 ? 1 / l : 0;
      nrm[k] *= s;
      nrm[k + 1] *= s;
      nrm[k + 2] *= s;
    }
    for (let j = 0; j < copyOf.length; j++) {
      const v = 3 * (n + j), src = 3 * copyOf[j];
      p[v] = p[src]; p[v + 1] = p[src + 1]; p[v + 2] = p[src + 2];
      nrm[v] = nrm[src]; nrm[v + 1] = nrm[src + 1]; nrm[v + 2] = nrm[src + 2];
    }
    positionAttr.needsUpdate = true;
    normalAttr.needsUpdate = true;
    if (seamLines.visible && seamLines.children.length) updateSeamLines();
  }

  // --- colour modes ------------------------------------------------------
  const strain = new Float32Array(t);
  function computeStrain(p: Float32Array): void {
    if (!restEdges) return;
    for (let f = 0; f < t; f++) {
      let worst = -Infinity;
      for (let e = 0; e < 3; e++) {
        const a = 3 * triangles[3 * f + e], b = 3 * triangles[3 * f + ((e + 1) % 3)];
        const dx = p[b] - p[a], dy = p[b + 1] - p[a + 1], dz = p[b + 2] - p[a + 2];
        const l = Math.sqrt(dx * dx + dy * dy + dz * dz);
        const rest = restEdges[3 * f + e];
        if (rest > 0) worst = Math.max(worst, l / rest - 1);
      }
      strain[f] = worst === -Infinity ? 0 : worst;
    }
  }
  /** Upper end of a map: the 98th percentile, rounded up to 1, 2 or 5 × 10^k. */
  function scaleOf(values: Float32Array, floor: number): number {
    const sorted = Float32Array.from(values).sort();
    return niceCeil(Math.max(floor, sorted[Math.floor(0.98 * (sorted.length - 1))] ?? 0));
  }
  computeStrain(finalPositions);
  const strainScale = restEdges ? scaleOf(strain, 0.02) : 1;
  const facePressure = new Float32Array(t);
  if (pressure) {
    for (let f = 0; f < t; f++) {
      facePressure[f] = (pressure[triangles[3 * f]] + pressure[triangles[3 * f + 1]] + pressure[triangles[3 * f + 2]]) / 3;
    }
  }
  const pressureMax = pressure ? pressure.reduce((m, v) => Math.max(m, v), 0) : 0;
  const pressureScale = pressure ? scaleOf(facePressure.filter((v) => v > 0), 1e-3) : 1;

  const pieceOfFace = new Uint8Array(t);
  data.cloth.pieces.forEach((piece, i) => pieceOfFace.fill(i % PIECES.length, piece.triangles[0], piece.triangles[1]));

  let mode: Mode = "fabric";
  let frame = frameCount - 1;
  const faceColor = [0, 0, 0];
  function paint(): void {
    if (mode === "strain") computeStrain(current);
    for (let f = 0; f < t; f++) colourVertex(lastVertex[f], f);
    for (let f = 0; f < coarseT; f++) if (coarseLast[f] >= 0) colourVertex(coarseLast[f], coarse.source[f]);
    colorAttr.needsUpdate = true;
  }
  /** Vertex v takes full face f's colour in the current mode. */
  function colourVertex(v: number, f: number): void {
    colourOf(f);
    vertexColors.set(faceColor, 3 * v);
  }
  /** Face f's colour in the current mode, into `faceColor`. */
  function colourOf(f: number): void {
    if (mode === "fabric") {
      const c = PIECES[pieceOfFace[f]];
      faceColor[0] = c[0]; faceColor[1] = c[1]; faceColor[2] = c[2];
    } else if (mode === "strain") {
      if (restEdges) ramp(strain[f] / strainScale, faceColor, 0);
      else [faceColor[0], faceColor[1], faceColor[2]] = SEAM_FABRIC;
    } else if (mode === "contact") {
      if (pressure && facePressure[f] > 0) ramp(facePressure[f] / pressureScale, faceColor, 0);
      else [faceColor[0], faceColor[1], faceColor[2]] = SEAM_FABRIC;
    } else {
      [faceColor[0], faceColor[1], faceColor[2]] = SEAM_FABRIC;
    }
  }

  function updateLegend(): void {
    const legend = $("legend");
    const note = $("note");
    let notes: string[] = [];
    legend.hidden = true;
    const showLegend = (title: string, labels: string[]) => {
      legend.hidden = false;
      legend.innerHTML =
        `<div class="title">${esc(title)}</div><div class="bar" style="background:${rampCss()}"></div>` +
        `<div class="labels">${labels.map((l) => `<span>${esc(l)}</span>`).join("")}</div>`;
    };
    if (mode === "strain") {
      if (restEdges) {
        const pct = strainScale * 100;
        showLegend("stretch [%]", [`≥ ${fmt(pct, 0)}`, fmt(pct * 0.75, 1), fmt(pct / 2, 1), fmt(pct / 4, 1), "≤ 0"]);
      } else notes.push("no rest lengths in this run's data: no strain map");
    } else if (mode === "contact") {
      if (pressure) {
        showLegend("contact pressure [Pa]", [`≥ ${fmt(pressureScale, 2)}`, fmt(pressureScale * 0.75, 2), fmt(pressureScale / 2, 2), fmt(pressureScale / 4, 2), "> 0"]);
        if (!isFinal(frame)) notes.push("contact pressure of the final state");
        notes.push(`largest ${fmt(pressureMax, 2)} Pa; cream: no contact`);
      } else notes.push("no contact forces in this run's data");
    } else if (mode === "seams") {
      if (!seams.length) notes.push("no seams in this run");
      else {
        const open = seams.filter((s) => s.closed === false);
        notes.push(`${seams.length} seams, ${open.length} open` + open.map((s) => `; ${s.name}: gap ${fmt((s.gap_m ?? 0) * 1000, 1)} mm`).join(""));
      }
    }
    note.style.display = notes.length ? "block" : "none";
    note.textContent = notes.join(" · ");
  }

  // --- frames ------------------------------------------------------------
  const scrub = $("scrub") as HTMLInputElement;
  const label = $("frame-label");
  /** A recorded frame asked for (setFrame, play) before the frames were decoded. */
  let wanted: { frame: number; play: boolean } | null = null;
  function showFrame(i: number): void {
    const next = Math.max(0, Math.min(frameCount - 1, Math.round(i)));
    if (!frames && !isFinal(next)) {
      wanted = { frame: next, play: false };
      return;
    }
    const wasFinal = isFinal(frame);
    frame = next;
    if (frames && !isFinal(frame)) framePositions(frames, frame, current);
    else current.set(finalPositions);
    updateGeometry();
    // Strain changes with the frame; contact (of the final state) and the
    // other modes' colours do not.
    if (mode === "strain") paint();
    if (mode === "contact" && wasFinal !== isFinal(frame)) updateLegend();
    scrub.value = String(frame);
    if (frames && !isFinal(frame)) {
      label.textContent = `frame ${frame + 1}/${frames.count}, step ${frames.steps[frame]}, ${frames.times[frame].toFixed(3)} s`;
    } else {
      label.textContent = `final state${finalStep !== null ? `, step ${finalStep}` : ""}`;
    }
    requestRender();
  }
  if (data.frames) {
    $("timeline").hidden = false;
    scrub.max = String(frameCount - 1);
    scrub.addEventListener("input", () => {
      pause();
      showFrame(Number(scrub.value));
    });
  }
  let playing = false;
  let playStart = 0;
  let playFrom = 0;
  const playButton = $("play");
  function timeOf(i: number): number {
    if (!frames) return 0;
    if (!isFinal(i)) return frames.times[i];
    return typeof report.simulated_time_s === "number" ? report.simulated_time_s : frames.times[frames.count - 1];
  }
  function play(): void {
    if (!frames) {
      if (frameCount > 1) wanted = { frame: wanted?.frame ?? 0, play: true };
      return;
    }
    if (isFinal(frame)) showFrame(0);
    playing = true;
    playStart = performance.now();
    playFrom = timeOf(frame);
    playButton.textContent = "Pause";
    requestRender();
  }
  function pause(): void {
    playing = false;
    if (wanted) wanted.play = false;
    playButton.textContent = "Play";
    requestRender(); // the full mesh again
  }
  playButton.addEventListener("click", () => (playing ? pause() : play()));

  // --- views and rendering -------------------------------------------------
  const center = bounds.getCenter(new THREE.Vector3());
  const radius = Math.max(0.05, bounds.getSize(new THREE.Vector3()).length() / 2);
  function setView(view: View): void {
    const d = (radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2))) * 0.95;
    const dir = { front: new THREE.Vector3(0, 0.12, 1), side: new THREE.Vector3(1, 0.12, 0), back: new THREE.Vector3(0, 0.12, -1) }[view];
    camera.position.copy(center).addScaledVector(dir.normalize(), d);
    camera.near = d / 100;
    camera.far = d * 10;
    camera.updateProjectionMatrix();
    controls.target.copy(center);
    controls.update();
    document.querySelectorAll<HTMLButtonElement>("#toolbar button[data-view]").forEach((b) => b.classList.toggle("on", b.dataset.view === view));
    requestRender();
  }
  function setMode(m: Mode): void {
    if (!MODES.includes(m)) throw new Error(`unknown mode ${m}`);
    mode = m;
    paint();
    updateLegend();
    seamLines.visible = m === "seams";
    if (m === "seams") updateSeamLines();
    document.querySelectorAll<HTMLButtonElement>("#toolbar button[data-mode]").forEach((b) => b.classList.toggle("on", b.dataset.mode === m));
    requestRender();
  }

  const toolbar = $("toolbar");
  const button = (text: string, attr: string, value: string, onClick: () => void) => {
    const b = document.createElement("button");
    b.textContent = text;
    b.dataset[attr] = value;
    b.addEventListener("click", onClick);
    toolbar.append(b);
  };
  for (const m of MODES) button(m[0].toUpperCase() + m.slice(1), "mode", m, () => setMode(m));
  toolbar.append(Object.assign(document.createElement("span"), { className: "sep" }));
  for (const v of VIEWS) button(v[0].toUpperCase() + v.slice(1), "view", v, () => setView(v));

  function resize(): void {
    const w = stage.clientWidth || 1, h = stage.clientHeight || 1;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
  new ResizeObserver(resize).observe(stage);

  let pending = false;
  let benchFrames = -1;
  function requestRender(): void {
    if (!pending) {
      pending = true;
      requestAnimationFrame(renderNow);
    }
  }
  function renderNow(now: number): void {
    pending = false;
    if (benchFrames >= 0 && frames) {
      showFrame((frame + 1) % (frameCount - 1));
      benchFrames++;
    } else if (playing && frames) {
      const simTime = playFrom + (now - playStart) / 1000;
      let i = frame;
      while (i < frameCount - 1 && timeOf(i + 1) <= simTime) i++;
      if (i !== frame) showFrame(i);
      if (isFinal(i)) pause();
    }
    const moving = playing || benchFrames >= 0;
    const useCoarse = detail === "coarse" || (detail === "auto" && moving && coarseWhilePlaying);
    coarseCloth.visible = useCoarse;
    bodyMaterial.polygonOffset = useCoarse;
    cloth.visible = !useCoarse;
    renderer.render(scene, camera);
    if (moving) requestRender();
  }
  controls.addEventListener("change", requestRender);

  // --- report panel --------------------------------------------------------
  const row = (k: string, v: string, cls = "") => `<tr><td>${esc(k)}</td><td class="${cls}">${esc(v)}</td></tr>`;
  const settled = report.settled === true;
  const blowUp = report.blow_up as { step?: number; reason?: string } | null | undefined;
  let html = `<h2>${esc(String(report.scene ?? "muslin run"))}</h2><table>`;
  html += row("state", blowUp ? `blew up at step ${blowUp.step}` : settled ? "settled" : "not settled", blowUp || !settled ? "bad" : "ok");
  html += row("penetrations", fmt(report.penetrations), report.penetrations === 0 ? "ok" : "bad");
  html += row("steps", fmt(report.steps));
  html += row("simulated [s]", fmt(report.simulated_time_s));
  html += row("wall [s]", fmt(report.wall_s, 2));
  html += row("particles", fmt(report.particles));
  html += row("triangles", fmt(report.triangles));
  html += row("object faces", fmt(report.faces));
  html += row("contacts", fmt(report.contacts));
  if (typeof report.max_strain === "number") html += row("max edge strain [%]", fmt(report.max_strain * 100, 1));
  if (typeof report.mean_strain === "number") html += row("mean edge strain [%]", fmt(report.mean_strain * 100, 2));
  html += "</table><h3>Seams</h3>";
  html += seams.length
    ? `<table>${seams.map((s) => row(`${s.name}${s.length_m !== undefined ? ` (${fmt(s.length_m * 100, 1)} cm)` : ""}`, s.closed === false ? `open, gap ${fmt((s.gap_m ?? 0) * 1000, 1)} mm` : "closed", s.closed === false ? "bad" : "ok")).join("")}</table>`
    : "<p>no seams</p>";
  const stages = (report.stages ?? {}) as Record<string, number>;
  if (Object.keys(stages).length) {
    html += `<h3>Timings [s]</h3><table>${Object.entries(stages).map(([k, v]) => row(k.replace(/_/g, " "), fmt(v, 2))).join("")}</table>`;
  }
  // Fit per piece (report.json `fit.pieces`, matched by name): 95th
  // percentile strain and the share of the piece touching the body.
  type PieceFit = { name: string; p95_strain?: number; contact_fraction?: number };
  const fit = new Map<string, PieceFit>();
  const fitPieces = (report.fit as { pieces?: PieceFit[] } | undefined)?.pieces;
  if (Array.isArray(fitPieces)) for (const f of fitPieces) fit.set(f.name, f);
  html += `<h3>Pieces</h3><table>${data.cloth.pieces.map((p, i) => {
    const [r, g, b] = PIECES[i % PIECES.length].map((c) => Math.round(Math.pow(c, 1 / 2.2) * 255));
    const f = fit.get(p.name);
    const fitText = f && typeof f.p95_strain === "number" ? `, strain ${fmt(f.p95_strain * 100, 1)} % (p95), ${fmt((f.contact_fraction ?? 0) * 100, 0)} % touching` : "";
    return `<tr><td><span style="display:inline-block;width:10px;height:10px;background:rgb(${r},${g},${b})"></span> ${esc(p.name)}</td><td>${p.particles[1] - p.particles[0]} particles${esc(fitText)}</td></tr>`;
  }).join("")}</table>`;
  if (data.frames) html += `<p>${data.frames.count} recorded frames, ${data.frames.particles} particles each.</p>`;
  if (report.muslin_version) html += `<p>muslin ${esc(String(report.muslin_version))}</p>`;
  $("panel").innerHTML = html;

  // --- start -----------------------------------------------------------------
  resize();
  showFrame(frameCount - 1);
  setMode("fabric");
  setView("front");
  renderer.render(scene, camera);

  window.muslin = {
    setMode,
    setView,
    setFrame: (i) => { pause(); showFrame(i); },
    frameCount: () => frameCount,
    play,
    pause,
    garmentBox() {
      const rect = renderer.domElement.getBoundingClientRect();
      const v = new THREE.Vector3();
      let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
      for (let k = 0; k < 3 * n; k += 3) {
        v.set(current[k], current[k + 1], current[k + 2]).project(camera);
        const x = rect.left + ((v.x + 1) / 2) * rect.width, y = rect.top + ((1 - v.y) / 2) * rect.height;
        x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      }
      return { x0, y0, x1, y1, canvas: rect };
    },
    detail(level) {
      if (!["full", "coarse", "auto"].includes(level)) throw new Error(`unknown detail ${level}`);
      detail = level;
      requestRender();
      return { full: t, coarse: coarseT, auto: coarseWhilePlaying };
    },
    benchPlay(seconds) {
      pause();
      return new Promise((resolve) => {
        benchFrames = 0;
        const start = performance.now();
        requestRender();
        setTimeout(() => {
          const shown = benchFrames;
          benchFrames = -1;
          requestRender();
          resolve({ fps: shown / ((performance.now() - start) / 1000), shown });
        }, seconds * 1000);
      });
    },
  };
  const drawn = new Promise<void>((resolve) =>
    requestAnimationFrame(() => {
      window.muslinLoadMs = performance.now();
      resolve();
    }),
  );
  if (data.frames) {
    // Until the frames are decoded the timeline is shown, disabled.
    scrub.disabled = true;
    (playButton as HTMLButtonElement).disabled = true;
    label.textContent = `decoding ${data.frames?.count} frames…`;
    try {
      await drawn;
      frames = await decodeFrames(data.frames);
    } catch (e) {
      label.textContent = "the recorded frames could not be decoded";
      throw e;
    }
    window.muslinFramesMs = performance.now();
    scrub.disabled = false;
    (playButton as HTMLButtonElement).disabled = false;
    const w = wanted as { frame: number; play: boolean } | null;
    wanted = null;
    showFrame(w ? w.frame : frame);
    if (w?.play) play();
  }
  await drawn;
  window.muslinReady = true;
}

main().catch((e) => {
  console.error("muslin viewer:", e);
  $("panel").textContent = `The viewer failed: ${e instanceof Error ? e.message : e}`;
});
