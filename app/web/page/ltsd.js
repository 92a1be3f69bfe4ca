// ltsd.js — the LTSD pass in a browser (WebGL2). Written by `ltsd web`, next to:
//   ltsd_main.frag / fullscreen.vert / viewer_blit.frag  the same GLSL files the Python renderer
//       composes, composed here for GLSL ES 3.00 (only the prelude differs); this script adds the
//       scene's compile-time #defines (Renderer.ltsd_defines' rules) after the prelude;
//   scene.json  the scene: the packed std140 SceneBlock, its layout, camera, medium, lights;
//   tables/*.bin  float32 texture data of the LTSD, peak and LTC tables (manifest in scene.json).
// One fullscreen pass renders linear radiance into an RGBA32F target; viewer_blit.frag tone-maps
// it (glsl/tonemap.glsl, as the PNG writer) onto the canvas.
// Test hooks: ?embed=1&width=W&height=H draws only the canvas, W x H, at the top-left corner with
// the scene's camera; &N= &g= override; after the first complete full-resolution frame
// document.title is "ltsd:ready"; window.ltsdStatus() (on-screen size and N, refining, refined,
// the answer time of the last change), ltsdCamera(), ltsdRedraw(), ltsdPending().

const q = new URLSearchParams(location.search);
const EMBED = q.get("embed") === "1";
const $ = (id) => document.getElementById(id);

function fail(msg) {
  const e = $("error");
  if (e) e.textContent = msg;
  document.title = "ltsd:error";
  console.error("ltsd: " + msg);
  throw new Error(msg);
}

async function fetchText(url) {
  const r = await fetch(url);
  if (!r.ok) fail(`${url}: ${r.status} ${r.statusText}`);
  return r.text();
}

async function fetchFloats(url) {
  const r = await fetch(url);
  if (!r.ok) fail(`${url}: ${r.status} ${r.statusText}`);
  return new Float32Array(await r.arrayBuffer());
}

// ------------------------------------------------------------------ scene state and packing
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));

// The light's fields of the SceneBlock, as ltsd.scene_pack packs them (vertices padded by
// repeating the last one; centroid = vertex mean; normal by the right-hand rule; w = dot(n, mean)).
function packLight(block, layout, S, i, light) {
  const V = light.vertices, n = V.length, mv = S.max_light_verts;
  const at = (name, k) => 4 * (layout[name][0] + k);
  for (let k = 0; k < mv; ++k) block.set(V[Math.min(k, n - 1)], at("light_v", i * mv + k));
  const mean = scale(V.reduce(add, [0, 0, 0]), 1 / n);
  let N = [0, 0, 0];
  for (let k = 1; k + 1 < n; ++k) N = add(N, cross(sub(V[k], V[0]), sub(V[k + 1], V[0])));
  N = norm(N);
  const rad = scale(light.radiance, light.gain);
  block.set([...rad, n], at("light_radiance", i));
  block.set([...mean, light.two_sided ? 1 : 0], at("light_centroid", i));
  block.set([...N, dot(N, mean)], at("light_normal", i));
}

function packMedium(block, layout, st) {
  block.set(st.sigma_s, 4 * layout.sigma_s[0]);
  block.set(st.sigma_a, 4 * layout.sigma_a[0]);
}

// Renderer.ltsd_defines, for the page's state.
function defines(S, st) {
  const d = { ...S.defines_fixed };
  d.LTSD_NODES = S.choices.nodes.indexOf(st.nodes);
  d.LTSD_LIGHT_T = S.choices.light_T.indexOf(st.light_T);
  const usesPeak = st.peak === "two" && S.form === "affine";
  d.LTSD_PEAK = usesPeak ? 1 : 0;
  let lobe2 = 0;
  if (usesPeak) {  // which hemisphere's second lobe is non-zero at g (the table's interpolation)
    const g = S.peak_table.g, c = S.peak_table.c, n = g.length;
    const u = Math.min(Math.max((st.g - g[0]) / (g[n - 1] - g[0]), 0), 1) * (n - 1);
    const i0 = Math.min(Math.floor(u), n - 2), t = u - i0;
    for (let h = 0; h < 2; ++h) {
      if ((1 - t) * c[i0][h] + t * c[i0 + 1][h] !== 0) lobe2 |= 1 << h;
    }
  }
  d.LTSD_LOBE2 = lobe2;
  d.SHADOWS = st.shadows ? 1 : 0;  // analytic shadows (SPEC §10): the visible part of each light
  const f = Math.fround;
  const t = [0, 1, 2].map((k) => f(f(st.sigma_s[k]) + f(st.sigma_a[k])));
  d.MEDIUM_GREY = t[0] === t[1] && t[1] === t[2] ? 1 : 0;
  return d;
}

