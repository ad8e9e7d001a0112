// lcdr-viewer's page: a three.js scene of the LCDR (frame {O}, z up, metres) and live plots,
// fed by the viewer's WebSocket (/ws) with JSON frames (libs/viewer/include/lcdr/viewer/scene.h).
// The first frame ("full") carries the geometry, the path, the whole history and the events;
// later frames only what is new. #lcdr-test holds what the page shows, for the end-to-end test.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';

const ERROR_GAIN = 50;            // the error vector is drawn this many times longer
const PLOT_WINDOW_S = 20;         // plots show the last 20 s of sensor time
const MAX_HISTORY = 4000;
const $ = (id) => document.getElementById(id);
$('gain').textContent = ERROR_GAIN;

// ---- scene -------------------------------------------------------------------------------
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2229);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 50);
camera.up.set(0, 0, 1);
camera.position.set(1.6, -1.9, 0.5);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, -0.4);
scene.add(new THREE.AmbientLight(0xffffff, 0.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, -2, 3);
scene.add(sun);

const world = new THREE.Group();
scene.add(world);
const estimate = new THREE.Mesh(new THREE.BoxGeometry(0.08, 0.08, 0.03), new THREE.MeshStandardMaterial({ color: 0x3fb0ff }));
estimate.visible = false;
world.add(estimate);
const truth = new THREE.Group();   // the attachment polygon at the true pose (wireframe)
truth.visible = false;
world.add(truth);
const desired = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: 0x7bd88f }));
desired.visible = false;
world.add(desired);
const errorArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.01, 0xffd166, 0.015, 0.01);
errorArrow.visible = false;
world.add(errorArrow);

const pathLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x7bd88f }));
world.add(pathLine);
const trailPositions = new Float32Array(MAX_HISTORY * 3);
const trailGeometry = new THREE.BufferGeometry();
trailGeometry.setAttribute('position', new THREE.BufferAttribute(trailPositions, 3));
trailGeometry.setDrawRange(0, 0);
const trailLine = new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({ color: 0xff9f1c }));
trailLine.frustumCulled = false;
world.add(trailLine);

let geometry = null;
let frameGroup = null;
const cables = [];    // {taut: Line, slack: Line}
const tautMaterials = [];
const slackMaterial = new THREE.LineDashedMaterial({ color: 0xb0b0b0, dashSize: 0.02, gapSize: 0.015 });

function tensionColour(level) {
  // t_min blue -> t_max red, through green-yellow
  const c = new THREE.Color();
  c.setHSL((1 - Math.min(1, Math.max(0, level))) * 0.62, 0.95, 0.55);
  return c;
}

function v3(a) { return new THREE.Vector3(a[0], a[1], a[2]); }

function buildGeometry(g) {
  geometry = g;
  if (frameGroup) world.remove(frameGroup);
  for (const c of cables) { world.remove(c.taut); world.remove(c.slack); }
  cables.length = 0;
  frameGroup = new THREE.Group();
  const anchorMat = new THREE.MeshStandardMaterial({ color: 0xcfd6df });
  const anchors = g.cables.map((c) => v3(c.p_OA));
  for (const a of anchors) {
    const s = new THREE.Mesh(new THREE.SphereGeometry(0.012, 12, 8), anchorMat);
    s.position.copy(a);
    frameGroup.add(s);
  }
  // The frame: the hull of the anchors' upper and lower rings as lines, and the workspace box.
  const zs = anchors.map((a) => a.z);
  const zTop = Math.max(...zs);
  const zBottom = Math.min(...zs);
  const ring = (pts) => {
    const sorted = pts.slice().sort((p, q) => Math.atan2(p.y, p.x) - Math.atan2(q.y, q.x));
    sorted.push(sorted[0]);
    return new THREE.Line(new THREE.BufferGeometry().setFromPoints(sorted), new THREE.LineBasicMaterial({ color: 0x5c6672 }));
  };
  const top = anchors.filter((a) => Math.abs(a.z - zTop) < 1e-6);
  const bottom = anchors.filter((a) => Math.abs(a.z - zBottom) < 1e-6);
  if (top.length > 2) frameGroup.add(ring(top));
  if (bottom.length > 2) frameGroup.add(ring(bottom));
  const lo = v3(g.workspace_min_m), hi = v3(g.workspace_max_m);
  const box = new THREE.Box3Helper(new THREE.Box3(lo, hi), 0x39414c);
  frameGroup.add(box);
  world.add(frameGroup);
  controls.target.copy(lo.clone().add(hi).multiplyScalar(0.5));
  // The platform's attachment polygon (in {m}) for the truth pose.
  truth.clear();
  const bs = g.cables.map((c) => v3(c.p_MB));
  const mat = new THREE.LineBasicMaterial({ color: 0xffffff });
  for (let i = 0; i < bs.length; ++i) {
    for (let j = i + 1; j < bs.length; ++j) {
      truth.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints([bs[i], bs[j]]), mat));
    }
  }
  for (let i = 0; i < g.cables.length; ++i) {
    const m = new THREE.LineBasicMaterial({ color: 0x2f7bff });
    tautMaterials[i] = m;
    const taut = new THREE.Line(new THREE.BufferGeometry().setFromPoints([anchors[i], anchors[i]]), m);
    const slack = new THREE.Line(new THREE.BufferGeometry().setFromPoints([anchors[i], anchors[i]]), slackMaterial);
    taut.frustumCulled = slack.frustumCulled = false;
    slack.visible = false;
    world.add(taut);
    world.add(slack);
    cables.push({ taut, slack, anchor: anchors[i] });
  }
}

