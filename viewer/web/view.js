// The page: a three.js scene of the ground (grid, north, home, mission) and each vehicle,
// fed either by a replay (the whole flight from /scene.json, played here) or live (the
// state the server sends on /ws at the page's rate). window.quadsitlView is the test hook:
// it reports what was rendered, read back from the drawn objects through the camera.
import {
  AmbientLight, BufferGeometry, CanvasTexture, Color, DirectionalLight, GridHelper, Line,
  LineBasicMaterial, LineLoop, Mesh, MeshBasicMaterial, PerspectiveCamera, RingGeometry,
  Scene, SphereGeometry, Sprite, SpriteMaterial, Vector3, WebGLRenderer,
} from '/three.bundle.js';
import { toNed, toWorld, yawOf } from '/ned.js';
import { Vehicle } from '/vehicle.js';
import { Plots } from '/plots.js';

const HISTORY = 5000; // live samples kept per vehicle for the plots
const TEXTS_SHOWN = 12;
// The chase camera's distance behind the vehicle and height above it, in vehicle spans.
const CHASE_DISTANCE_SPANS = 14;
const CHASE_HEIGHT_SPANS = 5;
// The camera follows height only beyond this many spans, so a climb shows as a climb on
// screen and the vehicle stays in view (the chase distance sees about ±6 spans).
const HEIGHT_DEADBAND_SPANS = 3;

const container = document.getElementById('scene');
const statusBox = document.getElementById('status');
const banner = document.getElementById('banner');
const texts = document.getElementById('texts');

const scene = new Scene();
scene.background = new Color(0x1b1f24);
scene.add(new AmbientLight(0xffffff, 1.2));
const sun = new DirectionalLight(0xffffff, 1.5);
sun.position.set(10, 30, 10);
scene.add(sun);
const camera = new PerspectiveCamera(50, 1, 0.05, 2000);
const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
container.appendChild(renderer.domElement);

function drawGround() {
  const grid = new GridHelper(400, 400, 0x546e7a, 0x2f3a42);
  scene.add(grid);
  // North: a red line from home and an N.
  const north = new Line(new BufferGeometry().setFromPoints([toWorld([0, 0, 0]), toWorld([30, 0, 0])]),
                         new LineBasicMaterial({ color: 0xff5252 }));
  scene.add(north);
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const g = c.getContext('2d');
  g.fillStyle = '#ff5252';
  g.font = 'bold 56px sans-serif';
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText('N', 32, 34);
  const label = new Sprite(new SpriteMaterial({ map: new CanvasTexture(c) }));
  label.position.copy(toWorld([31, 0, -0.5]));
  label.scale.set(2, 2, 1);
  scene.add(label);
  const home = new Mesh(new RingGeometry(0.35, 0.5, 32), new MeshBasicMaterial({ color: 0x00e676 }));
  home.rotation.x = -Math.PI / 2;
  home.position.y = 0.01;
  scene.add(home);
  return home;
}

// Each vehicle's drawn plan (system id -> its objects and, for the test hook, its markers
// by kind), so one vehicle's new plan neither replaces nor clears another's.
const plans = new Map();
function drawMission(systemId, mission) {
  // Each marker owns its geometry and material: freed with it, so redrawn plans do not pile
  // up on the GPU.
  for (const o of plans.get(systemId)?.objects ?? []) {
    scene.remove(o);
    o.geometry.dispose();
    o.material.dispose();
  }
  const objects = [];
  const add = o => { objects.push(o); scene.add(o); return o; };
  const points = (list, colour, radius) => list.map(p => {
    const m = new Mesh(new SphereGeometry(radius, 12, 8), new MeshBasicMaterial({ color: colour }));
    m.position.copy(toWorld(p));
    return add(m);
  });
  if (mission.waypoints_ned_m.length > 1) {
    add(new Line(new BufferGeometry().setFromPoints(mission.waypoints_ned_m.map(toWorld)),
                 new LineBasicMaterial({ color: 0x40c4ff })));
  }
  const waypoints = points(mission.waypoints_ned_m, 0x40c4ff, 0.25);
  // Inclusion regions orange, exclusions red, a little above the grid so they show.
  const fence = mission.fence.filter(f => f.ned_m.length > 2).map(f => add(new LineLoop(
    new BufferGeometry().setFromPoints(f.ned_m.map(([n, e, d]) => toWorld([n, e, d - 0.05]))),
    new LineBasicMaterial({ color: f.inclusion ? 0xff9100 : 0xff1744 }))));
  const rally = points(mission.rally_ned_m, 0xea80fc, 0.3);
  plans.set(systemId, { objects, waypoints, fence, rally });
}

/** Each vehicle's drawn markers, by system id: each one's place read back from the object,
 *  NED from home and screen pixel. */
function probePlans(w, h) {
  const at = m => {
    const world = new Vector3();
    m.getWorldPosition(world);
    return { ned_m: toNed(world), screen: Vehicle.pixel(world, camera, w, h) };
  };
  const probed = {};
  for (const [id, p] of plans) {
    probed[id] = {
      waypoints: p.waypoints.map(at),
      rally: p.rally.map(at),
      fence: p.fence.map(l => ({
        vertices: l.geometry.attributes.position.count,
        ned_m: [...Array(l.geometry.attributes.position.count).keys()].map(
          i => toNed(new Vector3().fromBufferAttribute(l.geometry.attributes.position, i))),
      })),
    };
  }
  return probed;
}