// ------------------------------------------------------------------ GL helpers
function compile(gl, type, text, name) {
  const s = gl.createShader(type);
  gl.shaderSource(s, text);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) fail(`${name}: ${gl.getShaderInfoLog(s)}`);
  return s;
}

function program(gl, vert, frag, name) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vert, "fullscreen.vert"));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, frag, name));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) fail(`${name}: ${gl.getProgramInfoLog(p)}`);
  return p;
}

function withDefines(text, d) {
  const lines = text.split("\n");
  const at = lines.findIndex((l) => l.startsWith("#line"));
  const defs = Object.entries(d).map(([k, v]) => `#define ${k} ${v}`);
  return [...lines.slice(0, at), ...defs, ...lines.slice(at)].join("\n");
}

const FORMATS = { 1: ["R32F", "RED"], 2: ["RG32F", "RG"], 3: ["RGB32F", "RGB"], 4: ["RGBA32F", "RGBA"] };

function floatTexture(gl, w, h, channels, data) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, t);
  const [internal, format] = FORMATS[channels];
  gl.texImage2D(gl.TEXTURE_2D, 0, gl[internal], w, h, 0, gl[format], gl.FLOAT, data);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  return t;
}

function setUniform(gl, p, name, v) {
  const loc = gl.getUniformLocation(p, name);
  if (loc === null) return;
  if (typeof v === "number") gl.uniform1f(loc, v);
  else if (v.int !== undefined) gl.uniform1i(loc, v.int);
  else if (v.length === 2) gl.uniform2fv(loc, v);
  else if (v.length === 3) gl.uniform3fv(loc, v);
  else gl.uniform4fv(loc, v);
}

// ------------------------------------------------------------------ the page
async function main() {
  if (EMBED) document.body.classList.add("embed");
  const S = JSON.parse(await fetchText("scene.json"));
  const [mainFrag, vert, blitFrag] = await Promise.all(
    ["ltsd_main.frag", "fullscreen.vert", "viewer_blit.frag"].map((f) => fetchText("shaders/" + f)));
  const tableData = {};
  for (const [name, t] of Object.entries(S.tables)) tableData[name] = await fetchFloats("tables/" + t.file);

  const c = context(S);
  const st = initialState(S, c.canShadow);
  const gpu = { ...c, S, st, ...resources(c.gl, S, st, tableData, vert, mainFrag, blitFrag) };
  const view = frames(gpu, c.software);
  const redraw = view.changed;
  window.ltsdRedraw = redraw;            // test and benchmark hooks (ltsd.web.browser)
  window.ltsdPending = view.pending;
  window.ltsdStatus = view.status;
  window.ltsdCamera = () => ({ position: [...st.cam.position], look_at: [...st.cam.look_at] });
  mouse(c.canvas, st, c.H, redraw, view.moving);
  if (!EMBED) buildPanel(S, st, redraw, () => { view.moving(true); redraw(); }, () => { view.moving(false); redraw(); });
  requestAnimationFrame(view.tick);
}

