// pcvr's browser client: shows the server's equirectangular panorama around the viewer and only
// reprojects it (WebGL 2, no library). Drag, touch or turn the device to look around; click to
// move towards what was clicked (a new panorama is asked for, the old one stays until it comes);
// "Enter VR" shows the stereo panorama through WebXR where the browser offers it. With "measure"
// on, two clicks pick two points of the scene (GET /pick) and post their distance to the
// server's shared list (POST /measurements), which every viewer draws (GET /measurements).
"use strict";

const canvas = document.getElementById("view");
const status = document.getElementById("status");
const modeSelect = document.getElementById("mode");
const widthSelect = document.getElementById("width");
const styleSelect = document.getElementById("style");
// The page's own query may pick the panorama's width (/?width=512), as its menu does.
const pageWidth = new URLSearchParams(location.search).get("width");
if (pageWidth && /^[0-9]+$/.test(pageWidth)) {
  widthSelect.add(new Option(pageWidth, pageWidth));
  widthSelect.value = pageWidth;
}
const xrButton = document.getElementById("xr");
const measureBox = document.getElementById("measure");
const overlay = document.getElementById("overlay");
const labels = overlay.getContext("2d");
const gl = canvas.getContext("webgl2", { xrCompatible: true });

const state = {
  scene: null,       // GET /scene
  centre: null,      // world units, the panorama's centre
  yaw: 0,            // radians, counter-clockwise from north, as the server's azimuths
  pitch: 0,
  fovY: 75 * Math.PI / 180,
  stereo: false,     // the loaded texture is top-bottom stereo
  loading: false,
  texture: null,
  measurements: [],  // GET /measurements' list
  revision: null,
  firstPick: null,   // world point of a distance under way
};

const vertexSource = `#version 300 es
in vec2 aNdc;
out vec2 vNdc;
void main() { vNdc = aNdc; gl_Position = vec4(aNdc, 0.0, 1.0); }`;

// Clip space to a direction in the viewer's frame (x east, y up, -z north), then to the world
// (x east, y north, z up) and to the panorama's pixel: column 0 at azimuth 180 (the server's
// heading 0), row 0 the zenith.
const fragmentSource = `#version 300 es
precision highp float;
uniform mat4 uClipToDir;
uniform sampler2D uPano;
uniform vec2 uRows;  // first row and row count of this eye, as fractions of the texture
in vec2 vNdc;
out vec4 colour;
const float PI = 3.14159265358979;
void main() {
  vec4 p = uClipToDir * vec4(vNdc, 1.0, 1.0);
  vec3 d = normalize(p.xyz / p.w);
  vec3 w = vec3(d.x, -d.z, d.y);
  float azimuth = atan(-w.x, w.y);
  float elevation = asin(clamp(w.z, -1.0, 1.0));
  float u = fract((PI - azimuth) / (2.0 * PI));
  float v = (0.5 * PI - elevation) / PI;
  colour = texture(uPano, vec2(u, uRows.x + clamp(v, 0.0, 1.0) * uRows.y));
}`;

function compile(type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}

const program = gl.createProgram();
gl.attachShader(program, compile(gl.VERTEX_SHADER, vertexSource));
gl.attachShader(program, compile(gl.FRAGMENT_SHADER, fragmentSource));
gl.bindAttribLocation(program, 0, "aNdc");
gl.linkProgram(program);
const uClipToDir = gl.getUniformLocation(program, "uClipToDir");
const uRows = gl.getUniformLocation(program, "uRows");
const quad = gl.createBuffer();
gl.bindBuffer(gl.ARRAY_BUFFER, quad);
gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), gl.STATIC_DRAW);
const vao = gl.createVertexArray();
gl.bindVertexArray(vao);
gl.enableVertexAttribArray(0);
gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);