// ---- state kept by the page ----------------------------------------------------------------
let history = [];    // rows [t, x, y, z, |e|, T1..T9, latency_us]
let events = [];
let last = null;     // the newest frame
let frames = 0, fullFrames = 0, errors = 0;
const arrivals = [];
let pathPoints = 0;

function resetState() {
  history = [];
  events = [];
  trailGeometry.setDrawRange(0, 0);
}

function applyFrame(f) {
  if (f.full) {
    ++fullFrames;
    resetState();
    buildGeometry(f.geometry);
  }
  if (!geometry) return;
  last = f;
  if (f.path) {
    pathLine.geometry.dispose();
    pathLine.geometry = new THREE.BufferGeometry().setFromPoints(f.path.points.map(v3));
    pathPoints = f.path.points.length;
  }
  for (const row of f.history) history.push(row);
  if (history.length > MAX_HISTORY) history.splice(0, history.length - MAX_HISTORY);
  for (const e of f.events) events.push(e);
  if (events.length > 400) events.splice(0, events.length - 400);
  for (let i = 0; i < history.length; ++i) {
    trailPositions[3 * i] = history[i][1];
    trailPositions[3 * i + 1] = history[i][2];
    trailPositions[3 * i + 2] = history[i][3];
  }
  trailGeometry.attributes.position.needsUpdate = true;
  trailGeometry.setDrawRange(0, history.length);

  if (f.estimate) {
    estimate.visible = true;
    estimate.position.set(f.estimate.p_OM[0], f.estimate.p_OM[1], f.estimate.p_OM[2]);
    estimate.material.opacity = f.estimate.stale ? 0.4 : 1;
    estimate.material.transparent = !!f.estimate.stale;
  }
  if (f.truth) {
    truth.visible = true;
    truth.position.set(f.truth.p_OM[0], f.truth.p_OM[1], f.truth.p_OM[2]);
    const q = f.truth.q_wxyz;
    truth.quaternion.set(q[1], q[2], q[3], q[0]);
  }
  if (f.cables) {
    f.cables.forEach((c, i) => {
      const line = cables[i];
      if (!line) return;
      const b = v3(c.p_OB);
      const target = c.slack ? line.slack : line.taut;
      line.taut.visible = !c.slack;
      line.slack.visible = c.slack;
      target.geometry.setFromPoints([line.anchor, b]);
      if (c.slack) target.computeLineDistances();
      if (!c.slack && c.level !== null) tautMaterials[i].color.copy(tensionColour(c.level));
    });
  }
  if (f.controller) {
    desired.visible = true;
    desired.position.set(...f.controller.p_OD);
    const e = v3(f.controller.error_m);
    const len = e.length() * ERROR_GAIN;
    if (f.estimate && len > 1e-5) {
      errorArrow.visible = true;
      errorArrow.position.copy(estimate.position);
      errorArrow.setDirection(e.clone().normalize());
      errorArrow.setLength(len, Math.min(0.015, 0.4 * len), Math.min(0.01, 0.3 * len));
    } else {
      errorArrow.visible = false;
    }
  }
  updatePanel(f);
}