// The canvas at the scene's (or the URL's) size, its WebGL2 context and what that context can do.
function context(S) {
  const canvas = $("view");
  const W = +(q.get("width") || S.width), H = +(q.get("height") || S.height);
  canvas.width = W; canvas.height = H;
  canvas.style.width = W + "px"; canvas.style.height = H + "px";
  const gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true, alpha: false });
  if (!gl) fail("WebGL2 is not available in this browser: the LTSD pass needs it (GLSL ES 3.00, uniform blocks, float textures).");
  if (!gl.getExtension("EXT_color_buffer_float")) fail("This browser's WebGL2 cannot render to float targets (EXT_color_buffer_float is missing).");
  const floatLinear = !!gl.getExtension("OES_texture_float_linear");
  const timer = gl.getExtension("EXT_disjoint_timer_query_webgl2");
  // Software WebGL (SwiftShader) loses the context compiling the shadowed pass (measured: 379 s,
  // then CONTEXT_LOST), so analytic shadows are offered on a GPU only.
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const software = /swiftshader|llvmpipe|software/i.test(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : "");
  const canShadow = S.shadows_available && !software;
  if (q.get("shadows") === "analytic" && !canShadow) {
    fail(software ? "?shadows=analytic needs a GPU: this browser's WebGL is software (SwiftShader), which loses its context compiling the shadowed pass."
                  : "?shadows=analytic: this scene cannot use analytic shadows (a box or sphere crosses a light's plane; see ltsd render --shadows analytic).");
  }
  return { canvas, gl, W, H, floatLinear, timer, software, canShadow };
}

// The page's state: what the panel and the mouse change, starting from the scene file and the URL.
function initialState(S, canShadow) {
  return {
    N: +(q.get("N") || S.N), g: +(q.get("g") || S.g), nodes: S.nodes, light_T: S.light_T, peak: S.peak,
    shadows: (q.has("shadows") ? q.get("shadows") === "analytic" : S.shadows) && canShadow, canShadow,
    sigma_s: [...S.medium.sigma_s], sigma_a: [...S.medium.sigma_a], exposure: S.exposure, tone: S.tone,
    cam: { ...S.camera }, lights: S.lights.map((l) => ({ ...l, vertices: l.vertices.map((v) => [...v]), gain: 1 })),
  };
}

// The scene block's uniform buffer, the tables' textures and the programs (one per set of #defines).
function resources(gl, S, st, tableData, vert, mainFrag, blitFrag) {
  const block = new Float32Array(S.block);
  const ubo = gl.createBuffer();
  gl.bindBuffer(gl.UNIFORM_BUFFER, ubo);
  gl.bufferData(gl.UNIFORM_BUFFER, block, gl.DYNAMIC_DRAW);
  gl.bindBufferBase(gl.UNIFORM_BUFFER, 0, ubo);

  const textures = {};
  let unit = 0;
  for (const [name, t] of Object.entries(S.tables)) {
    gl.activeTexture(gl.TEXTURE0 + unit);
    textures[name] = { tex: floatTexture(gl, t.width, t.height, t.channels, tableData[name]), unit: unit++ };
  }
  const vao = gl.createVertexArray();
  const blit = program(gl, vert, blitFrag, "viewer_blit.frag");
  const programs = new Map();
  function ltsdProgram() {
    const d = defines(S, st);
    const key = JSON.stringify(d);
    if (!programs.has(key)) {
      const p = program(gl, vert, withDefines(mainFrag, d), "ltsd_main.frag");
      const bi = gl.getUniformBlockIndex(p, "SceneBlock");
      if (bi !== gl.INVALID_INDEX) gl.uniformBlockBinding(p, bi, 0);
      programs.set(key, p);
    }
    return programs.get(key);
  }

  return { ubo, block, vao, blit, textures, unit, ltsdProgram };
}

// Orbit (left drag), pan (right or shift drag) and dolly (wheel) of the page's camera.
function mouse(canvas, st, H, redraw, moving) {
  let drag = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("mousedown", (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button !== 0 || e.shiftKey };
    moving(true);
  });
  window.addEventListener("mouseup", () => { if (drag) { drag = null; moving(false); } });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    const c = st.cam, off = sub(c.position, c.look_at), dist = Math.hypot(...off);
    const f = norm(scale(off, -1)), r = norm(cross(f, c.up)), u = cross(r, f);
    if (drag.pan) {
      const k = dist * 2 * Math.tan(c.fov * Math.PI / 360) / H;
      const m = add(scale(r, -dx * k), scale(u, dy * k));
      c.position = add(c.position, m); c.look_at = add(c.look_at, m);
    } else {  // orbit about the look-at point, around the up axis and the right axis
      const yaw = -dx * 0.005, pitch = -dy * 0.005;
      const up = norm(c.up);
      const rot = (v, axis, a) => add(add(scale(v, Math.cos(a)), scale(cross(axis, v), Math.sin(a))),
                                      scale(axis, dot(axis, v) * (1 - Math.cos(a))));
      let o = rot(off, up, yaw);
      const o2 = rot(o, norm(cross(up, o)), pitch);
      if (Math.abs(dot(norm(o2), up)) < 0.995) o = o2;
      c.position = add(c.look_at, o);
    }
    redraw();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const c = st.cam, off = sub(c.position, c.look_at);
    c.position = add(c.look_at, scale(off, Math.exp(e.deltaY * 0.001)));
    moving(true); redraw();
    clearTimeout(canvas._wheel);
    canvas._wheel = setTimeout(() => moving(false), 200);
  }, { passive: false });
}