// Column-major 4x4 matrices, as WebGL takes them.
function multiply(a, b) {
  const out = new Float32Array(16);
  for (let c = 0; c < 4; ++c)
    for (let r = 0; r < 4; ++r) {
      let s = 0;
      for (let k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
      out[c * 4 + r] = s;
    }
  return out;
}

function invert(m) {
  const inv = new Float32Array(16);
  const a = m;
  inv[0] = a[5]*a[10]*a[15]-a[5]*a[11]*a[14]-a[9]*a[6]*a[15]+a[9]*a[7]*a[14]+a[13]*a[6]*a[11]-a[13]*a[7]*a[10];
  inv[4] = -a[4]*a[10]*a[15]+a[4]*a[11]*a[14]+a[8]*a[6]*a[15]-a[8]*a[7]*a[14]-a[12]*a[6]*a[11]+a[12]*a[7]*a[10];
  inv[8] = a[4]*a[9]*a[15]-a[4]*a[11]*a[13]-a[8]*a[5]*a[15]+a[8]*a[7]*a[13]+a[12]*a[5]*a[11]-a[12]*a[7]*a[9];
  inv[12] = -a[4]*a[9]*a[14]+a[4]*a[10]*a[13]+a[8]*a[5]*a[14]-a[8]*a[6]*a[13]-a[12]*a[5]*a[10]+a[12]*a[6]*a[9];
  inv[1] = -a[1]*a[10]*a[15]+a[1]*a[11]*a[14]+a[9]*a[2]*a[15]-a[9]*a[3]*a[14]-a[13]*a[2]*a[11]+a[13]*a[3]*a[10];
  inv[5] = a[0]*a[10]*a[15]-a[0]*a[11]*a[14]-a[8]*a[2]*a[15]+a[8]*a[3]*a[14]+a[12]*a[2]*a[11]-a[12]*a[3]*a[10];
  inv[9] = -a[0]*a[9]*a[15]+a[0]*a[11]*a[13]+a[8]*a[1]*a[15]-a[8]*a[3]*a[13]-a[12]*a[1]*a[11]+a[12]*a[3]*a[9];
  inv[13] = a[0]*a[9]*a[14]-a[0]*a[10]*a[13]-a[8]*a[1]*a[14]+a[8]*a[2]*a[13]+a[12]*a[1]*a[10]-a[12]*a[2]*a[9];
  inv[2] = a[1]*a[6]*a[15]-a[1]*a[7]*a[14]-a[5]*a[2]*a[15]+a[5]*a[3]*a[14]+a[13]*a[2]*a[7]-a[13]*a[3]*a[6];
  inv[6] = -a[0]*a[6]*a[15]+a[0]*a[7]*a[14]+a[4]*a[2]*a[15]-a[4]*a[3]*a[14]-a[12]*a[2]*a[7]+a[12]*a[3]*a[6];
  inv[10] = a[0]*a[5]*a[15]-a[0]*a[7]*a[13]-a[4]*a[1]*a[15]+a[4]*a[3]*a[13]+a[12]*a[1]*a[7]-a[12]*a[3]*a[5];
  inv[14] = -a[0]*a[5]*a[14]+a[0]*a[6]*a[13]+a[4]*a[1]*a[14]-a[4]*a[2]*a[13]-a[12]*a[1]*a[6]+a[12]*a[2]*a[5];
  inv[3] = -a[1]*a[6]*a[11]+a[1]*a[7]*a[10]+a[5]*a[2]*a[11]-a[5]*a[3]*a[10]-a[9]*a[2]*a[7]+a[9]*a[3]*a[6];
  inv[7] = a[0]*a[6]*a[11]-a[0]*a[7]*a[10]-a[4]*a[2]*a[11]+a[4]*a[3]*a[10]+a[8]*a[2]*a[7]-a[8]*a[3]*a[6];
  inv[11] = -a[0]*a[5]*a[11]+a[0]*a[7]*a[9]+a[4]*a[1]*a[11]-a[4]*a[3]*a[9]-a[8]*a[1]*a[7]+a[8]*a[3]*a[5];
  inv[15] = a[0]*a[5]*a[10]-a[0]*a[6]*a[9]-a[4]*a[1]*a[10]+a[4]*a[2]*a[9]+a[8]*a[1]*a[6]-a[8]*a[2]*a[5];
  const det = a[0] * inv[0] + a[1] * inv[4] + a[2] * inv[8] + a[3] * inv[12];
  for (let i = 0; i < 16; ++i) inv[i] /= det;
  return inv;
}

// Turns by yaw about the viewer's up axis (counter-clockwise seen from above), pitch about x.
function rotation(yaw, pitch) {
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const ry = [cy, 0, -sy, 0, 0, 1, 0, 0, sy, 0, cy, 0, 0, 0, 0, 1];
  const rx = [1, 0, 0, 0, 0, cp, sp, 0, 0, -sp, cp, 0, 0, 0, 0, 1];
  return multiply(ry, rx);
}

// The desktop view: clip space to a direction, through the tangents of the field of view.
function desktopClipToDir(aspect) {
  const ty = Math.tan(state.fovY / 2), tx = ty * aspect;
  const lens = new Float32Array([tx, 0, 0, 0, 0, ty, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]);
  return multiply(rotation(state.yaw, state.pitch), lens);
}

function directionAt(ndcX, ndcY) {
  const m = desktopClipToDir(canvas.width / canvas.height);
  const x = m[0] * ndcX + m[4] * ndcY + m[8] + m[12];
  const y = m[1] * ndcX + m[5] * ndcY + m[9] + m[13];
  const z = m[2] * ndcX + m[6] * ndcY + m[10] + m[14];
  return [x, -z, y];  // world: east, north, up
}

function drawEye(clipToDir, rows) {
  gl.useProgram(program);
  gl.uniformMatrix4fv(uClipToDir, false, clipToDir);
  gl.uniform2f(uRows, rows[0], rows[1]);
  gl.bindVertexArray(vao);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, state.texture);
  gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
}