const vehicles = new Map(); // system id -> Vehicle
const histories = new Map(); // system id -> samples (live) or the track (replay)
const labels = document.body;
const plots = new Plots();
let shownTexts = [];
let framesRendered = 0;
let lastSize = [0, 0];
const cameraTarget = new Vector3();
let cameraPlaced = false;

function vehicleFor(model) {
  if (!vehicles.has(model.system_id)) {
    vehicles.set(model.system_id, new Vehicle(model, scene, labels));
    if (!histories.has(model.system_id)) histories.set(model.system_id, []);
  }
  return vehicles.get(model.system_id);
}

function addTexts(events) {
  for (const e of events) shownTexts.push(`${e.t_s.toFixed(1)} s  sys ${e.system_id}  ${e.text}`);
  shownTexts = shownTexts.slice(-TEXTS_SHOWN);
  texts.replaceChildren(...shownTexts.map(t => {
    const d = document.createElement('div');
    d.textContent = t;
    return d;
  }));
}

function showStatus(now) {
  const lines = [];
  const failsafes = [];
  for (const v of vehicles.values()) {
    const s = v.sample;
    if (!s) continue;
    if (s.failsafe) failsafes.push(`sys ${v.model.system_id} ${s.mode || '?'}`);
    lines.push(`sys ${v.model.system_id}  ${s.mode || '?'}  ${s.armed ? 'ARMED' : 'disarmed'}  `
      + `t ${s.t_s.toFixed(1)} s  alt ${(-s.position_ned_m[2]).toFixed(1)} m`);
  }
  statusBox.textContent = lines.join('\n') || 'waiting for the vehicle…';
  // Which vehicles, and the mode each failsafe put it in.
  banner.style.display = failsafes.length ? 'block' : 'none';
  banner.textContent = failsafes.length ? `FAILSAFE  ${failsafes.join(' · ')}` : '';
  const first = vehicles.keys().next();
  if (!first.done) plots.draw(histories.get(first.value) ?? [], now);
}

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  if (w !== lastSize[0] || h !== lastSize[1]) {
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = `${w}px`;
    renderer.domElement.style.height = `${h}px`;
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    lastSize = [w, h];
  }
}

// A chase camera behind the first vehicle, along its heading, so its right is screen right.
function placeCamera() {
  const first = vehicles.values().next();
  if (first.done || !first.value.sample) return;
  const v = first.value;
  const p = v.group.position;
  if (!cameraPlaced) { cameraTarget.copy(p); cameraPlaced = true; }
  cameraTarget.x = p.x;
  cameraTarget.z = p.z;
  const band = HEIGHT_DEADBAND_SPANS * v.span;
  cameraTarget.y = Math.max(p.y - band, Math.min(p.y + band, cameraTarget.y));
  const yaw = yawOf(v.sample.attitude);
  const forward = toWorld([Math.cos(yaw), Math.sin(yaw), 0]);
  camera.position.copy(cameraTarget).addScaledVector(forward, -CHASE_DISTANCE_SPANS * v.span);
  camera.position.y += CHASE_HEIGHT_SPANS * v.span;
  camera.lookAt(cameraTarget);
  camera.updateMatrixWorld(true);
}

function render() {
  resize();
  placeCamera();
  renderer.render(scene, camera);
  const [w, h] = lastSize;
  for (const v of vehicles.values()) v.placeLabel(camera, w, h);
  framesRendered += 1;
  rendered = {
    frames_rendered: framesRendered,
    viewport: [w, h],
    home_screen: Vehicle.pixel(homeMarker.position, camera, w, h),
    vehicles: [...vehicles.values()].map(v => v.probe(camera, w, h)),
    plans: probePlans(w, h),
    banner: banner.style.display === 'none' ? null : banner.textContent,
    plots: plots.probe(),
    // World to clip space (column-major), so a check can project a point of its own.
    view_projection: camera.projectionMatrix.clone()
      .multiply(camera.matrixWorldInverse).toArray(),
    replay: replay.active
      ? { t_s: replay.t, start_s: replay.start, end_s: replay.end, index: replay.index,
          count: replay.count, playing: replay.playing, speed: replay.speed,
          events: replay.events.length }
      : null,
  };
}

// ---- replay ----

const replay = {
  active: false, playing: false, speed: 1, t: 0, start: 0, end: 0, index: 0, count: 0,
  lastWall: null,
};

