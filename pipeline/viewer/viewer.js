// natmus results page: 3D playback (meshcat's bundled three.js) and the data viewer.
// Data: the JSON in <script id="natmus-data"> written by pipeline.viewer.page.page_data.
// Test hooks: window.natmus.{ready, setFrame(i), frame(), plotted(), selectItems([...]),
// setQuantity(q), setColorBy(kind), bodyPosition(name)}.
(function () {
  "use strict";
  const DATA = JSON.parse(document.getElementById("natmus-data").textContent);
  const SCENE = DATA.scene;
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                   "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
  const LABELS = {length: "fiber length", velocity: "fiber velocity", activation: "activation",
                  force: "total force", fhat_ce: "F\u0302_CE", f_ce: "F_CE", f_pe: "F_PE",
                  MA: "M_A (active)", MR: "M_R (resting)", MF: "M_F (fatigued)",
                  RC: "residual capacity", value: "value"};
  const MUSCLE_RADIUS = 0.005;          // as pipeline.viewer.meshcat_live.MUSCLE_RADIUS [m]
  const $ = (id) => document.getElementById(id);

  // ------------------------------------------------------------------ time
  const firstTable = DATA.tables.length ? DATA.tables[0] : null;
  const TIME = SCENE ? SCENE.time : (firstTable ? firstTable.time : [0]);
  const state = {frame: 0, playing: false, colorBy: "activation", table: firstTable,
                 quantity: null, items: [], plotted: []};

  function lowerIndex(arr, t) {          // last index with arr[i] <= t (0 if none)
    let lo = 0, hi = arr.length - 1;
    if (t <= arr[0]) return 0;
    if (t >= arr[hi]) return hi;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (arr[mid] <= t) lo = mid; else hi = mid; }
    return lo;
  }
  function interp(time, values, t) {
    const i = lowerIndex(time, t);
    if (i >= time.length - 1 || time[i + 1] === time[i]) return values[i];
    const a = values[i], b = values[i + 1];
    if (a === null || b === null) return null;
    return a + (b - a) * (t - time[i]) / (time[i + 1] - time[i]);
  }
  function findColumn(key) {            // first table holding column `key`
    for (const tab of DATA.tables) if (key in tab.columns) return tab;
    return null;
  }

  // ------------------------------------------------------------------ colours (same maps as
  // pipeline.viewer.meshcat_live.value_color)
  function colorOf(x, kind) {
    if (x === null || x === undefined || Number.isNaN(x)) return [0.6, 0.6, 0.6];
    const s = Math.min(Math.max(x, 0), 1);
    const lo = kind === "RC" ? [0.9, 0.1, 0.1] : [0.15, 0.3, 0.95];
    const hi = kind === "RC" ? [0.1, 0.75, 0.2] : [0.95, 0.1, 0.1];
    return [0, 1, 2].map((k) => lo[k] + s * (hi[k] - lo[k]));
  }
  function cssRgb(c) { return "rgb(" + c.map((v) => Math.round(255 * v)).join(",") + ")"; }
  function updateColorbar() {
    $("cbar").style.background = "linear-gradient(to right, " + cssRgb(colorOf(0, state.colorBy)) +
      ", " + cssRgb(colorOf(0.5, state.colorBy)) + ", " + cssRgb(colorOf(1, state.colorBy)) + ")";
  }

  // ------------------------------------------------------------------ 3D
  const view = {viewer: null, bodies: [], muscles: [], arrows: []};

  function init3d() {
    if (!SCENE) { document.body.classList.add("no3d"); return; }
    if (!window.MeshCat) { console.error("meshcat bundle missing"); return; }
    const THREE = MeshCat.THREE;
    const pane = $("meshcat-pane");
    const viewer = new MeshCat.Viewer(pane);
    const baseSize = Object.getPrototypeOf(viewer).set_3d_pane_size;
    viewer.set_3d_pane_size = function (w, h) {   // our pane is not the whole window
      baseSize.call(this, w === undefined ? pane.offsetWidth : w, h === undefined ? pane.offsetHeight : h);
    };
    viewer.set_3d_pane_size();
    view.viewer = viewer;
    view.THREE = THREE;

    const up = new THREE.Matrix4();
    if (SCENE.up === "y") up.makeRotationX(Math.PI / 2);
    viewer.set_transform(["natmus"], up.toArray());

    const unitCylinder = new THREE.CylinderGeometry(1, 1, 1, 16);
    const unitCone = new THREE.CylinderGeometry(0, 1, 1, 16);
    const unitSphere = new THREE.SphereGeometry(1, 12, 8);
    const lambert = (color, opacity) => new THREE.MeshLambertMaterial(
      {color: color, opacity: opacity, transparent: opacity < 1});
    const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);
    const Y = new THREE.Vector3(0, 1, 0);

    function placeSegment(mesh, p, q, radius) {
      const d = new THREE.Vector3().subVectors(q, p);
      const len = d.length();
      mesh.visible = len > 0;
      if (len === 0) return;
      mesh.position.copy(p).addScaledVector(d, 0.5);
      mesh.quaternion.setFromUnitVectors(Y, d.divideScalar(len));
      mesh.scale.set(radius, len, radius);
    }
    view.placeSegment = placeSegment;

    SCENE.bodies.forEach((b) => {
      b.shapes.forEach((s, k) => {
        const group = new THREE.Group();
        const mat = lambert(s.color, s.opacity);
        if (s.type === "capsule" || s.type === "cylinder") {
          const a = v3(s.a), c = v3(s.b);
          const shaft = new THREE.Mesh(unitCylinder, mat);
          placeSegment(shaft, a, c, s.radius);
          group.add(shaft);
          if (s.type === "capsule") {
            [a, c].forEach((p) => {
              const end = new THREE.Mesh(unitSphere, mat);
              end.position.copy(p); end.scale.setScalar(s.radius); group.add(end);
            });
          }
        } else if (s.type === "box") {
          const box = new THREE.Mesh(new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]), mat);
          box.position.copy(v3(s.center)); group.add(box);
        } else if (s.type === "sphere") {
          const ball = new THREE.Mesh(unitSphere, mat);
          ball.position.copy(v3(s.center)); ball.scale.setScalar(s.radius); group.add(ball);
        } else if (s.type === "torus") {
          const ring = new THREE.Mesh(new THREE.TorusGeometry(s.outer_radius, s.inner_radius, 16, 32), mat);
          ring.position.copy(v3(s.position));
          ring.quaternion.set(s.quaternion[0], s.quaternion[1], s.quaternion[2], s.quaternion[3]);
          group.add(ring);
        } else if (s.type === "ellipsoid") {
          const ball = new THREE.Mesh(unitSphere, mat);
          ball.position.copy(v3(s.position));
          ball.quaternion.set(s.quaternion[0], s.quaternion[1], s.quaternion[2], s.quaternion[3]);
          ball.scale.set(s.semi_axes[0], s.semi_axes[1], s.semi_axes[2]); group.add(ball);
        } else if (s.type === "mesh") {
          const m = DATA.meshes[b.name + "/" + k];
          if (m) {
            const geom = new THREE.BufferGeometry();
            geom.setAttribute("position", new THREE.Float32BufferAttribute(m.vertices, 3));
            geom.setIndex(m.faces);
            geom.computeVertexNormals();
            group.add(new THREE.Mesh(geom, mat));
          }
        }
        viewer.set_object(["natmus", "bodies", b.name, String(k)], group);
      });
      view.bodies.push({data: b, node: viewer.scene_tree.find(["natmus", "bodies", b.name]).object});
    });

    SCENE.muscles.forEach((m) => {
      const maxK = Math.max(...m.points.map((p) => p.length / 3));
      const mat = lambert(0x888888, 1);
      const group = new THREE.Group();
      const segments = [], joints = [];
      for (let j = 0; j < maxK; j++) {
        if (j < maxK - 1) { const seg = new THREE.Mesh(unitCylinder, mat); segments.push(seg); group.add(seg); }
        const ball = new THREE.Mesh(unitSphere, mat);
        ball.scale.setScalar(MUSCLE_RADIUS * 1.15); joints.push(ball); group.add(ball);
      }
      viewer.set_object(["natmus", "muscles", m.name], group);
      const act = findColumn(m.name + ".activation"), rc = findColumn(m.name + ".RC");
      view.muscles.push({data: m, material: mat, segments: segments, joints: joints,
                         activation: act ? {time: act.time, values: act.columns[m.name + ".activation"]} : null,
                         RC: rc ? {time: rc.time, values: rc.columns[m.name + ".RC"]} : null});
    });

    SCENE.arrows.forEach((a) => {
      const mat = lambert(a.color, 1);
      const group = new THREE.Group();
      const shaft = new THREE.Mesh(unitCylinder, mat), head = new THREE.Mesh(unitCone, mat);
      group.add(shaft); group.add(head);
      viewer.set_object(["natmus", "arrows", a.name], group);
      view.arrows.push({data: a, shaft: shaft, head: head});
    });
    fitCamera();
  }

  function sceneBox() {                 // bounds over all frames, in meshcat's z-up world
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const add = (x, y, z) => {
      const p = SCENE.up === "y" ? [x, -z, y] : [x, y, z];
      for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    };
    const THREE = view.THREE, pose = new THREE.Matrix4(), one = new THREE.Vector3(1, 1, 1);
    SCENE.bodies.forEach((b) => {
      const keys = [];                                  // [local point, padding]
      b.shapes.forEach((s, k) => {
        if (s.a) { keys.push([s.a, s.radius], [s.b, s.radius]); }
        else if (s.size) { keys.push([s.center, 0.5 * Math.hypot(...s.size)]); }
        else if (s.center) { keys.push([s.center, s.radius]); }
        else if (s.semi_axes) { keys.push([s.position, Math.max(...s.semi_axes)]); }
        else if (s.outer_radius) { keys.push([s.position, s.outer_radius + s.inner_radius]); }
        else if (DATA.meshes[b.name + "/" + k]) {
          const v = DATA.meshes[b.name + "/" + k].vertices;
          const mlo = [Infinity, Infinity, Infinity], mhi = [-Infinity, -Infinity, -Infinity];
          for (let i = 0; i < v.length; i++) { mlo[i % 3] = Math.min(mlo[i % 3], v[i]); mhi[i % 3] = Math.max(mhi[i % 3], v[i]); }
          keys.push([[0, 1, 2].map((j) => 0.5 * (mlo[j] + mhi[j])), 0.5 * Math.hypot(mhi[0] - mlo[0], mhi[1] - mlo[1], mhi[2] - mlo[2])]);
        }
      });
      const p = b.position, q = b.quaternion, w = new THREE.Vector3();
      for (let i = 0; i < TIME.length; i++) {
        pose.compose(new THREE.Vector3(p[3 * i], p[3 * i + 1], p[3 * i + 2]),
                     new THREE.Quaternion(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]), one);
        keys.forEach(([c, r]) => {
          w.set(c[0], c[1], c[2]).applyMatrix4(pose);
          add(w.x - r, w.y - r, w.z - r); add(w.x + r, w.y + r, w.z + r);
        });
      }
    });
    SCENE.muscles.forEach((m) => m.points.forEach((p) => { for (let i = 0; i < p.length; i += 3) add(p[i], p[i + 1], p[i + 2]); }));
    SCENE.arrows.forEach((a) => { for (let i = 0; i < a.origin.length; i += 3) add(a.origin[i], a.origin[i + 1], a.origin[i + 2]); });
    if (!Number.isFinite(lo[0])) return {lo: [-0.5, -0.5, -0.5], hi: [0.5, 0.5, 0.5]};
    return {lo: lo, hi: hi};
  }

  function fitCamera() {
    const THREE = view.THREE, viewer = view.viewer;
    const box = sceneBox();
    view.box = box;
    const c = [0, 1, 2].map((k) => 0.5 * (box.lo[k] + box.hi[k]));
    const ext = [0, 1, 2].map((k) => box.hi[k] - box.lo[k]);
    const radius = Math.max(0.5 * Math.hypot(...ext), 0.05);
    // look along the thinner horizontal axis, so that planar motion is seen face-on
    const dir = ext[1] <= ext[0] ? new THREE.Vector3(0.3, -1, 0.4) : new THREE.Vector3(1, 0.3, 0.4);
    dir.normalize().multiplyScalar(radius / Math.sin((viewer.camera.fov || 75) * Math.PI / 360) * 0.95);
    // the camera lives in meshcat's "rotated" frame (Rx(90°)): local = (x, z, -y)
    const toLocal = (w) => new THREE.Vector3(w[0], w[2], -w[1]);
    const target = toLocal(c);
    viewer.camera.position.copy(target.clone().add(toLocal([dir.x, dir.y, dir.z])));
    viewer.controls.target.copy(target);
    viewer.controls.update();
    // the floor grid just under the lowest point, meshcat's origin axes off
    const floor = new THREE.Matrix4().makeTranslation(0, 0, box.lo[2]);
    viewer.set_transform(["Grid"], floor.toArray());
    viewer.set_property(["Axes"], "visible", false);
    viewer.set_dirty();
  }

  function draw3d(i) {
    if (!view.viewer) return;
    const THREE = view.THREE;
    const t = TIME[i];
    view.bodies.forEach((b) => {
      const p = b.data.position, q = b.data.quaternion;
      b.node.position.set(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      b.node.quaternion.set(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]);
    });
    const p0 = new THREE.Vector3(), p1 = new THREE.Vector3();
    view.muscles.forEach((m) => {
      const pts = m.data.points[i], k = pts.length / 3;
      m.joints.forEach((ball, j) => {
        ball.visible = j < k;
        if (j < k) ball.position.set(pts[3 * j], pts[3 * j + 1], pts[3 * j + 2]);
      });
      m.segments.forEach((seg, j) => {
        if (j >= k - 1) { seg.visible = false; return; }
        p0.set(pts[3 * j], pts[3 * j + 1], pts[3 * j + 2]);
        p1.set(pts[3 * j + 3], pts[3 * j + 4], pts[3 * j + 5]);
        view.placeSegment(seg, p0, p1, MUSCLE_RADIUS);
      });
      const src = m[state.colorBy];
      const c = colorOf(src ? interp(src.time, src.values, t) : null, state.colorBy);
      m.material.color.setRGB(c[0], c[1], c[2]);
    });
    view.arrows.forEach((a) => {
      const o = a.data.origin, v = a.data.vector, s = a.data.scale, r = a.data.radius;
      const org = new THREE.Vector3(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
      const vec = new THREE.Vector3(v[3 * i], v[3 * i + 1], v[3 * i + 2]).multiplyScalar(s);
      const len = vec.length(), head = Math.min(6 * r, 0.35 * len);
      const base = org.clone().addScaledVector(vec, len > 0 ? (len - head) / len : 0);
      view.placeSegment(a.shaft, org, base, r);
      view.placeSegment(a.head, base, org.clone().add(vec), 2.5 * r);
    });
    view.viewer.set_dirty();
  }

  // ------------------------------------------------------------------ plot
  const canvas = $("plot");

  function niceTicks(lo, hi, n) {
    if (!(hi > lo)) { const d = Math.abs(lo) * 0.1 || 1; lo -= d; hi += d; }
    const raw = (hi - lo) / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
    const ticks = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) ticks.push(Math.abs(v) < 1e-12 * step ? 0 : v);
    return {lo: lo, hi: hi, ticks: ticks, step: step};
  }
  function fmt(v, step) {
    const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return Math.abs(v) >= 1e5 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(1) : v.toFixed(Math.min(d, 6));
  }

  function series() {
    const tab = state.table;
    if (!tab || !state.quantity) return [];
    return state.items.map((item) => {
      const key = tab.dotted ? item + "." + state.quantity : item;
      const idx = tab.items.indexOf(item);
      return {name: item, key: key, values: tab.columns[key], color: PALETTE[idx % PALETTE.length],
              unit: tab.units[key] || ""};
    }).filter((s) => s.values !== undefined);
  }

  function drawPlot() {
    const dpr = window.devicePixelRatio || 1;
    const W = canvas.clientWidth, H = canvas.clientHeight;
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    }
    const g = canvas.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
    const tab = state.table;
    const ss = series();
    state.plotted = ss.map((s) => ({name: s.name, column: s.key, color: s.color, n: s.values.length}));
    if (!tab) return;
    const time = tab.time;
    let ylo = Infinity, yhi = -Infinity;
    ss.forEach((s) => s.values.forEach((v) => { if (v !== null) { ylo = Math.min(ylo, v); yhi = Math.max(yhi, v); } }));
    if (!Number.isFinite(ylo)) { ylo = 0; yhi = 1; }
    const pad = 0.05 * (yhi - ylo); ylo -= pad; yhi += pad;
    const yt = niceTicks(ylo, yhi, 6), xt = niceTicks(time[0], time[time.length - 1], 8);
    const L = 64, R = 12, T = 28, B = 40;
    const X = (t) => L + (t - xt.lo) / (xt.hi - xt.lo) * (W - L - R);
    const Yp = (v) => H - B - (v - yt.lo) / (yt.hi - yt.lo) * (H - T - B);
    g.font = "11px system-ui, sans-serif"; g.strokeStyle = "#e4e4e4"; g.fillStyle = "#444"; g.lineWidth = 1;
    g.textAlign = "right"; g.textBaseline = "middle";
    yt.ticks.forEach((v) => { const y = Math.round(Yp(v)) + 0.5; g.beginPath(); g.moveTo(L, y); g.lineTo(W - R, y); g.stroke(); g.fillText(fmt(v, yt.step), L - 5, y); });
    g.textAlign = "center"; g.textBaseline = "top";
    xt.ticks.forEach((v) => { const x = Math.round(X(v)) + 0.5; g.beginPath(); g.moveTo(x, T); g.lineTo(x, H - B); g.stroke(); g.fillText(fmt(v, xt.step), x, H - B + 4); });
    g.strokeStyle = "#888"; g.strokeRect(L + 0.5, T + 0.5, W - L - R, H - T - B);
    g.fillStyle = "#222"; g.fillText("time [" + (tab.units.time || "s") + "]", (L + W - R) / 2, H - 16);
    const unit = ss.length ? ss[0].unit : "";
    g.save(); g.translate(14, (T + H - B) / 2); g.rotate(-Math.PI / 2); g.textBaseline = "middle";
    g.fillText((LABELS[state.quantity] || state.quantity) + (unit ? " [" + unit + "]" : ""), 0, 0); g.restore();
    g.save(); g.beginPath(); g.rect(L, T, W - L - R, H - T - B); g.clip();
    g.lineWidth = 2;
    ss.forEach((s) => {
      g.strokeStyle = s.color; g.beginPath(); let pen = false;
      for (let i = 0; i < time.length; i++) {
        const v = s.values[i];
        if (v === null) { pen = false; continue; }
        if (pen) g.lineTo(X(time[i]), Yp(v)); else { g.moveTo(X(time[i]), Yp(v)); pen = true; }
      }
      g.stroke();
    });
    const tnow = TIME[state.frame];
    g.strokeStyle = "#000"; g.lineWidth = 1; g.setLineDash([4, 3]);
    g.beginPath(); g.moveTo(Math.round(X(tnow)) + 0.5, T); g.lineTo(Math.round(X(tnow)) + 0.5, H - B); g.stroke();
    g.setLineDash([]); g.restore();
    // legend with the values at the marker
    g.textAlign = "left"; g.textBaseline = "middle"; let lx = L + 4;
    ss.forEach((s) => {
      const v = interp(time, s.values, tnow);
      const text = s.name + (v === null ? "" : " " + (Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(3) : v.toPrecision(4)));
      g.fillStyle = s.color; g.fillRect(lx, 9, 14, 4);
      g.fillStyle = "#222"; g.fillText(text, lx + 18, 11); lx += 26 + g.measureText(text).width;
    });
    if (!ss.length) { g.fillStyle = "#888"; g.textAlign = "center"; g.fillText("select " + $("items-label").textContent + " to plot", (L + W - R) / 2, (T + H - B) / 2); }
  }

  // ------------------------------------------------------------------ controls
  function fillTables() {
    const sel = $("table-select");
    DATA.tables.forEach((tab, k) => { const o = document.createElement("option"); o.value = k; o.textContent = tab.name; sel.appendChild(o); });
    sel.addEventListener("change", () => { setTable(DATA.tables[+sel.value]); });
  }
  function setTable(tab) {
    state.table = tab;
    const qs = $("quantity-select"); qs.innerHTML = "";
    if (!tab) return;
    tab.quantities.forEach((q) => { const o = document.createElement("option"); o.value = q; o.textContent = LABELS[q] || q; qs.appendChild(o); });
    state.quantity = tab.quantities.includes("activation") ? "activation" : tab.quantities[0];
    qs.value = state.quantity;
    $("items-label").textContent = tab.dotted && tab.name === "muscles" ? "muscles" : "columns";
    const box = $("items"); box.innerHTML = "";
    tab.items.forEach((item, k) => {
      const lab = document.createElement("label");
      lab.innerHTML = '<input type="checkbox"><span class="swatch"></span>';
      lab.querySelector("input").value = item;
      lab.querySelector(".swatch").style.background = PALETTE[k % PALETTE.length];
      lab.appendChild(document.createTextNode(item));
      box.appendChild(lab);
    });
    box.querySelectorAll("input").forEach((cb) => cb.addEventListener("change", readItems));
    state.items = [];
    drawPlot();
  }
  function readItems() {
    state.items = Array.from($("items").querySelectorAll("input")).filter((cb) => cb.checked).map((cb) => cb.value);
    drawPlot();
  }
  function selectItems(names) {
    $("items").querySelectorAll("input").forEach((cb) => { cb.checked = names.includes(cb.value); });
    readItems();
  }

  function setFrame(i) {
    state.frame = Math.max(0, Math.min(TIME.length - 1, Math.round(i)));
    $("slider").value = state.frame;
    $("time-readout").textContent = "t = " + TIME[state.frame].toFixed(3) + " s  (" + (state.frame + 1) + "/" + TIME.length + ")";
    draw3d(state.frame);
    drawPlot();
  }

  let lastTick = null, playTime = 0;
  function tick(now) {
    if (!state.playing) return;
    if (lastTick !== null) {
      playTime += (now - lastTick) / 1000 * parseFloat($("speed").value);
      const t0 = TIME[0], t1 = TIME[TIME.length - 1];
      if (playTime > t1) {
        if ($("loop").checked && t1 > t0) playTime = t0 + (playTime - t0) % (t1 - t0);
        else { playTime = t1; setPlaying(false); }
      }
      setFrame(lowerIndex(TIME, playTime));
    }
    lastTick = now;
    if (state.playing) requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    state.playing = on;
    $("play").innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
    if (on) {
      if (state.frame >= TIME.length - 1) setFrame(0);
      playTime = TIME[state.frame]; lastTick = null; requestAnimationFrame(tick);
    }
  }

  function download(name, blob) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob); a.download = name;
    document.body.appendChild(a); a.click(); a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }
  function selectedColumns() {
    const tab = state.table, ss = series();
    return {tab: tab, names: ["time"].concat(ss.map((s) => s.key)), cols: [tab.time].concat(ss.map((s) => s.values))};
  }
  function csvText() {
    const sel = selectedColumns();
    if (!sel.tab) return "";
    const lines = sel.names.map((n) => "# " + n + " [" + (sel.tab.units[n] || "-") + "]" + (sel.tab.descriptions[n] ? ": " + sel.tab.descriptions[n] : ""));
    lines.push(sel.names.join(","));
    for (let i = 0; i < sel.tab.time.length; i++) lines.push(sel.cols.map((c) => (c[i] === null ? "nan" : c[i])).join(","));
    return lines.join("\n") + "\n";
  }
  function baseName() { return (DATA.folder || "results") + "_" + (state.table ? state.table.name : "") + "_" + (state.quantity || ""); }

  // A minimal .xlsx: an uncompressed zip of five XML parts (Office Open XML, one sheet).
  const CRC_TABLE = (() => { const t = new Uint32Array(256); for (let n = 0; n < 256; n++) { let c = n; for (let k = 0; k < 8; k++) c = c & 1 ? 0xEDB88320 ^ (c >>> 1) : c >>> 1; t[n] = c >>> 0; } return t; })();
  function crc32(bytes) { let c = 0xFFFFFFFF; for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xFF] ^ (c >>> 8); return (c ^ 0xFFFFFFFF) >>> 0; }
  function zipStored(files) {
    const enc = new TextEncoder(), chunks = [], central = []; let offset = 0;
    const u16 = (v) => [v & 0xFF, (v >>> 8) & 0xFF], u32 = (v) => [v & 0xFF, (v >>> 8) & 0xFF, (v >>> 16) & 0xFF, (v >>> 24) & 0xFF];
    files.forEach((f) => {
      const name = enc.encode(f.name), data = enc.encode(f.text), crc = crc32(data);
      const common = [].concat(u16(20), u16(0), u16(0), u16(0), u16(0x21), u32(crc), u32(data.length), u32(data.length), u16(name.length), u16(0));
      const local = new Uint8Array([].concat(u32(0x04034b50), common));
      chunks.push(local, name, data);
      central.push(new Uint8Array([].concat(u32(0x02014b50), u16(20), common, u16(0), u16(0), u16(0), u32(0), u32(offset))), name);
      offset += local.length + name.length + data.length;
    });
    const size = central.reduce((s, c) => s + c.length, 0);
    const end = new Uint8Array([].concat(u32(0x06054b50), u16(0), u16(0), u16(files.length), u16(files.length), u32(size), u32(offset), u16(0)));
    return new Blob(chunks.concat(central, [end]), {type: "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet"});
  }
  function xlsxBlob() {
    const sel = selectedColumns();
    const esc = (s) => String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;");
    const col = (j) => { let s = ""; j += 1; while (j > 0) { const m = (j - 1) % 26; s = String.fromCharCode(65 + m) + s; j = Math.floor((j - 1) / 26); } return s; };
    const rows = [sel.names.map((n) => n + (sel.tab.units[n] ? " [" + sel.tab.units[n] + "]" : ""))];
    for (let i = 0; i < sel.tab.time.length; i++) rows.push(sel.cols.map((c) => c[i]));
    const xmlRows = rows.map((r, i) => '<row r="' + (i + 1) + '">' + r.map((v, j) => {
      const ref = col(j) + (i + 1);
      if (typeof v === "string") return '<c r="' + ref + '" t="inlineStr"><is><t>' + esc(v) + "</t></is></c>";
      return v === null ? "" : '<c r="' + ref + '"><v>' + v + "</v></c>";
    }).join("") + "</row>").join("");
    const X = '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n';
    return zipStored([
      {name: "[Content_Types].xml", text: X + '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types"><Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/><Default Extension="xml" ContentType="application/xml"/><Override PartName="/xl/workbook.xml" ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml"/><Override PartName="/xl/worksheets/sheet1.xml" ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml"/></Types>'},
      {name: "_rels/.rels", text: X + '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships"><Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/officeDocument" Target="xl/workbook.xml"/></Relationships>'},
      {name: "xl/workbook.xml", text: X + '<workbook xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main" xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships"><sheets><sheet name="' + esc((state.quantity || "data").slice(0, 31)) + '" sheetId="1" r:id="rId1"/></sheets></workbook>'},
      {name: "xl/_rels/workbook.xml.rels", text: X + '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships"><Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/worksheet" Target="worksheets/sheet1.xml"/></Relationships>'},
      {name: "xl/worksheets/sheet1.xml", text: X + '<worksheet xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main"><sheetData>' + xmlRows + "</sheetData></worksheet>"},
    ]);
  }

  function initControls() {
    $("title").textContent = DATA.title || "";
    const keys = Object.keys(DATA.summary || {}).filter((k) => k !== "title");
    $("summary").textContent = (DATA.notice ? DATA.notice + "   " : "") + keys.slice(0, 8).map((k) => k + ": " + (typeof DATA.summary[k] === "number" ? +DATA.summary[k].toPrecision(4) : DATA.summary[k])).join("   ");
    $("slider").max = TIME.length - 1;
    $("slider").addEventListener("input", () => { setPlaying(false); setFrame(+$("slider").value); });
    $("play").addEventListener("click", () => setPlaying(!state.playing));
    document.addEventListener("keydown", (e) => { if (e.code === "Space" && e.target.tagName !== "INPUT") { e.preventDefault(); setPlaying(!state.playing); } });
    document.querySelectorAll('input[name="colorby"]').forEach((r) => r.addEventListener("change", () => setColorBy(r.value)));
    $("quantity-select").addEventListener("change", () => { state.quantity = $("quantity-select").value; drawPlot(); });
    $("items-all").addEventListener("click", () => selectItems(state.table ? state.table.items : []));
    $("items-none").addEventListener("click", () => selectItems([]));
    $("export-csv").addEventListener("click", () => download(baseName() + ".csv", new Blob([csvText()], {type: "text/csv"})));
    $("export-xlsx").addEventListener("click", () => { if (state.table) download(baseName() + ".xlsx", xlsxBlob()); });
    $("save-png").addEventListener("click", () => { const a = document.createElement("a"); a.href = canvas.toDataURL("image/png"); a.download = baseName() + ".png"; document.body.appendChild(a); a.click(); a.remove(); });
    window.addEventListener("resize", drawPlot);
    fillTables();
    setTable(firstTable);
    if (!DATA.tables.length) $("dataview").style.display = "none";
    updateColorbar();
  }
  function setColorBy(kind) {
    state.colorBy = kind === "RC" ? "RC" : "activation";
    document.querySelectorAll('input[name="colorby"]').forEach((r) => { r.checked = r.value === state.colorBy; });
    updateColorbar(); draw3d(state.frame);
  }

  init3d();
  initControls();
  setFrame(0);
  // the first table with a muscle's activation starts with that muscle shown
  if (state.table && state.table.items.length) selectItems([state.table.items[0]]);

  window.natmus = {
    ready: true, data: DATA, state: state, view: view,
    setFrame: setFrame, frame: () => state.frame, plotted: () => state.plotted.slice(),
    selectItems: selectItems, setColorBy: setColorBy, csvText: csvText, xlsxBlob: xlsxBlob,
    setQuantity: (q) => { state.quantity = q; $("quantity-select").value = q; drawPlot(); },
    bodyPosition: (name) => { const b = view.bodies.find((x) => x.data.name === name); return b ? b.node.position.toArray() : null; },
    muscleColor: (name) => { const m = view.muscles.find((x) => x.data.name === name); return m ? m.material.color.toArray() : null; },
  };
})();