function eyeRows(eye) {
  if (!state.stereo) return [0, 1];
  return eye === "right" ? [0.5, 0.5] : [0, 0.5];
}

function draw() {
  const w = canvas.clientWidth * devicePixelRatio, h = canvas.clientHeight * devicePixelRatio;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.clearColor(0, 0, 0, 1);
  gl.clear(gl.COLOR_BUFFER_BIT);
  if (!state.texture) return;
  if (modeSelect.value === "stereo") {
    for (const [i, eye] of [[0, "left"], [1, "right"]]) {
      gl.viewport(i * w / 2, 0, w / 2, h);
      drawEye(desktopClipToDir(w / 2 / h), eyeRows(eye));
    }
  } else {
    gl.viewport(0, 0, w, h);
    drawEye(desktopClipToDir(w / h), eyeRows("left"));
  }
}

// Where a world point is on the desktop view, CSS pixels; null behind the viewer.
function screenOf(p) {
  const d = [p[0] - state.centre[0], p[1] - state.centre[1], p[2] - state.centre[2]];
  const l = [d[0], d[2], -d[1]];
  const m = rotation(state.yaw, state.pitch);
  const v = [0, 1, 2].map((c) => m[c * 4] * l[0] + m[c * 4 + 1] * l[1] + m[c * 4 + 2] * l[2]);
  if (v[2] > -1e-6) return null;
  const ty = Math.tan(state.fovY / 2), tx = ty * canvas.clientWidth / canvas.clientHeight;
  return [(v[0] / -v[2] / tx + 1) / 2 * canvas.clientWidth,
          (1 - v[1] / -v[2] / ty) / 2 * canvas.clientHeight];
}