function renderTarget(gl, old, w, h, floatLinear) {
  if (old && old.w === w && old.h === h) return old;
  const tex = floatTexture(gl, w, h, 4, null);
  if (floatLinear) {
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
  }
  const fbo = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
  if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) fail("cannot render to an RGBA32F target");
  if (old) { gl.deleteFramebuffer(old.fbo); gl.deleteTexture(old.tex); }
  return { w, h, tex, fbo };
}

function cameraUniforms(c, w, h) {
  const f = norm(sub(c.look_at, c.position)), r = norm(cross(f, c.up)), u = cross(r, f);
  return { u_cam_pos: c.position, u_cam_right: r, u_cam_up: u, u_cam_fwd: f,
           u_tan_half_fov: Math.tan(c.fov * Math.PI / 360), u_resolution: [w, h] };
}

// The LTSD pass of the page's state at w x h and N into `tgt`, only inside `rect` (x, y, w, h; GL rows).
function drawPass(g, tgt, N, rect) {
  const { gl, S, st } = g;
  st.lights.forEach((l, i) => packLight(g.block, S.layout, S, i, l));
  packMedium(g.block, S.layout, st);
  gl.bindBuffer(gl.UNIFORM_BUFFER, g.ubo);
  gl.bufferSubData(gl.UNIFORM_BUFFER, 0, g.block);
  const p = g.ltsdProgram();
  gl.bindFramebuffer(gl.FRAMEBUFFER, tgt.fbo);
  gl.viewport(0, 0, tgt.w, tgt.h);
  gl.enable(gl.SCISSOR_TEST);
  gl.scissor(...rect);
  gl.useProgram(p);
  for (const [name, t] of Object.entries(g.textures)) {
    gl.activeTexture(gl.TEXTURE0 + t.unit);
    gl.bindTexture(gl.TEXTURE_2D, t.tex);
    setUniform(gl, p, name, { int: t.unit });
  }
  const uni = { ...S.uniforms, ...cameraUniforms(st.cam, tgt.w, tgt.h), u_g: st.g, u_pixel_scale: 1.0 };
  for (const [k, v] of Object.entries(uni)) setUniform(gl, p, k, v);
  setUniform(gl, p, "u_N", { int: N });
  setUniform(gl, p, "u_mode", { int: 0 });
  gl.bindVertexArray(g.vao);
  gl.drawArrays(gl.TRIANGLES, 0, 3);
  gl.disable(gl.SCISSOR_TEST);
}

// Tone-map `tgt` onto the canvas, only inside `rect` (canvas pixels, GL rows) when given.
function show(g, tgt, rect) {
  const { gl, st, W, H, blit } = g;
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.viewport(0, 0, W, H);
  if (rect) { gl.enable(gl.SCISSOR_TEST); gl.scissor(...rect); }
  gl.useProgram(blit);
  gl.activeTexture(gl.TEXTURE0 + g.unit);
  gl.bindTexture(gl.TEXTURE_2D, tgt.tex);
  setUniform(gl, blit, "u_left", { int: g.unit });
  setUniform(gl, blit, "u_right", { int: g.unit });
  setUniform(gl, blit, "u_rect", [0, 0, W, H]);
  setUniform(gl, blit, "u_split", 1.0);
  setUniform(gl, blit, "u_exposure", st.exposure);
  setUniform(gl, blit, "u_curve", { int: st.tone });
  gl.drawArrays(gl.TRIANGLES, 0, 3);
  gl.disable(gl.SCISSOR_TEST);
}

