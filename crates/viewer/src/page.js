// gid replay page: plays back link poses computed by gid-viewer (Rust, gid-rbd forward
// kinematics). Everything it needs is in this file: the data (#gid-data), three.js (global
// THREE), this script. It makes no network request.
//
// Test hook, window.gidReplay (for browser tests and scripting):
//   ready            true once the scene is built (also set when WebGL is missing)
//   webgl            whether a WebGL renderer could be made
//   visualCount      number of URDF <visual> elements the page was given
//   fallbackCount    how many of them are inertia-box stand-ins for meshes not read
//   sceneObjectCount() robot visual objects actually in the three.js scene (one per visual)
//   frameCount, duration, startTime
//   time()           the animation time [s];  playing();  speed()
//   play(), pause(), seek(t), setSpeed(s) (clamped to 0.25..4), setFollow(bool)
//   view(az, el, r)  camera azimuth, elevation [rad] about the orbit target, distance [m]
//   framesRendered() WebGL frames drawn so far
//   checkCount, jumpToCheck(i)  (seeks to the start of check i's window)
//   overlayCounts()  {arrows, targets, contacts, boxes, com}
//   errors           messages of uncaught errors seen by the page
//
// Live mode (`gid serve`, the data carries `live`): the frames come over a WebSocket from the
// server that served the page; the replay's playback controls give way to pause/resume,
// reset, a 0.1x-1x speed and the drag spring's stiffness. A left press on the robot grabs the
// link under the pointer and drags it: the server pulls the grab point toward the pointer's ray
// with a spring (drawn as the `drag` arrow); elsewhere the mouse moves the camera. Test hook,
// window.gidLive:
//   ready, connected()   the scene is built; the WebSocket is open
//   state()              the last state message (t, paused, speed, stiffness, grab, links...)
//   screenPoint(link)    a viewport pixel {x, y} whose pick ray hits `link`, or null
//   pick(x, y)           the link under viewport pixel (x, y), or null
//   send(msg)            sends a message object to the server (what the controls send)
(function () {
  'use strict';
  const errors = [];
  window.addEventListener('error', (e) => errors.push(String(e.message)));
  const D = JSON.parse(document.getElementById('gid-data').textContent);

  // ---- decoding -------------------------------------------------------------------------
  function bytes(s) {
    const bin = atob(s);
    const u = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    return u.buffer;
  }
  const f32 = (s) => new Float32Array(bytes(s));
  const i16 = (s) => new Int16Array(bytes(s));
  const times = f32(D.times);
  const P = f32(D.positions);
  const LIVE = D.live || null;
  // Live frames overwrite frame 0 with float quaternions.
  const R = LIVE ? Float32Array.from(i16(D.rotations), (x) => x / 32767) : i16(D.rotations);
  const NB = D.bodies;
  const NF = D.frames;
  let t0 = times[0];
  let t1 = times[NF - 1];

  // ---- layout ---------------------------------------------------------------------------
  const el = (tag, attrs, parent, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  };
  const bar = el('div', { id: 'bar' }, document.body);
  el('h1', {}, bar, D.scenario);
  const playBtn = el('button', { id: 'play' }, bar, 'Pause');
  const slider = el('input', { id: 'scrub', type: 'range', min: t0, max: t1, step: 'any', value: t0 }, bar);
  const clock = el('span', { id: 'clock' }, bar);
  const spLabel = el('label', {}, bar, 'speed ');
  const speedSel = el('select', { id: 'speed' }, spLabel);
  for (const s of [0.25, 0.5, 1, 2, 4]) {
    const o = el('option', { value: s }, speedSel, s + '×');
    if (s === 1) o.selected = true;
  }
  const live = {};
  if (LIVE) {
    for (const e of [playBtn, slider, spLabel]) e.style.display = 'none';
    live.pause = el('button', { id: 'live-pause' }, bar, 'Pause');
    live.reset = el('button', { id: 'live-reset' }, bar, 'Reset');
    const l = el('label', {}, bar, 'speed ');
    live.speed = el('select', { id: 'live-speed' }, l);
    for (const s of LIVE.speeds) el('option', { value: s }, live.speed, s + '×');
    const k = el('label', { title: 'the drag spring: force = stiffness × distance from the grab point to the mouse ray' }, bar, 'spring ');
    live.stiffness = el('input', { id: 'live-stiffness', type: 'number', min: LIVE.stiffness.min, max: LIVE.stiffness.max, step: 50, value: LIVE.stiffness.value, style: 'width:70px' }, k);
    k.appendChild(document.createTextNode(' N/m'));
    live.status = el('span', { id: 'live-status' }, bar, 'connecting…');
  }
  const fLabel = el('label', {}, bar);
  const followBox = el('input', { id: 'follow', type: 'checkbox' }, fLabel);
  fLabel.appendChild(document.createTextNode(' follow'));
  const main = el('div', { id: 'main' }, document.body);
  const view = el('div', { id: 'view' }, main);
  const labels = el('div', { id: 'labels' }, view);
  const legend = el('div', { id: 'legend' }, view);
  const nogl = el('div', { id: 'nogl' }, view, 'WebGL is not available in this browser: the 3D view cannot be drawn.');
  const side = el('div', { id: 'side' }, main);
  const chartWrap = el('div', { id: 'chartwrap' }, document.body);
  const chart = el('canvas', { id: 'chart' }, chartWrap);

  // ---- state ----------------------------------------------------------------------------
  let time = t0, playing = !LIVE, speed = 1, follow = false, selCheck = -1;
  let rendered = 0;
  let renderer = null;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    renderer = null;
  }
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xd5dbe5);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);
  camera.up.set(0, 0, 1);
  if (renderer) {
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    view.insertBefore(renderer.domElement, labels);
  } else {
    nogl.style.display = 'flex';
  }

  // ---- world ----------------------------------------------------------------------------
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(3, -2, 5);
  scene.add(sun);
  // The floor is drawn first and writes no depth, so the grid on it never z-fights with it.
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(20, 20), new THREE.MeshStandardMaterial({ color: 0xf4f5f8, roughness: 1, depthWrite: false }));
  floor.position.z = -0.002;
  floor.renderOrder = -1;
  scene.add(floor);
  // Floor grid, 0.5 m squares over 20 m, in the x-y plane, built from 0.5 m segments: a long
  // segment that passes behind the camera is dropped whole by some software rasterizers
  // (SwiftShader), which would hide the grid near the robot.
  {
    const pts = [], cols = [], major = new THREE.Color(0x7d8698), minor = new THREE.Color(0xaab2c0);
    for (let i = -20; i <= 20; i++) {
      const c = i === 0 ? major : minor;
      for (let j = -20; j < 20; j++) {
        const a = j * 0.5, b = a + 0.5, u = i * 0.5;
        pts.push(a, u, 0, b, u, 0, u, a, 0, u, b, 0);
        for (let k = 0; k < 4; k++) cols.push(c.r, c.g, c.b);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(cols, 3));
    scene.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true })));
  }
  const axes = new THREE.AxesHelper(0.5);
  scene.add(axes);

  const color = (c) => new THREE.Color().setRGB(c[0], c[1], c[2], THREE.SRGBColorSpace);
  const material = (c, translucent) => new THREE.MeshStandardMaterial({
    color: color(c), roughness: 0.7, metalness: 0.05,
    transparent: translucent || c[3] < 1, opacity: translucent ? 0.35 : c[3],
    depthWrite: !(translucent || c[3] < 1),
  });

  // Robot: one group per body, one mesh per visual.
  const bodyGroups = [];
  for (let b = 0; b < NB; b++) {
    const g = new THREE.Group();
    g.matrixAutoUpdate = true;
    scene.add(g);
    bodyGroups.push(g);
  }
  let fallbackCount = 0;
  for (const v of D.visuals) {
    let geom;
    let translucent = false;
    if (v.type === 'box' || v.type === 'inertia') {
      geom = new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
      if (v.type === 'inertia') { translucent = true; fallbackCount++; }
    } else if (v.type === 'cylinder') {
      geom = new THREE.CylinderGeometry(v.radius, v.radius, v.length, 28);
      geom.rotateX(Math.PI / 2); // URDF cylinders lie along z, three's along y
    } else if (v.type === 'sphere') {
      geom = new THREE.SphereGeometry(v.radius, 28, 18);
    } else if (v.type === 'mesh') {
      geom = new THREE.BufferGeometry();
      geom.setAttribute('position', new THREE.BufferAttribute(f32(v.triangles), 3));
      geom.computeVertexNormals();
    } else {
      continue;
    }
    const mesh = new THREE.Mesh(geom, material(v.color, translucent));
    mesh.position.set(v.p[0], v.p[1], v.p[2]);
    mesh.quaternion.set(v.q[0], v.q[1], v.q[2], v.q[3]);
    mesh.userData.gidVisual = v.link;
    if (translucent) {
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geom),
        new THREE.LineBasicMaterial({ color: 0x8a4b00 }));
      mesh.add(edges);
    }
    bodyGroups[v.body].add(mesh);
  }

  // Scene boxes.
  const boxes = D.scene.map((b) => {
    const m = new THREE.Mesh(new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]), material(b.color, false));
    scene.add(m);
    return { m, data: f32(b.data), moving: b.moving, name: b.name };
  });

  // Arrows: a shaft and one head (force) or two (torque), unit length along +y, then scaled.
  const Y = new THREE.Vector3(0, 1, 0);
  function makeArrow(hex, heads) {
    const g = new THREE.Group();
    const mat = new THREE.MeshStandardMaterial({ color: hex, roughness: 0.5 });
    const shaft = new THREE.Mesh(new THREE.CylinderGeometry(0.008, 0.008, 1, 10), mat);
    g.add(shaft);
    const hs = [];
    for (let i = 0; i < heads; i++) {
      const h = new THREE.Mesh(new THREE.ConeGeometry(0.022, 0.05, 14), mat);
      g.add(h);
      hs.push(h);
    }
    scene.add(g);
    const dir = new THREE.Vector3();
    return {
      g,
      set(px, py, pz, vx, vy, vz, len) {
        dir.set(vx, vy, vz);
        const n = dir.length();
        if (!(n > 1e-9) || !(len > 1e-4)) { g.visible = false; return; }
        g.visible = true;
        dir.divideScalar(n);
        g.position.set(px, py, pz);
        g.quaternion.setFromUnitVectors(Y, dir);
        const head = Math.min(0.05, len * 0.4);
        shaft.scale.set(1, Math.max(len - head, 1e-4), 1);
        shaft.position.set(0, (len - head) / 2, 0);
        hs.forEach((h, i) => { h.scale.setScalar(head / 0.05); h.position.set(0, len - head / 2 - i * head * 0.8, 0); });
      },
    };
  }
  const maxNorm = (data, stride, off) => {
    let m = 0;
    for (let k = 0; k + stride <= data.length; k += stride) {
      const n = Math.hypot(data[k + off], data[k + off + 1], data[k + off + 2]);
      if (n > m) m = n;
    }
    return m;
  };
  const ARROW_LEN = 0.45; // [m] drawn for the largest force or torque of its kind
  const kindColor = { force: 0xd9480f, torque: 0x7b2cbf };
  const arrows = D.arrows.map((a) => ({ a, data: f32(a.data), view: makeArrow(kindColor[a.kind] || 0xd9480f, a.kind === 'torque' ? 2 : 1), label: el('div', { class: 'lbl' }, labels) }));
  const kindMax = {};
  for (const a of arrows) kindMax[a.a.kind] = Math.max(kindMax[a.a.kind] || 0, maxNorm(a.data, 6, 3));
  if (LIVE) Object.assign(kindMax, LIVE.scale); // fixed scales: live frames come one by one
  const contacts = D.contacts.map((c) => ({ c, data: f32(c.data), view: makeArrow(0x2b8a3e, 1) }));
  let contactMax = 0;
  for (const c of contacts) contactMax = Math.max(contactMax, maxNorm(c.data, 6, 3));

  // Ghost targets: translucent axes and a small sphere.
  const targets = D.targets.map((t) => {
    const g = new THREE.Group();
    const ax = new THREE.AxesHelper(0.12);
    ax.material.transparent = true;
    ax.material.opacity = 0.55;
    g.add(ax);
    g.add(new THREE.Mesh(new THREE.SphereGeometry(0.015, 12, 8),
      new THREE.MeshBasicMaterial({ color: 0x1971c2, transparent: true, opacity: 0.6, depthTest: false })));
    g.renderOrder = 10;
    scene.add(g);
    return { t, g, data: f32(t.data), label: el('div', { class: 'lbl' }, labels, t.name) };
  });

  // Centre of mass, its ground projection and the line between.
  let com = null;
  if (D.com) {
    // Drawn over the robot (no depth test): the centre of mass is usually inside a body.
    const ball = new THREE.Mesh(new THREE.SphereGeometry(0.025, 16, 12), new THREE.MeshBasicMaterial({ color: 0xf59f00, depthTest: false }));
    ball.renderOrder = 10;
    const ring = new THREE.Mesh(new THREE.RingGeometry(0.02, 0.035, 24), new THREE.MeshBasicMaterial({ color: 0xf59f00, side: THREE.DoubleSide }));
    const lineGeom = new THREE.BufferGeometry();
    lineGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6), 3));
    const line = new THREE.Line(lineGeom, new THREE.LineDashedMaterial({ color: 0xf59f00, dashSize: 0.03, gapSize: 0.02 }));
    scene.add(ball, ring, line);
    com = { data: f32(D.com), ball, ring, line };
  }

  // ---- legend and checks ----------------------------------------------------------------
  const sw = (hex, text) => {
    const s = el('span', { class: 'sw' }, legend);
    s.style.background = '#' + hex.toString(16).padStart(6, '0');
    legend.appendChild(document.createTextNode(text));
  };
  legend.appendChild(document.createTextNode(D.robot + ': ' + D.visuals.length + ' visuals, ' + (LIVE ? 'live' : NF + ' frames')));
  if (kindMax.force) sw(kindColor.force, 'force (' + ARROW_LEN + ' m = ' + kindMax.force.toFixed(1) + ' N)');
  if (kindMax.torque) sw(kindColor.torque, 'torque (' + ARROW_LEN + ' m = ' + kindMax.torque.toFixed(2) + ' N·m)');
  if (contactMax) sw(0x2b8a3e, 'contact (' + ARROW_LEN + ' m = ' + contactMax.toFixed(1) + ' N)');
  if (targets.length) sw(0x1971c2, 'targets');
  if (com) sw(0xf59f00, 'centre of mass');
  for (const n of D.notes) el('div', { class: 'note' }, legend, n);
  if (fallbackCount) el('div', { class: 'note' }, legend, 'translucent boxes with brown edges: inertia boxes standing in for meshes');

  if (LIVE) {
    el('h2', {}, side, 'Live');
    for (const t of [
      'Press the left button on any link and drag: a spring pulls the point you grabbed toward the mouse ray (dashed line; the arrow is its force). The controller feels it only through its sensors. Release to let go.',
      'Elsewhere: left drag orbits, right or shift drag pans, the wheel zooms.',
      'One tab drags at a time; every tab watches. Blue ghost frames: where the checked links started (the strip chart plots their distance from it).',
    ]) el('p', { class: 'v' }, side, t);
  }
  if (!LIVE) el('h2', {}, side, 'Checks');
  const fmt = (x) => (x === null || x === undefined) ? '—' : (Math.abs(x) >= 100 || Math.abs(x) < 0.01 && x !== 0 ? x.toExponential(2) : x.toFixed(3));
  const checkEls = D.checks.map((c, i) => {
    const d = el('div', { class: 'check ' + (c.pass ? 'pass' : 'fail'), title: c.window ? 'jump to ' + c.window[0].toFixed(2) + '–' + c.window[1].toFixed(2) + ' s' : '' }, side);
    el('div', {}, d, (c.pass ? '✔ ' : '✘ ') + c.name);
    el('div', { class: 'v' }, d, fmt(c.value) + ' (threshold ' + fmt(c.threshold) + ')' + (c.window ? ', ' + c.window[0].toFixed(2) + '–' + c.window[1].toFixed(2) + ' s' : ''));
    d.addEventListener('click', () => jumpToCheck(i));
    return d;
  });
  if (!D.checks.length && !LIVE) el('div', { class: 'v' }, side, 'no checks');

  // ---- orbit camera (left drag: orbit; right or shift drag: pan; wheel: zoom) -------------
  const orbit = { target: new THREE.Vector3(), r: 2.4, az: -1.1, el: 0.38 };
  {
    let zmin = Infinity, zmax = -Infinity;
    for (let b = 0; b < NB; b++) { const z = P[3 * b + 2]; zmin = Math.min(zmin, z); zmax = Math.max(zmax, z); }
    const root = D.root;
    orbit.target.set(P[3 * root], P[3 * root + 1], Math.max(0.2, (zmin + zmax) / 2));
    orbit.r = Math.max(1.2, 2.6 * (zmax - Math.min(zmin, 0) + 0.3));
  }
  function placeCamera() {
    const c = Math.cos(orbit.el);
    camera.position.set(orbit.target.x + orbit.r * c * Math.cos(orbit.az), orbit.target.y + orbit.r * c * Math.sin(orbit.az), orbit.target.z + orbit.r * Math.sin(orbit.el));
    camera.lookAt(orbit.target);
  }
  let drag = null;
  const dom = renderer ? renderer.domElement : view;
  dom.addEventListener('contextmenu', (e) => e.preventDefault());
  dom.addEventListener('pointerdown', (e) => {
    dom.setPointerCapture(e.pointerId);
    if (LIVE && e.button === 0 && !e.shiftKey && liveGrab(e)) return;
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
  });
  dom.addEventListener('pointerup', () => { drag = null; if (LIVE) liveRelease(); });
  dom.addEventListener('pointermove', (e) => {
    if (LIVE && liveDrag(e)) return;
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const s = orbit.r * 0.0015;
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
      orbit.target.addScaledVector(right, -dx * s).addScaledVector(up, dy * s);
    } else {
      orbit.az -= dx * 0.008;
      orbit.el = Math.max(-1.45, Math.min(1.45, orbit.el + dy * 0.008));
    }
  });
  dom.addEventListener('wheel', (e) => { e.preventDefault(); orbit.r = Math.max(0.2, Math.min(60, orbit.r * Math.exp(e.deltaY * 0.001))); }, { passive: false });

  // ---- strip chart ----------------------------------------------------------------------
  const series = D.series.map((s, i) => ({ s, data: LIVE ? [] : f32(s.data), color: ['#1971c2', '#e8590c', '#2f9e44', '#9c36b5', '#c2255c', '#0c8599', '#5c940d', '#862e9c'][i % 8] }));
  const lanes = [];
  for (const s of series) {
    let lane = lanes.find((l) => l.unit === s.s.unit);
    if (!lane) { lane = { unit: s.s.unit, items: [], lo: Infinity, hi: -Infinity }; lanes.push(lane); }
    lane.items.push(s);
  }
  let chartTimes = times, chartN = NF;
  function laneRanges() {
    for (const l of lanes) {
      l.lo = Infinity; l.hi = -Infinity;
      for (const s of l.items) for (let k = 0; k < chartN; k++) { const v = s.data[k]; if (Number.isFinite(v)) { l.lo = Math.min(l.lo, v); l.hi = Math.max(l.hi, v); } }
      if (!(l.hi >= l.lo)) { l.lo = -1; l.hi = 1; }
      if (l.hi - l.lo < 1e-12) { l.lo -= 1e-3; l.hi += 1e-3; }
    }
  }
  const PADL = 64, PADR = 10;
  let chartBg = null;
  const tx = (t, w) => PADL + (t - t0) / Math.max(t1 - t0, 1e-9) * (w - PADL - PADR);
  function drawChartBackground() {
    const w = chart.clientWidth, h = chart.clientHeight, dpr = window.devicePixelRatio || 1;
    chart.width = Math.max(1, Math.round(w * dpr));
    chart.height = Math.max(1, Math.round(h * dpr));
    chartBg = document.createElement('canvas');
    chartBg.width = chart.width; chartBg.height = chart.height;
    const c = chartBg.getContext('2d');
    c.scale(dpr, dpr);
    c.fillStyle = '#fff'; c.fillRect(0, 0, w, h);
    laneRanges();
    c.font = '11px system-ui, sans-serif';
    if (selCheck >= 0 && D.checks[selCheck].window) {
      const [a, b] = D.checks[selCheck].window;
      c.fillStyle = D.checks[selCheck].pass ? 'rgba(46,139,87,0.12)' : 'rgba(192,57,43,0.12)';
      c.fillRect(tx(a, w), 0, Math.max(1, tx(b, w) - tx(a, w)), h);
    }
    if (!lanes.length) { c.fillStyle = '#888'; c.fillText('no series', PADL, h / 2); }
    const lh = (h - 18) / Math.max(lanes.length, 1);
    lanes.forEach((l, li) => {
      const top = 4 + li * lh, bot = top + lh - 6;
      const y = (v) => bot - (v - l.lo) / (l.hi - l.lo) * (bot - top);
      c.strokeStyle = '#dde'; c.beginPath(); c.moveTo(PADL, bot + 0.5); c.lineTo(w - PADR, bot + 0.5); c.stroke();
      if (l.lo < 0 && l.hi > 0) { c.strokeStyle = '#ccd'; c.beginPath(); c.moveTo(PADL, y(0)); c.lineTo(w - PADR, y(0)); c.stroke(); }
      c.fillStyle = '#555';
      c.fillText(fmt(l.hi) + ' ' + l.unit, 4, top + 10);
      c.fillText(fmt(l.lo), 4, bot);
      let lx = PADL + 6;
      for (const s of l.items) {
        c.strokeStyle = s.color; c.lineWidth = 1.3; c.beginPath();
        let pen = false;
        for (let k = 0; k < chartN; k++) {
          const v = s.data[k];
          if (!Number.isFinite(v)) { pen = false; continue; }
          const X = tx(chartTimes[k], w), Yv = y(v);
          if (pen) c.lineTo(X, Yv); else c.moveTo(X, Yv);
          pen = true;
        }
        c.stroke();
        c.fillStyle = s.color; c.fillText(s.s.name, lx, top + 10);
        lx += c.measureText(s.s.name).width + 14;
      }
    });
    c.fillStyle = '#555';
    for (let k = 0; k <= 8; k++) { const t = t0 + (t1 - t0) * k / 8; c.fillText(t.toFixed(1) + ' s', tx(t, w) - 12, h - 3); }
  }
  function drawChart() {
    if (!chartBg || chartBg.width !== Math.round(chart.clientWidth * (window.devicePixelRatio || 1))) drawChartBackground();
    const c = chart.getContext('2d');
    const dpr = window.devicePixelRatio || 1;
    c.setTransform(1, 0, 0, 1, 0, 0);
    c.drawImage(chartBg, 0, 0);
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (LIVE) return;
    const X = tx(time, chart.clientWidth);
    c.strokeStyle = '#d6336c'; c.lineWidth = 1.5; c.beginPath(); c.moveTo(X, 0); c.lineTo(X, chart.clientHeight - 14); c.stroke();
  }
  chart.addEventListener('pointerdown', (e) => {
    if (LIVE) return;
    const r = chart.getBoundingClientRect();
    const t = t0 + (e.clientX - r.left - PADL) / Math.max(r.width - PADL - PADR, 1) * (t1 - t0);
    seek(t);
  });

  // ---- playback -------------------------------------------------------------------------
  function frameAt(t) {
    // Largest k with times[k] <= t (binary search), and the fraction to the next frame.
    let lo = 0, hi = NF - 1;
    if (t <= times[0]) return [0, 0];
    if (t >= times[hi]) return [hi, 0];
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (times[mid] <= t) lo = mid; else hi = mid; }
    const span = times[lo + 1] - times[lo];
    return [lo, span > 0 ? (t - times[lo]) / span : 0];
  }
  const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
  const tmp = new THREE.Vector3();
  const lerp = (a, b, s) => a + (b - a) * s;
  function label(div, text, x, y, z) {
    tmp.set(x, y, z).project(camera);
    if (tmp.z > 1 || !renderer) { div.style.display = 'none'; return; }
    div.style.display = '';
    div.textContent = text;
    div.style.left = ((tmp.x + 1) / 2 * view.clientWidth) + 'px';
    div.style.top = ((1 - tmp.y) / 2 * view.clientHeight) + 'px';
  }
  let lastRoot = null;
  function apply() {
    const [k, s] = frameAt(time);
    const k2 = Math.min(k + 1, NF - 1);
    for (let b = 0; b < NB; b++) {
      const i = 3 * (k * NB + b), j = 3 * (k2 * NB + b);
      bodyGroups[b].position.set(lerp(P[i], P[j], s), lerp(P[i + 1], P[j + 1], s), lerp(P[i + 2], P[j + 2], s));
      const a = 4 * (k * NB + b), c = 4 * (k2 * NB + b);
      qa.set(R[a], R[a + 1], R[a + 2], R[a + 3]).normalize();
      qb.set(R[c], R[c + 1], R[c + 2], R[c + 3]).normalize();
      bodyGroups[b].quaternion.slerpQuaternions(qa, qb, s);
    }
    const root = bodyGroups[D.root].position;
    if (follow && lastRoot) {
      orbit.target.x += root.x - lastRoot.x;
      orbit.target.y += root.y - lastRoot.y;
    }
    lastRoot = root.clone();
    placeCamera();
    camera.updateMatrixWorld();
    for (const b of boxes) {
      const o = b.moving ? 7 * k : 0;
      const d = b.data;
      b.m.position.set(d[o], d[o + 1], d[o + 2]);
      b.m.quaternion.set(d[o + 3], d[o + 4], d[o + 5], d[o + 6]).normalize();
    }
    for (const a of arrows) {
      const d = a.data, o = 6 * k;
      const n = Math.hypot(d[o + 3], d[o + 4], d[o + 5]);
      const len = ARROW_LEN * n / (kindMax[a.a.kind] || 1);
      a.view.set(d[o], d[o + 1], d[o + 2], d[o + 3], d[o + 4], d[o + 5], len);
      if (a.view.g.visible) {
        const u = len / n;
        label(a.label, a.a.name + ' ' + n.toFixed(a.a.kind === 'torque' ? 2 : 1) + ' ' + a.a.unit, d[o] + d[o + 3] * u, d[o + 1] + d[o + 4] * u, d[o + 2] + d[o + 5] * u);
      } else a.label.style.display = 'none';
    }
    for (const c of contacts) {
      const d = c.data, o = 6 * k;
      const n = Math.hypot(d[o + 3], d[o + 4], d[o + 5]);
      c.view.set(d[o], d[o + 1], d[o + 2], d[o + 3], d[o + 4], d[o + 5], ARROW_LEN * n / (contactMax || 1));
    }
    for (const t of targets) {
      const d = t.data, o = 7 * k;
      if (!Number.isFinite(d[o])) { t.g.visible = false; t.label.style.display = 'none'; continue; }
      t.g.visible = true;
      t.g.position.set(d[o], d[o + 1], d[o + 2]);
      t.g.quaternion.set(d[o + 3], d[o + 4], d[o + 5], d[o + 6]).normalize();
      label(t.label, t.t.name, d[o], d[o + 1], d[o + 2]);
    }
    if (com) {
      const d = com.data, o = 3 * k;
      const vis = Number.isFinite(d[o]);
      com.ball.visible = com.ring.visible = com.line.visible = vis;
      if (vis) {
        com.ball.position.set(d[o], d[o + 1], d[o + 2]);
        com.ring.position.set(d[o], d[o + 1], 0.002);
        const p = com.line.geometry.attributes.position;
        p.setXYZ(0, d[o], d[o + 1], d[o + 2]); p.setXYZ(1, d[o], d[o + 1], 0.002);
        p.needsUpdate = true;
        com.line.computeLineDistances();
      }
    }
    clock.textContent = LIVE ? 't = ' + time.toFixed(2) + ' s' : 't = ' + time.toFixed(2) + ' / ' + t1.toFixed(2) + ' s';
    if (document.activeElement !== slider) slider.value = time;
  }
  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
    if (renderer) renderer.setSize(w, h);
    chartBg = null;
  }
  window.addEventListener('resize', resize);

  function play() { playing = true; playBtn.textContent = 'Pause'; }
  function pause() { playing = false; playBtn.textContent = 'Play'; }
  function seek(t) { time = Math.max(t0, Math.min(t1, Number(t) || t0)); }
  function setSpeed(s) { speed = Math.max(0.25, Math.min(4, Number(s) || 1)); speedSel.value = String(speed); }
  function setFollow(f) { follow = !!f; followBox.checked = follow; }
  function jumpToCheck(i) {
    const c = D.checks[i];
    if (!c) return;
    checkEls.forEach((e, j) => e.classList.toggle('sel', j === i));
    selCheck = i;
    chartBg = null;
    if (c.window) seek(c.window[0]);
  }
  playBtn.addEventListener('click', () => (playing ? pause() : play()));
  slider.addEventListener('input', () => seek(slider.value));
  speedSel.addEventListener('change', () => setSpeed(speedSel.value));
  followBox.addEventListener('change', () => setFollow(followBox.checked));
  window.addEventListener('keydown', (e) => { if (e.key === ' ' && e.target === document.body) { e.preventDefault(); playing ? pause() : play(); } });

  let last = null;
  function tick(now) {
    if (last !== null && playing && !LIVE) {
      time += Math.min((now - last) / 1000, 0.1) * speed;
      if (time > t1) time = t0 + ((time - t0) % Math.max(t1 - t0, 1e-9)); // loop
    }
    last = now;
    apply();
    if (renderer) { renderer.render(scene, camera); rendered++; }
    drawChart();
    requestAnimationFrame(tick);
  }
  resize();
  apply();
  requestAnimationFrame(tick);

  // ---- live mode (gid serve) --------------------------------------------------------------
  let ws = null, wsOpen = false, lastState = null, myId = null, grabbing = false, note = null;
  const raycaster = new THREE.Raycaster();
  const robotMeshes = [];
  scene.traverse((o) => { if (o.isMesh && o.userData.gidVisual !== undefined) robotMeshes.push(o); });
  const springLine = new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]),
    new THREE.LineDashedMaterial({ color: 0xd9480f, dashSize: 0.02, gapSize: 0.015, depthTest: false }));
  springLine.renderOrder = 11;
  // The spring's other end: the point of the mouse ray it pulls toward.
  const springEnd = new THREE.Mesh(new THREE.SphereGeometry(0.012, 12, 8), new THREE.MeshBasicMaterial({ color: 0xd9480f, depthTest: false }));
  springEnd.renderOrder = 11;
  springLine.visible = springEnd.visible = false;
  scene.add(springLine, springEnd);
  const histT = [];
  const v3 = (v) => [v.x, v.y, v.z];
  // The world ray through viewport pixel (x, y) of the 3D view.
  function rayAt(x, y) {
    const r = dom.getBoundingClientRect();
    raycaster.setFromCamera(new THREE.Vector2((x / r.width) * 2 - 1, 1 - (y / r.height) * 2), camera);
    return raycaster.ray;
  }
  function pickAt(x, y) {
    camera.updateMatrixWorld();
    scene.updateMatrixWorld();
    rayAt(x, y);
    const hit = raycaster.intersectObjects(robotMeshes, false)[0];
    return hit ? { link: hit.object.userData.gidVisual, point: hit.point } : null;
  }
  function send(m) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(m)); }
  const inView = (e) => { const r = dom.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; };
  function liveGrab(e) {
    const [x, y] = inView(e);
    const h = pickAt(x, y);
    if (!h) return false;
    const ray = rayAt(x, y);
    send({ type: 'grab', link: h.link, point: v3(h.point), origin: v3(ray.origin), direction: v3(ray.direction) });
    grabbing = true;
    return true;
  }
  function liveDrag(e) {
    if (!grabbing) return false;
    const ray = rayAt(...inView(e));
    send({ type: 'drag', origin: v3(ray.origin), direction: v3(ray.direction) });
    return true;
  }
  function liveRelease() { if (grabbing) { grabbing = false; send({ type: 'release' }); } }
  // A client pixel whose pick ray hits `link`: its visuals' centres, then rings around them.
  function screenPoint(link) {
    const r = dom.getBoundingClientRect();
    camera.updateMatrixWorld();
    scene.updateMatrixWorld();
    for (const m of robotMeshes.filter((o) => o.userData.gidVisual === link)) {
      if (!m.geometry.boundingSphere) m.geometry.computeBoundingSphere();
      const c = m.geometry.boundingSphere.center.clone().applyMatrix4(m.matrixWorld).project(camera);
      const cx = (c.x + 1) / 2 * r.width, cy = (1 - c.y) / 2 * r.height;
      for (let rad = 0; rad <= 12; rad += 2) {
        for (let a = 0; a < (rad ? 8 : 1); a++) {
          const x = cx + rad * Math.cos(a * Math.PI / 4), y = cy + rad * Math.sin(a * Math.PI / 4);
          const h = pickAt(x, y);
          if (h && h.link === link) return { x: x + r.left, y: y + r.top };
        }
      }
    }
    return null;
  }
  function onState(m) {
    lastState = m;
    P.set(m.p);
    R.set(m.r);
    arrows.forEach((a, i) => a.data.set(m.arrows[i]));
    targets.forEach((g, i) => { if (m.targets[i]) g.data.set(m.targets[i]); else g.data[0] = NaN; });
    if (com) { if (m.com) com.data.set(m.com); else com.data[0] = NaN; }
    if (histT.length && m.t < histT[histT.length - 1]) { histT.length = 0; for (const s of series) s.data.length = 0; }
    histT.push(m.t);
    series.forEach((s, i) => s.data.push(m.series[i] === null ? NaN : m.series[i]));
    while (histT.length > 2 && histT[0] < m.t - LIVE.window_s) { histT.shift(); for (const s of series) s.data.shift(); }
    chartTimes = histT; chartN = histT.length;
    t1 = Math.max(m.t, LIVE.window_s); t0 = t1 - LIVE.window_s;
    time = m.t;
    chartBg = null;
    const g = m.grab;
    springLine.visible = springEnd.visible = !!g;
    if (g) {
      springEnd.position.set(...g.target);
      springLine.geometry.setFromPoints([new THREE.Vector3(...g.point), new THREE.Vector3(...g.target)]);
      springLine.computeLineDistances();
    }
    live.pause.textContent = m.paused ? 'Resume' : 'Pause';
    live.speed.value = String(m.speed);
    if (document.activeElement !== live.stiffness) live.stiffness.value = m.stiffness;
    let text = (m.paused ? 'paused' : 'running at ' + m.speed + '×') + (m.lagging ? ' (behind: ' + m.achieved.toFixed(2) + '×)' : '') + ' · ' + m.viewers + (m.viewers === 1 ? ' tab' : ' tabs');
    if (g) text += ' · ' + (g.holder === myId ? 'you drag ' : 'another tab drags ') + g.link + ' with ' + Math.hypot(...g.force).toFixed(1) + ' N';
    if (m.diverged) text += ' · the simulation diverged: reset';
    if (note && performance.now() < note.until) text = note.text;
    live.status.textContent = text;
  }
  function startLive() {
    live.pause.addEventListener('click', () => send({ type: lastState && lastState.paused ? 'resume' : 'pause' }));
    live.reset.addEventListener('click', () => send({ type: 'reset' }));
    live.speed.addEventListener('change', () => send({ type: 'speed', value: Number(live.speed.value) }));
    live.stiffness.addEventListener('change', () => send({ type: 'stiffness', value: Number(live.stiffness.value) }));
    ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + LIVE.ws);
    ws.onopen = () => { wsOpen = true; };
    ws.onclose = () => { wsOpen = false; live.status.textContent = 'disconnected (the server stopped?)'; };
    ws.onmessage = (e) => {
      const m = JSON.parse(e.data);
      if (m.type === 'state') onState(m);
      else if (m.type === 'hello') myId = m.id;
      else if (m.type === 'refused') note = { text: m.message, until: performance.now() + 3000 };
    };
    window.gidLive = {
      ready: true,
      connected: () => wsOpen,
      state: () => lastState,
      id: () => myId,
      screenPoint,
      pick(x, y) { const r = dom.getBoundingClientRect(); const h = pickAt(x - r.left, y - r.top); return h ? h.link : null; },
      send,
    };
  }
  if (LIVE) startLive();

  window.gidReplay = {
    ready: true,
    webgl: !!renderer,
    visualCount: D.visuals.length,
    fallbackCount,
    sceneObjectCount() { let n = 0; scene.traverse((o) => { if (o.userData.gidVisual !== undefined) n++; }); return n; },
    frameCount: NF,
    startTime: t0,
    duration: t1 - t0,
    time: () => time,
    playing: () => playing,
    speed: () => speed,
    play, pause, seek, setSpeed, setFollow,
    // Camera: azimuth and elevation [rad] about the orbit target, distance [m].
    view(az, el, r) { orbit.az = az; orbit.el = el; if (r) orbit.r = r; },
    framesRendered: () => rendered,
    checkCount: D.checks.length,
    jumpToCheck,
    overlayCounts: () => ({ arrows: arrows.length, targets: targets.length, contacts: contacts.length, boxes: boxes.length, com: com ? 1 : 0 }),
    errors,
  };
})();