// ---- panel ---------------------------------------------------------------------------------
const fmt = (a, k = 1000, d = 1) => (a ? a.map((x) => (x * k).toFixed(d)).join(', ') : '-');
function updatePanel(f) {
  const c = f.controller;
  $('mode').textContent = c ? c.mode : '-';
  $('mode').className = c ? (c.mode === 'TRACK' ? 'ok' : 'warn') : '';
  $('reason').textContent = c ? c.reason : '';
  $('est').textContent = f.estimate ? `${fmt(f.estimate.p_OM)} mm ${f.estimate.health}` : '-';
  $('truth').textContent = f.truth ? `${fmt(f.truth.p_OM)} mm` : 'no SIM_TRUTH';
  $('desired').textContent = c ? `${fmt(c.p_OD)} mm` : '-';
  $('err').textContent = c ? `${(c.error_norm_m * 1000).toFixed(3)} mm (${c.solve})` : '-';
  $('tsrc').textContent = f.tension_source || '-';
  const l = f.latency;
  $('lat').textContent = l.samples ? `p50 ${l.p50_us.toFixed(0)} p99 ${l.p99_us.toFixed(0)} max ${l.max_us.toFixed(0)} us` : '-';
  $('rate').textContent = `${rate().toFixed(1)} Hz, t = ${f.t_s.toFixed(2)} s`;
  const rows = f.processes.map((p) => {
    const cls = p.state === 'RUNNING' ? 'ok' : (p.state === 'STARTING' || p.state === 'STOPPING' ? 'warn' : 'bad');
    const err = p.last_error ? p.last_error.replace(/[<>&]/g, '') : '';
    return `<tr><td>${p.name}</td><td class="${cls}">${p.state}</td><td>${p.age_s.toFixed(1)} s</td><td title="${err}">${err.slice(0, 24)}</td></tr>`;
  });
  $('procs').innerHTML = rows.join('');
  const app = f.app || {};
  $('control').hidden = !app.control_enabled;
  if (app.log) {
    $('player').hidden = false;
    $('play').textContent = app.log.playing ? 'pause' : 'play';
    if (!scrubbing) $('scrub').value = String(Math.round(1000 * app.log.position_s / Math.max(1e-9, app.log.duration_s)));
    if (document.activeElement !== $('speed') && Number($('speed').value) !== app.log.speed) {
      const match = [...$('speed').options].find((o) => Number(o.value) === app.log.speed);
      if (match) $('speed').value = match.value;
    }
    $('ppos').textContent = `${app.log.position_s.toFixed(1)} / ${app.log.duration_s.toFixed(1)} s x${app.log.speed}`;
  }
}