// ------------------------------------------------------------------ frames
// Every change draws a coarse frame at once: in software WebGL at half of N (never below 4), at a
// scale that adapts so that it takes about BUDGET_MS (at most half size). Once nothing has
// changed for REST_MS and no drag is held, the full frame is drawn in tiles into a target of its
// own: one tile in flight at a time, each sized from the last one's time per pixel to take about
// BUDGET_MS, so that the page answers input between them; finished tiles are shown over the
// coarse frame. Tiles are strips of columns, left to right, cut into chunks of at least MIN_ROWS
// rows when a strip of MIN_COLS columns is over budget: SwiftShader shares a draw's rows among
// its threads, so a band of a few rows ran on one core (measured: 160x90 in 1-2 row bands took
// 2.1x the one-draw GPU time; the viewer's llvmpipe bins 64x64 tiles and takes bands of rows),
// and fewer than 8 columns waste SIMD lanes. The frame time shown
// is the full frame's: the sum of its tiles' times (GPU timer query when the browser has one,
// else wall time to a fence).
const REST_MS = 150, BUDGET_MS = 100, MIN_COLS = 8, MIN_ROWS = 32, MAX_MOVE_SCALE = 0.5;

class Frames {
  constructor(g, software) {
    this.g = g; this.software = software;
    this.coarse = null; this.full = null;
    this.dirty = true; this.held = false; this.changeAt = performance.now(); this.restAt = this.changeAt;
    this.inflight = null;  // { kind: "coarse" | "tile", fence, t0, query, tile }
    this.job = null;       // the full frame: { cols, strip, rows, msPerPx, px, ms, gpuMs, tiles, done }
    this.moveScale = 0.25; // the coarse frame's scale, fitted to BUDGET_MS
    this.readySent = false;
    this.status = { frames: 0, refining: false, refined: false, fraction: 0, answer_ms: null, full_ms: null,
                    tiles: 0, on_screen: { size: [0, 0], N: g.st.N } };
  }

  moveN() { const N = this.g.st.N; return this.software && N > 4 ? Math.max(4, Math.floor(N / 2)) : N; }

  submit(kind, tgt, N, rect, tile) {
    const { gl, timer } = this.g, t0 = performance.now();
    let query = null;
    if (timer) { query = gl.createQuery(); gl.beginQuery(timer.TIME_ELAPSED_EXT, query); }
    drawPass(this.g, tgt, N, rect);
    if (query) gl.endQuery(timer.TIME_ELAPSED_EXT);
    const fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
    this.inflight = { kind, fence, t0, query, tile };
  }

  nextTile() {  // the next tile, sized to the budget: a strip of columns, or its next chunk of rows
    const { W, H } = this.g, job = this.job;
    const px = job.msPerPx ? Math.min(8 * job.px, BUDGET_MS / job.msPerPx) : 0;
    if (job.rows === 0) job.strip = Math.min(W - job.cols, Math.max(MIN_COLS, Math.floor(px / H)));
    const w = job.strip;
    const h = Math.min(H - job.rows, job.rows === 0 && px >= w * H ? H : Math.max(MIN_ROWS, Math.floor(px / w)));
    return { x: job.cols, y: H - job.rows - h, w, h };
  }

  display() {
    const { gl, H } = this.g, job = this.job, status = this.status;
    if (this.coarse) show(this.g, this.coarse);
    if (job && job.cols) show(this.g, this.full, [0, 0, job.cols, H]);
    if (job && job.rows) show(this.g, this.full, [job.cols, H - job.rows, job.strip, job.rows]);
    const err = gl.getError();
    if (err !== gl.NO_ERROR) console.error(`ltsd: WebGL error 0x${err.toString(16)}`);
    const el = document.getElementById("frame");
    if (!el) return;
    const o = status.on_screen;
    const on = `on screen: ${o.size[0]}x${o.size[1]}, N = ${o.N}`;
    if (status.refined) el.textContent = `frame: ${status.full_ms.toFixed(1)} ms (${status.full_how}), ${on}`;
    else el.textContent = `${on}; ${job ? `refining ${(100 * status.fraction).toFixed(0)}%` : "moving"}`;
  }