function drawMeasurements() {
  overlay.width = canvas.clientWidth;
  overlay.height = canvas.clientHeight;
  labels.clearRect(0, 0, overlay.width, overlay.height);
  if (!state.centre || modeSelect.value === "stereo") return;
  labels.strokeStyle = labels.fillStyle = "#ff0";
  labels.lineWidth = 2;
  labels.font = "14px sans-serif";
  const lists = state.measurements.map((m) => m.points);
  if (state.firstPick) lists.push([state.firstPick]);
  state.measurements.forEach((m, i) => { lists[i].label = m.length_m !== undefined ?
    m.length_m.toFixed(3) + " m" : (m.area_m2 !== undefined ? m.area_m2.toFixed(3) + " m²" : ""); });
  for (const points of lists) {
    const at = points.map(screenOf);
    labels.beginPath();
    at.forEach((s, i) => { if (s) { if (i === 0 || !at[i - 1]) labels.moveTo(s[0], s[1]);
                                    else labels.lineTo(s[0], s[1]); } });
    labels.stroke();
    for (const s of at) if (s) labels.fillRect(s[0] - 3, s[1] - 3, 6, 6);
    if (points.label && at[0] && at[at.length - 1])
      labels.fillText(points.label, (at[0][0] + at[at.length - 1][0]) / 2 + 6,
                      (at[0][1] + at[at.length - 1][1]) / 2 - 6);
  }
}

async function pollMeasurements() {
  try {
    // The revision held: the server answers 304 with no body while the list is unchanged.
    const answer = await fetch("measurements", {
      headers: state.revision !== null ? { "X-Pcvr-Revision": state.revision } : {},
      cache: "no-store",
    });
    if (answer.status === 304) return;
    const revision = answer.headers.get("X-Pcvr-Revision");
    if (answer.ok && revision !== state.revision) {
      state.revision = revision;
      state.measurements = (await answer.json()).measurements;
      requestDraw();
    }
  } catch (e) {
    status.textContent = "measurements: " + e;
  }
}

async function pickAndMeasure(direction) {
  const azimuth = Math.atan2(-direction[0], direction[1]) * 180 / Math.PI;
  const elevation = Math.atan2(direction[2], Math.hypot(direction[0], direction[1])) * 180 / Math.PI;
  const [x, y, z] = state.centre;
  const answer = await fetch("pick?" + new URLSearchParams({ x, y, z, azimuth, elevation }));
  const hit = await answer.json();
  if (!hit.hit) { status.textContent = "nothing there to measure"; return; }
  if (!state.firstPick) { state.firstPick = hit.point; requestDraw(); return; }
  const body = JSON.stringify({ kind: "distance", points: [state.firstPick, hit.point] });
  state.firstPick = null;
  const posted = await fetch("measurements", { method: "POST", body,
                                               headers: { "Content-Type": "application/json" } });
  if (!posted.ok) status.textContent = await posted.text();
  pollMeasurements();
}

function requestDraw() {
  if (!xrSession) requestAnimationFrame(() => { draw(); drawMeasurements(); });
}

async function loadPanorama() {
  if (state.loading) return;
  state.loading = true;
  const stereo = modeSelect.value === "stereo" || xrSession !== null;
  const [x, y, z] = state.centre;
  const query = new URLSearchParams({ x, y, z, width: widthSelect.value,
                                      stereo: stereo ? "1" : "0", style: styleSelect.value });
  status.textContent = "drawing…";
  try {
    const answer = await fetch("panorama?" + query);
    if (!answer.ok) throw new Error(answer.status + " " + (await answer.text()));
    const image = await createImageBitmap(await answer.blob());
    if (!state.texture) state.texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, state.texture);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, image);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    state.stereo = stereo;
    status.textContent = "at " + state.centre.map((v) => v.toFixed(2)).join(", ") + " (" +
                         (answer.headers.get("X-Pcvr-Render-Ms") || "cached") + " ms)";
    document.body.dataset.loaded = String(Number(document.body.dataset.loaded || 0) + 1);
  } catch (e) {
    status.textContent = String(e);
  }
  state.loading = false;
  requestDraw();
}

// Moving: a step of two metres (in world units) towards a direction, kept level.
function moveTowards(direction) {
  const h = Math.hypot(direction[0], direction[1]);
  if (h < 1e-6) return;
  const step = 2.0 / state.scene.unit_to_metre;
  state.centre = [state.centre[0] + step * direction[0] / h,
                  state.centre[1] + step * direction[1] / h, state.centre[2]];
  loadPanorama();
}