/** The index of the last sample at or before `t` (0 when none). */
function sampleAt(samples, t) {
  let lo = 0, hi = samples.length - 1;
  if (hi < 0 || samples[0].t_s > t) return 0;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (samples[mid].t_s <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function seek(t, jumped) {
  replay.t = Math.max(replay.start, Math.min(replay.end, t));
  for (const [id, v] of vehicles) {
    const track = histories.get(id);
    if (!track.length) continue;
    const i = sampleAt(track, replay.t);
    if (jumped) {
      v.clearTrail();
      // The trail so far, thinned to what the buffer holds.
      const step = Math.max(1, Math.ceil(i / 2000));
      for (let k = 0; k < i; k += step) { v.show(track[k]); v.extendTrail(); }
    }
    v.show(track[i]);
    v.extendTrail();
    if (id === vehicles.keys().next().value) { replay.index = i; replay.count = track.length; }
  }
  document.getElementById('scrub').value = String(replay.t);
  document.getElementById('clock').textContent =
    `${replay.t.toFixed(1)} / ${replay.end.toFixed(1)} s`;
}

function setPlaying(on) {
  replay.playing = on;
  replay.lastWall = null;
  if (on && replay.t >= replay.end) seek(replay.start, true);
  document.getElementById('play').textContent = on ? '❚❚ pause' : '▶ play';
}

async function startReplay() {
  const s = await (await fetch('/scene.json')).json();
  replay.active = true;
  let start = Infinity, end = -Infinity;
  for (const track of s.tracks) {
    vehicleFor(track.vehicle);
    histories.set(track.vehicle.system_id, track.samples);
    if (track.samples.length) {
      start = Math.min(start, track.samples[0].t_s);
      end = Math.max(end, track.samples[track.samples.length - 1].t_s);
    }
  }
  replay.start = isFinite(start) ? start : 0;
  replay.end = isFinite(end) ? end : 0;
  for (const track of s.tracks) drawMission(track.vehicle.system_id, track.mission);
  const scrub = document.getElementById('scrub');
  scrub.min = String(replay.start);
  scrub.max = String(replay.end);
  // The slider keeps its value to fewer digits than the replay's end (122.1 for
  // 122.10000000000001): at its right end it means the end.
  scrub.addEventListener('input', () => {
    const t = Number(scrub.value);
    seek(t >= replay.end - 1e-6 ? replay.end : t, true);
  });
  document.getElementById('play').addEventListener('click', () => setPlaying(!replay.playing));
  const speed = document.getElementById('speed');
  speed.addEventListener('change', () => { replay.speed = Number(speed.value); });
  const events = document.getElementById('events');
  s.events.forEach((e, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = `${e.t_s.toFixed(1)} s  sys ${e.system_id}  ${e.kind}: ${e.text}`;
    events.appendChild(o);
  });
  events.addEventListener('change', () => {
    if (events.value === '') return;
    const e = s.events[Number(events.value)];
    seek(e.t_s, true);
    addTexts([e]);
  });
  replay.events = s.events;
  document.getElementById('replay').style.display = 'flex';
  seek(replay.start, true);
}

function stepReplay(wallMs) {
  if (!replay.playing) return;
  if (replay.lastWall !== null) {
    const before = replay.t;
    seek(replay.t + (wallMs - replay.lastWall) / 1000 * replay.speed, false);
    addTexts(replay.events.filter(e => e.t_s > before && e.t_s <= replay.t));
    if (replay.t >= replay.end) setPlaying(false);
  }
  replay.lastWall = wallMs;
}

// ---- live ----

function startLive() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onmessage = m => {
    const u = JSON.parse(m.data);
    if (u.type !== 'state') return;
    for (const model of u.vehicles ?? []) vehicleFor(model);
    for (const m of u.missions ?? []) drawMission(m.system_id, m.mission);
    if (u.events) addTexts(u.events);
    for (const s of u.samples) {
      const v = vehicles.get(s.system_id);
      if (!v) continue;
      const h = histories.get(s.system_id);
      if (h.length && h[h.length - 1].t_s === s.t_s) continue;
      h.push(s);
      if (h.length > HISTORY) h.splice(0, h.length - HISTORY);
      v.show(s);
      v.extendTrail();
    }
  };
  ws.onclose = () => { statusBox.textContent = 'the view server has gone'; };
  setInterval(() => { if (ws.readyState === 1) ws.send('{"type":"ping"}'); }, 5000);
}

// ---- the loop and the hook ----

function frame(wallMs) {
  if (replay.active) stepReplay(wallMs);
  const latest = [...vehicles.values()].map(v => v.sample?.t_s ?? -Infinity);
  // The status and plots first, so the hook's record of this frame has them.
  showStatus(replay.active ? replay.t : Math.max(...latest, 0));
  render();
  requestAnimationFrame(frame);
}

// What the last frame drew, read back from the drawn objects right after rendering them.
let rendered = null;

window.quadsitlView = {
  kind: null,
  /** The last rendered frame: each vehicle's drawn position (NED, m) and the screen pixels
   *  of its body and rotors, of home's marker and of each vehicle's plan's markers (by
   *  system id); the camera's
   *  projection; the failsafe banner's text (null when hidden); what each plot drew; the
   *  replay's place. */
  probe() {
    return rendered;
  },
};

const homeMarker = drawGround();
const config = await (await fetch('/config.json')).json();
window.quadsitlView.kind = config.kind;
if (config.kind === 'replay') await startReplay(); else startLive();
requestAnimationFrame(frame);