  finished(now) {  // the draw in flight has completed
    const { gl, timer } = this.g, f = this.inflight;
    this.inflight = null;
    gl.deleteSync(f.fence);
    const wallMs = now - f.t0;
    let gpuMs = null;
    if (f.query) {
      if (gl.getQueryParameter(f.query, gl.QUERY_RESULT_AVAILABLE) && !gl.getParameter(timer.GPU_DISJOINT_EXT))
        gpuMs = gl.getQueryParameter(f.query, gl.QUERY_RESULT) / 1e6;
      gl.deleteQuery(f.query);
    }
    if (f.kind === "coarse") this.coarseDone(now, wallMs);
    else if (this.job) this.tileDone(f.tile, wallMs, gpuMs);  // else: cancelled while in flight
  }

  coarseDone(now, wallMs) {
    const status = this.status;
    status.frames += 1;
    const k = Math.sqrt(BUDGET_MS / Math.max(wallMs, 1));  // fit the next coarse frame to the budget
    if (k < 1 || k > 1.6) this.moveScale = Math.min(MAX_MOVE_SCALE, Math.max(0.05, this.moveScale * Math.min(k, 2)));
    if (status.answer_ms === null) status.answer_ms = now - this.changeAt;
    status.on_screen = { size: [this.coarse.w, this.coarse.h], N: this.moveN() };
  }

  tileDone(t, wallMs, gpuMs) {
    const { W, H, st } = this.g, job = this.job, status = this.status, px = t.w * t.h;
    job.msPerPx = wallMs / px; job.px = px; job.ms += wallMs; job.tiles += 1;
    job.gpuMs = gpuMs === null || job.gpuMs === null ? null : job.gpuMs + gpuMs;
    job.rows += t.h;
    if (job.rows === H) { job.cols += t.w; job.rows = 0; }
    status.fraction = (job.cols * H + job.rows * job.strip) / (W * H);
    status.tiles = job.tiles;
    if (job.cols !== W) return;
    job.done = true;
    status.refining = false; status.refined = true;
    status.full_ms = job.gpuMs !== null ? job.gpuMs : job.ms;
    status.full_how = `${job.tiles} tiles, ${job.gpuMs !== null ? "GPU timer query" : "wall, to completion"}`;
    status.on_screen = { size: [W, H], N: st.N };
    window.ltsdLastFrameMs = status.full_ms;
    if (!this.readySent) { this.readySent = true; document.title = "ltsd:ready"; }
  }

  tick() {
    const { gl, W, H, st } = this.g, now = performance.now();
    if (this.inflight && gl.clientWaitSync(this.inflight.fence, 0, 0) !== gl.TIMEOUT_EXPIRED) {
      this.finished(now);
      this.display();
    }
    if (!this.inflight) {
      if (this.dirty) {  // a change: cancel the full frame, draw the coarse one
        this.dirty = false;
        this.job = null; this.status.refining = this.status.refined = false; this.status.fraction = 0;
        this.restAt = now;
        const s = this.moveScale;
        this.coarse = renderTarget(gl, this.coarse, Math.max(1, Math.round(W * s)), Math.max(1, Math.round(H * s)), this.g.floatLinear);
        this.submit("coarse", this.coarse, this.moveN(), [0, 0, this.coarse.w, this.coarse.h]);
      } else if (!this.held && !this.status.refined && now - this.restAt >= REST_MS) {
        if (!this.job) {
          this.full = renderTarget(gl, this.full, W, H, this.g.floatLinear);
          this.job = { cols: 0, strip: 0, rows: 0, msPerPx: 0, px: 1, ms: 0, gpuMs: 0, tiles: 0, done: false };
          this.status.refining = true;
        }
        const t = this.nextTile();
        this.submit("tile", this.full, st.N, [t.x, t.y, t.w, t.h], t);
      }
    }
    requestAnimationFrame(() => this.tick());
  }
}