let drag = null;
canvas.addEventListener("pointerdown", (e) => {
  drag = { x: e.clientX, y: e.clientY, yaw: state.yaw, pitch: state.pitch, moved: false };
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  if (Math.abs(dx) + Math.abs(dy) > 4) drag.moved = true;
  const perPixel = state.fovY / canvas.clientHeight;
  state.yaw = drag.yaw + dx * perPixel;
  state.pitch = Math.max(-1.5, Math.min(1.5, drag.pitch + dy * perPixel));
  requestDraw();
});
canvas.addEventListener("pointerup", (e) => {
  if (drag && !drag.moved) {
    const r = canvas.getBoundingClientRect();
    const direction = directionAt(2 * (e.clientX - r.left) / r.width - 1,
                                  1 - 2 * (e.clientY - r.top) / r.height);
    if (measureBox.checked) pickAndMeasure(direction);
    else moveTowards(direction);
  }
  drag = null;
});
window.addEventListener("deviceorientation", (e) => {
  if (e.alpha === null || drag) return;
  state.yaw = e.alpha * Math.PI / 180;
  state.pitch = Math.max(-1.5, Math.min(1.5, (e.beta - 90) * Math.PI / 180));
  requestDraw();
});
window.addEventListener("resize", requestDraw);
modeSelect.addEventListener("change", loadPanorama);
widthSelect.addEventListener("change", loadPanorama);
styleSelect.addEventListener("change", loadPanorama);

// WebXR: each eye's view direction from its projection and orientation, its half of the stereo
// panorama; select moves towards where the viewer looks.
let xrSession = null;
async function enterVr() {
  xrSession = await navigator.xr.requestSession("immersive-vr");
  await gl.makeXRCompatible();
  xrSession.updateRenderState({ baseLayer: new XRWebGLLayer(xrSession, gl) });
  const space = await xrSession.requestReferenceSpace("local");
  xrSession.addEventListener("end", () => { xrSession = null; requestDraw(); });
  xrSession.addEventListener("select", (e) => {
    const pose = e.frame.getViewerPose(space);
    if (!pose) return;
    const m = multiply(rotation(state.yaw, 0), pose.transform.matrix);
    moveTowards([-m[8], m[10], 0]);
  });
  loadPanorama();
  const frame = (time, xrFrame) => {
    xrSession.requestAnimationFrame(frame);
    const pose = xrFrame.getViewerPose(space);
    const layer = xrSession.renderState.baseLayer;
    gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
    gl.clear(gl.COLOR_BUFFER_BIT);
    if (!pose || !state.texture) return;
    for (const view of pose.views) {
      const vp = layer.getViewport(view);
      gl.viewport(vp.x, vp.y, vp.width, vp.height);
      const turn = view.transform.inverse.matrix.slice();
      turn[12] = turn[13] = turn[14] = 0;
      const clipToDir = multiply(rotation(state.yaw, 0),
                                 invert(multiply(view.projectionMatrix, turn)));
      drawEye(clipToDir, eyeRows(view.eye));
    }
  };
  xrSession.requestAnimationFrame(frame);
}
if (navigator.xr) {
  navigator.xr.isSessionSupported("immersive-vr").then((ok) => {
    xrButton.hidden = !ok;
  });
  xrButton.addEventListener("click", enterVr);
}

fetch("scene").then((r) => r.json()).then((scene) => {
  state.scene = scene;
  // The scene's named styles (its "styles" block) come first in the menu, beside the effect
  // styles every scene has.
  (scene.styles || []).slice().reverse().forEach((name) => {
    const option = document.createElement("option");
    option.value = name;
    option.textContent = name;
    styleSelect.insertBefore(option, styleSelect.firstChild);
  });
  styleSelect.value = "scene";
  state.centre = scene.start;
  loadPanorama();
  pollMeasurements();
  setInterval(pollMeasurements, 2000);
});