// ---- plots ---------------------------------------------------------------------------------
const CABLE_COLOURS = ['#e6194b', '#f58231', '#ffe119', '#bfef45', '#3cb44b', '#42d4f4', '#4363d8', '#911eb4', '#f032e6'];
function sizeCanvas(cv) {
  const w = cv.clientWidth, h = cv.clientHeight;
  if (cv.width !== w || cv.height !== h) { cv.width = w; cv.height = h; }
  return [w, h];
}
function plot(id, series, colours, t0, t1, marks = []) {
  const cv = $(id);
  const [w, h] = sizeCanvas(cv);
  const g = cv.getContext('2d');
  g.fillStyle = '#181c22';
  g.fillRect(0, 0, w, h);
  let lo = Infinity, hi = -Infinity;
  for (const s of series) for (const [, y] of s) if (Number.isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
  if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
  if (hi - lo < 1e-9) { hi += 0.5; lo -= 0.5; }
  const X = (t) => 34 + (w - 38) * (t - t0) / Math.max(1e-9, t1 - t0);
  const Y = (y) => h - 12 - (h - 18) * (y - lo) / (hi - lo);
  for (const m of marks) {
    g.fillStyle = m.kind === 'TRACK' || m.kind === 'OK' ? 'rgba(123,216,143,0.35)' : 'rgba(255,90,90,0.45)';
    g.fillRect(X(m.t_s) - 1, 0, 2, h);
  }
  g.fillStyle = '#8b949e';
  g.font = '10px sans-serif';
  g.fillText(hi.toPrecision(3), 2, 10);
  g.fillText(lo.toPrecision(3), 2, h - 12);
  g.fillText(`${t0.toFixed(1)} s`, 34, h - 1);
  g.fillText(`${t1.toFixed(1)} s`, w - 40, h - 1);
  series.forEach((s, k) => {
    g.strokeStyle = colours[k % colours.length];
    g.beginPath();
    let pen = false;
    for (const [t, y] of s) {
      if (!Number.isFinite(y)) { pen = false; continue; }
      if (pen) g.lineTo(X(t), Y(y)); else g.moveTo(X(t), Y(y));
      pen = true;
    }
    g.stroke();
  });
}
function drawPlots() {
  if (!last) return;
  const t1 = last.t_s, t0 = Math.max(history.length ? history[0][0] : t1, t1 - PLOT_WINDOW_S);
  const rows = history.filter((r) => r[0] >= t0);
  const marks = events.filter((e) => e.t_s >= t0);
  plot('plot-err', [rows.map((r) => [r[0], r[4] * 1000])], ['#ffd166'], t0, t1, marks);
  const n = geometry ? geometry.cables.length : 9;
  const ten = [];
  for (let k = 0; k < n; ++k) ten.push(rows.map((r) => [r[0], r[5 + k]]));
  plot('plot-ten', ten, CABLE_COLOURS, t0, t1, marks);
  plot('plot-lat', [rows.map((r) => [r[0], r[5 + n]])], ['#42d4f4'], t0, t1, marks);
  // Timeline: the whole history with its HOLD / fault events, labelled.
  const cv = $('timeline');
  const [w, h] = sizeCanvas(cv);
  const g = cv.getContext('2d');
  g.fillStyle = '#181c22';
  g.fillRect(0, 0, w, h);
  const a = history.length ? history[0][0] : t1, b = Math.max(t1, a + 1e-3);
  const X = (t) => 4 + (w - 8) * (t - a) / (b - a);
  g.fillStyle = '#2f3640';
  g.fillRect(X(t0), h / 2 - 3, X(t1) - X(t0), 6);
  g.font = '10px sans-serif';
  const shown = events.filter((e) => e.t_s >= a).slice(-12);
  shown.forEach((e, i) => {
    const bad = !(e.kind === 'TRACK' || e.kind === 'OK');
    g.fillStyle = bad ? '#ff5a5a' : '#7bd88f';
    g.fillRect(X(e.t_s) - 1, 4, 3, h - 8);
    g.fillText(`${e.t_s.toFixed(1)} ${e.kind}`, Math.min(X(e.t_s) + 3, w - 70), 12 + (i % Math.max(1, Math.floor((h - 14) / 11))) * 11);
  });
  g.fillStyle = '#8b949e';
  g.fillText(`${a.toFixed(1)} s`, 4, h - 2);
  g.fillText(`${b.toFixed(1)} s`, w - 44, h - 2);
}

function rate() {
  if (arrivals.length < 2) return 0;
  return (arrivals.length - 1) / ((arrivals[arrivals.length - 1] - arrivals[0]) / 1000);
}

// ---- test hook: what the page shows ---------------------------------------------------------
function writeTestState() {
  const s = {
    now_ms: performance.now(), frames, fullFrames, errors, rate_hz: rate(), pathPoints, trailPoints: history.length, events: events.length,
    mode: last && last.controller ? last.controller.mode : null,
    estimate_shown: estimate.visible ? [estimate.position.x, estimate.position.y, estimate.position.z] : null,
    estimate_sensor_utime: last && last.estimate ? last.estimate.sensor_utime : null,
    estimate_seq: last && last.estimate ? last.estimate.seq : null,
    processes: last ? last.processes.map((p) => `${p.name}:${p.state}`) : [],
    cables_drawn: cables.length,
  };
  $('lcdr-test').textContent = JSON.stringify(s);
}

// ---- connection ----------------------------------------------------------------------------
let ws = null;
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $('conn').textContent = 'live'; $('conn').className = 'ok'; };
  ws.onclose = () => {
    $('conn').textContent = 'disconnected'; $('conn').className = 'bad';
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    let f;
    try { f = JSON.parse(ev.data); } catch (e) { ++errors; return; }
    if (f.type === 'frame') {
      ++frames;
      const now = performance.now();
      arrivals.push(now);
      while (arrivals.length > 2 && now - arrivals[0] > 2000) arrivals.shift();
      applyFrame(f);
      dirty = true;
      writeTestState();
    } else if (f.type === 'ack' || f.type === 'error') {
      $('ack').textContent = f.type === 'ack' ? `${f.cmd} ${f.result} ${f.reason || ''}` : `error: ${f.reason}`;
    }
  };
}
const send = (o) => { if (ws && ws.readyState === 1) ws.send(JSON.stringify(o)); };
$('hold').onclick = () => send({ cmd: 'hold' });
$('stop').onclick = () => send({ cmd: 'stop' });
$('play').onclick = () => send({ cmd: last && last.app && last.app.log && last.app.log.playing ? 'pause' : 'play' });
$('speed').onchange = () => send({ cmd: 'speed', value: Number($('speed').value) });
let scrubbing = false;
$('scrub').oninput = () => { scrubbing = true; };
$('scrub').onchange = () => {
  scrubbing = false;
  if (last && last.app && last.app.log) send({ cmd: 'seek', t_s: last.app.log.duration_s * Number($('scrub').value) / 1000 });
};

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = '100%';
  renderer.domElement.style.height = '100%';
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', () => { resize(); dirty = true; });
resize();
// Draws only when something changed (a frame arrived, the view was moved), at most ~30 times a
// second: the page must stay light on an operator's machine (and on a software renderer).
let dirty = true;
let lastDraw = 0;
controls.addEventListener('change', () => { dirty = true; });
function animate(now) {
  requestAnimationFrame(animate);
  controls.update();
  if (!dirty || now - lastDraw < 30) return;
  dirty = false;
  lastDraw = now;
  renderer.render(scene, camera);
  drawPlots();
}
requestAnimationFrame(animate);
connect();