// The page's hooks on a Frames: tick (the animation loop), changed, moving, pending, status.
function frames(g, software) {
  const f = new Frames(g, software);
  return {
    tick: () => f.tick(),
    changed: () => {
      if (!f.dirty && f.status.answer_ms !== null) { f.changeAt = performance.now(); f.status.answer_ms = null; }
      f.dirty = true;
    },
    moving: (on) => { f.held = on; f.restAt = performance.now(); },
    pending: () => f.dirty || !!f.inflight || !f.status.refined,
    status: () => ({ ...f.status, on_screen: { ...f.status.on_screen }, g: g.st.g, N: g.st.N, budget_ms: BUDGET_MS }),
  };
}

function slider(parent, label, value, min, max, step, onInput, fmt = (v) => v.toFixed(3)) {
  const l = document.createElement("label");
  const out = document.createElement("output");
  const inp = Object.assign(document.createElement("input"), { type: "range", min, max, step, value });
  out.textContent = fmt(+value);
  inp.addEventListener("input", () => { out.textContent = fmt(+inp.value); onInput(+inp.value, true); });
  inp.addEventListener("change", () => onInput(+inp.value, false));
  l.append(label, inp, out);
  parent.append(l);
  return inp;
}

function select(parent, label, options, value, onChange) {
  const l = document.createElement("label");
  const s = document.createElement("select");
  options.forEach((o, i) => s.append(new Option(o, typeof value === "number" ? i : o)));
  s.value = value;
  s.addEventListener("change", () => onChange(typeof value === "number" ? +s.value : s.value));
  l.append(label, s);
  parent.append(l);
}

function buildPanel(S, st, redraw, dragging, released) {
  $("title").textContent = S.title || "LTSD single scattering";
  const live = (set) => (v, moving) => { set(v); moving ? dragging() : released(); };
  const m = $("method");
  slider(m, "N", st.N, 1, 64, 1, live((v) => { st.N = v; }), (v) => String(v));
  slider(m, "g", st.g, -0.95, 0.95, 0.01, live((v) => { st.g = v; }), (v) => v.toFixed(2));
  select(m, "nodes", S.choices.nodes, st.nodes, (v) => { st.nodes = v; redraw(); });
  select(m, "T(A)", S.choices.light_T, st.light_T, (v) => { st.light_T = v; redraw(); });
  select(m, "peak lobes", S.choices.peak, st.peak, (v) => { st.peak = v; redraw(); });
  if (st.canShadow) {
    select(m, "shadows", ["none", "analytic"], st.shadows ? "analytic" : "none", (v) => { st.shadows = v === "analytic"; redraw(); });
  }
  const md = $("medium");
  const ss = st.sigma_s.reduce((a, b) => Math.max(a, b), 0) || 1, sa = st.sigma_a.reduce((a, b) => Math.max(a, b), 0) || 1;
  const baseS = [...st.sigma_s], baseA = [...st.sigma_a];
  slider(md, "sigma_s", ss, 0, 4 * ss, ss / 100, live((v) => { st.sigma_s = baseS.map((c) => c * v / ss); }));
  slider(md, "sigma_a", sa, 0, 4 * sa, sa / 100, live((v) => { st.sigma_a = baseA.map((c) => c * v / sa); }));
  const lt = $("lights");
  st.lights.forEach((light, i) => {
    const base = light.vertices.map((v) => [...v]);
    const c = scale(base.reduce(add, [0, 0, 0]), 1 / base.length);
    const pos = [...c];
    const move = () => { light.vertices = base.map((v) => add(v, sub(pos, c))); };
    slider(lt, `light ${i} intensity`, 1, 0, 4, 0.01, live((v) => { light.gain = v; }), (v) => `${v.toFixed(2)}x`);
    ["x", "y", "z"].forEach((axis, k) => {
      slider(lt, `light ${i} ${axis}`, c[k], c[k] - 4, c[k] + 4, 0.01, live((v) => { pos[k] = v; move(); }), (v) => v.toFixed(2));
    });
  });
  const d = $("display");
  slider(d, "exposure", st.exposure, -6, 6, 0.1, (v) => { st.exposure = v; redraw(); }, (v) => v.toFixed(1));
  select(d, "tone curve", S.choices.tone, st.tone, (v) => { st.tone = v; redraw(); });
}

main().catch((e) => { console.error(e); if (document.title !== "ltsd:error") { document.title = "ltsd:error"; } });
