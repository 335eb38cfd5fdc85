// lvictl's view page (docs/VIEWER.md): the arm in 3D (three.js), the task's path, the end-effector
// trace, the obstacle, joints coloured by closeness to their limits, plots of the EE error and of
// each torque against its limit, and the run's state. One script for both kinds of page: a saved
// run (data.frames: play, pause, time slider; no server) and a live view (data.meta.live: states
// pushed by the viewer's server as Server-Sent Events on ./events).
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("lvi-data").textContent);
  var meta = D.meta, nq = meta.nq, lim = D.limits;
  var kBase = new THREE.Color(0x8aa0b8), kNear = new THREE.Color(0xe02020), kWarn = new THREE.Color(0xff00ff);
  var kFixed = new THREE.Color(0x555b66);
  var kModes = {"-1": "unknown", 0: "WAITING", 1: "RUNNING", 2: "SAFE"};
  var kFlags = [[1, "command rejected"], [2, "torque saturated"], [4, "at position limit"], [8, "republished"],
                [16, "standstill"]];
  var kTraceMax = 20000, kLiveWindowS = 10;

  function F32(s) {
    if (!s) return null;
    var b = atob(s.slice(4)), u = new Uint8Array(b.length);
    for (var i = 0; i < b.length; ++i) u[i] = b.charCodeAt(i);
    return new Float32Array(u.buffer);
  }

  // --- 3D scene -------------------------------------------------------------------------------
  var box = document.getElementById("view3d");
  // Multisampling quadruples the cost of a software renderer (SwiftShader, llvmpipe: no GPU), so
  // it is on only where a GPU draws.
  function SoftwareGl() {
    var gl = document.createElement("canvas").getContext("webgl"), ext = gl && gl.getExtension("WEBGL_debug_renderer_info");
    var name = ext ? String(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : "";
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  }
  var software = SoftwareGl();
  var renderer = new THREE.WebGLRenderer({antialias: !software, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  renderer.setClearColor(0xf4f5f7);
  box.appendChild(renderer.domElement);
  renderer.domElement.id = "canvas3d";
  var scene = new THREE.Scene();
  var camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.9));
  var sun = new THREE.DirectionalLight(0xffffff, 0.6);
  sun.position.set(2, -3, 4);
  scene.add(sun);
  var grid = new THREE.GridHelper(2, 20, 0xb0b4ba, 0xd4d7db);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  var dirty = true;  // render only when something changed (a new state or frame, the camera moved)
  controls.addEventListener("change", function () { dirty = true; });

  function ShapeObject(s, mat) {
    var o;
    if (s.type === "mesh") {
      var g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(F32(s.positions), 3));
      g.computeVertexNormals();
      return new THREE.Mesh(g, mat);
    }
    if (s.type === "capsule") {
      var a = new THREE.Vector3().fromArray(s.a), b = new THREE.Vector3().fromArray(s.b);
      var len = a.distanceTo(b);
      o = new THREE.Group();
      o.add(new THREE.Mesh(new THREE.CylinderBufferGeometry(s.radius, s.radius, len, 20), mat));
      [-len / 2, len / 2].forEach(function (y) {
        var m = new THREE.Mesh(new THREE.SphereBufferGeometry(s.radius, 20, 12), mat);
        m.position.y = y;
        o.add(m);
      });
      o.position.copy(a).add(b).multiplyScalar(0.5);
      o.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
      return o;
    }
    if (s.type === "box") o = new THREE.Mesh(new THREE.BoxBufferGeometry(s.size[0], s.size[1], s.size[2]), mat);
    else if (s.type === "sphere") o = new THREE.Mesh(new THREE.SphereBufferGeometry(s.radius, 20, 12), mat);
    else if (s.type === "cylinder") {
      var c = new THREE.Mesh(new THREE.CylinderBufferGeometry(s.radius, s.radius, s.length, 20), mat);
      c.rotation.x = Math.PI / 2;  // URDF cylinders lie along z, three.js's along y
      o = new THREE.Group();
      o.add(c);
    } else return new THREE.Group();
    o.position.fromArray(s.origin, 0);
    o.quaternion.fromArray(s.origin, 3);
    return o;
  }

  var links = D.links.map(function (l) {
    var mat = new THREE.MeshLambertMaterial({color: l.joint >= 0 ? kBase : kFixed});
    var g = new THREE.Group();
    l.shapes.forEach(function (s) { g.add(ShapeObject(s, mat)); });
    scene.add(g);
    return {group: g, mat: mat, joint: l.joint};
  });

  function LineOf(points, color, n) {
    var g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(points, 3));
    if (n !== undefined) g.setDrawRange(0, n);
    var line = new THREE.Line(g, new THREE.LineBasicMaterial({color: color}));
    line.frustumCulled = false;
    scene.add(line);
    return line;
  }
  var path = F32(D.path);
  if (path) LineOf(path, 0x1a9850);
  var traceBuf = new Float32Array(3 * kTraceMax), traceN = 0;
  var trace = LineOf(traceBuf, 0xf08020, 0);
  var target = new THREE.Mesh(new THREE.SphereBufferGeometry(0.012, 16, 10),
                              new THREE.MeshBasicMaterial({color: 0x1a9850}));
  target.visible = false;
  scene.add(target);
  // A streamed target the controller follows ([targets] scenarios, live view): a larger blue ball.
  var goal = new THREE.Mesh(new THREE.SphereBufferGeometry(0.02, 16, 10),
                            new THREE.MeshBasicMaterial({color: 0x2166ac, wireframe: true}));
  goal.visible = false;
  scene.add(goal);
  if (D.obstacle) {
    var ob = D.obstacle, c = new THREE.Vector3().fromArray(ob.center);
    var sph = new THREE.Mesh(new THREE.SphereBufferGeometry(ob.radius, 32, 16),
                             new THREE.MeshLambertMaterial({color: 0xb2182b}));
    sph.position.copy(c);
    scene.add(sph);
    var marg = new THREE.Mesh(new THREE.SphereBufferGeometry(ob.radius + ob.margin, 32, 16),
                              new THREE.MeshBasicMaterial({color: 0xb2182b, transparent: true, opacity: 0.18,
                                                           depthWrite: false}));
    marg.position.copy(c);
    scene.add(marg);
  }

  function Frame(poses) {  // poses: links x 7 (x, y, z, qx, qy, qz, qw)
    for (var k = 0; k < links.length; ++k) {
      links[k].group.position.set(poses[7 * k], poses[7 * k + 1], poses[7 * k + 2]);
      links[k].group.quaternion.set(poses[7 * k + 3], poses[7 * k + 4], poses[7 * k + 5], poses[7 * k + 6]);
    }
  }

  // Closeness of joint i to its nearer position limit, a fraction of its range (0 at the limit).
  function Closeness(q, i) {
    var lo = lim.q_min[i], hi = lim.q_max[i];
    if (!isFinite(lo) || !isFinite(hi) || hi <= lo) return 1;
    return Math.min(q[i] - lo, hi - q[i]) / (hi - lo);
  }
  function Colour(q, mode) {
    var safe = mode === 2;
    for (var k = 0; k < links.length; ++k) {
      var j = links[k].joint, col = kFixed;
      if (safe) col = kWarn;
      else if (j >= 0) {
        var d = Closeness(q, j);
        if (d <= meta.at_limit) col = kWarn;
        else if (d < meta.near_limit) col = kBase.clone().lerp(kNear, 1 - (d - meta.at_limit) / (meta.near_limit - meta.at_limit));
        else col = kBase;
      }
      links[k].mat.color.copy(col);
    }
  }

  function Fit(poses) {
    var b = new THREE.Box3();
    for (var k = 0; k < links.length; ++k) b.expandByPoint(new THREE.Vector3(poses[7 * k], poses[7 * k + 1], poses[7 * k + 2]));
    if (path) for (var p = 0; p < path.length; p += 3) b.expandByPoint(new THREE.Vector3(path[p], path[p + 1], path[p + 2]));
    var c = b.getCenter(new THREE.Vector3()), r = Math.max(0.4, b.getSize(new THREE.Vector3()).length());
    controls.target.copy(c);
    camera.position.set(c.x + 1.25 * r, c.y + 1.0 * r, c.z + 0.55 * r);
    controls.update();
  }
  function Resize() {
    var w = box.clientWidth, h = box.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    dirty = true;
  }
  window.addEventListener("resize", Resize);
  Resize();

  // --- plots (2D canvas) ----------------------------------------------------------------------
  var kJointColours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
  function Plot(id, series, t0, t1, ymin, ymax, cursor, log, limitLine) {
    var cv = document.getElementById(id), g = cv.getContext("2d"), w = cv.width, h = cv.height;
    g.clearRect(0, 0, w, h);
    g.strokeStyle = "#ccc";
    g.strokeRect(0.5, 0.5, w - 1, h - 1);
    function X(t) { return (t - t0) / Math.max(1e-9, t1 - t0) * (w - 4) + 2; }
    function Y(v) {
      if (log) v = Math.log10(Math.max(v, Math.pow(10, ymin)));
      return h - 2 - (Math.min(Math.max(v, ymin), ymax) - ymin) / (ymax - ymin) * (h - 4);
    }
    if (limitLine !== undefined) {
      g.strokeStyle = "#b2182b"; g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(0, Y(limitLine)); g.lineTo(w, Y(limitLine)); g.stroke(); g.setLineDash([]);
    }
    series.forEach(function (s) {
      g.strokeStyle = s.colour; g.beginPath();
      for (var i = 0; i < s.n; ++i) {
        var x = X(s.t(i)), y = Y(s.v(i));
        if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
      }
      g.stroke();
    });
    if (cursor !== undefined) { g.strokeStyle = "#333"; g.beginPath(); g.moveTo(X(cursor), 0); g.lineTo(X(cursor), h); g.stroke(); }
  }

  // --- state panel ----------------------------------------------------------------------------
  function FlagText(f) {
    var names = kFlags.filter(function (p) { return f & p[0]; }).map(function (p) { return p[1]; });
    return names.length ? names.join(", ") : "none";
  }
  function SetText(id, text) { var e = document.getElementById(id); if (e && e.textContent !== String(text)) e.textContent = text; }
  document.title = "lvictl view: " + meta.scenario + " (" + meta.scheme + ")";
  SetText("s-title", meta.live ? "live: " + meta.scenario : meta.run + " (" + meta.scenario + ")");
  SetText("s-arm", meta.arm + " (" + nq + " joints; " + meta.geometry + ")");
  SetText("s-scheme", meta.scheme);
  SetText("s-method", meta.method);
  SetText("s-source", meta.live ? "LCM (every message verified)" : meta.source);

  var view = window.lviView = {ready: false, softwareGl: software, renderedFrames: 0, fps: 0, frame: -1, t: 0, received: 0,
                               counts: {}, linkColours: function () { return links.map(function (l) { return l.mat.color.getHexString(); }); }};
  // Where a base-frame point (m) lands on the canvas, CSS pixels from its top left (for the tests).
  view.project = function (p) {
    var v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    return [(v.x + 1) / 2 * box.clientWidth, (1 - v.y) / 2 * box.clientHeight];
  };
  function Show(s) {  // s: {t, poses, q, tau, ee, ref, err, mode, flags, misses[, goal]}
    view.last = s;
    dirty = true;
    Frame(s.poses);
    Colour(s.q, s.mode);
    if (s.ref && isFinite(s.ref[0])) { target.position.set(s.ref[0], s.ref[1], s.ref[2]); target.visible = true; }
    if (s.goal) { goal.position.set(s.goal[0], s.goal[1], s.goal[2]); goal.visible = true; } else { goal.visible = false; }
    view.t = s.t;
    SetText("s-time", s.t.toFixed(3) + " s");
    SetText("s-mode", kModes[s.mode] !== undefined ? kModes[s.mode] : String(s.mode));
    SetText("s-flags", s.mode < 0 ? "unknown (no event log)" : FlagText(s.flags));
    SetText("s-misses", String(s.misses));
    SetText("s-err", s.err.toExponential(2) + " m");
    var worst = 1, wj = 0;
    for (var i = 0; i < nq; ++i) { var d = Closeness(s.q, i); if (d < worst) { worst = d; wj = i; } }
    SetText("s-limit", "joint " + (wj + 1) + ": " + (100 * worst).toFixed(1) + " % of its range");
  }

  // --- saved run: play, pause, slider ---------------------------------------------------------
  if (D.frames) {
    var F = D.frames, n = F.n, ft = F32(F.t), fp = F32(F.poses), fq = F32(F.q), ftau = F32(F.tau), fee = F32(F.ee),
        fref = F32(F.ref), ferr = F32(F.err), fmiss = F32(F.misses), fmode = F32(F.mode), fflags = F32(F.flags);
    var slider = document.getElementById("slider"), play = document.getElementById("play");
    slider.max = String(n - 1);
    document.getElementById("controls").style.display = "flex";
    var errMax = 1e-12;
    for (var i = 0; i < n; ++i) errMax = Math.max(errMax, ferr[i]);
    var errTop = Math.ceil(Math.log10(errMax) + 0.2), errBottom = errTop - 5;
    var playing = false, playStart = 0, playFrom = 0;
    var Sub = function (a, k, w) { return Array.prototype.slice.call(a.subarray(k * w, (k + 1) * w)); };
    var SetFrame = view.setFrame = function (k) {
      k = Math.max(0, Math.min(n - 1, k | 0));
      view.frame = k;
      slider.value = String(k);
      Show({t: ft[k], poses: fp.subarray(7 * links.length * k, 7 * links.length * (k + 1)), q: Sub(fq, k, nq),
            ee: Sub(fee, k, 3), ref: Sub(fref, k, 3), err: ferr[k], mode: fmode[k], flags: fflags[k], misses: fmiss[k]});
      traceBuf.set(fee.subarray(0, 3 * Math.min(k + 1, kTraceMax)));
      trace.geometry.attributes.position.needsUpdate = true;
      trace.geometry.setDrawRange(0, Math.min(k + 1, kTraceMax));
      Plot("plot-err", [{colour: "#1f77b4", n: n, t: function (i) { return ft[i]; }, v: function (i) { return ferr[i]; }}],
           0, ft[n - 1], errBottom, errTop, ft[k], true);
      var ser = [];
      for (var j = 0; j < nq; ++j) (function (j) {
        ser.push({colour: kJointColours[j % 8], n: n, t: function (i) { return ft[i]; },
                  v: function (i) { return Math.abs(ftau[i * nq + j]) / lim.tau_max[j]; }});
      })(j);
      Plot("plot-tau", ser, 0, ft[n - 1], 0, 1.1, ft[k], false, 1.0);
      SetText("s-frame", (k + 1) + " / " + n);
    };
    var Play = function (on) {
      playing = on;
      play.textContent = on ? "pause" : "play";
      if (on) { if (view.frame >= n - 1) SetFrame(0); playStart = performance.now(); playFrom = ft[view.frame]; }
    };
    view.play = Play;
    play.addEventListener("click", function () { Play(!playing); });
    slider.addEventListener("input", function () { Play(false); SetFrame(parseInt(slider.value, 10)); });
    view.tick = function (now) {
      if (!playing) return;
      var tNow = playFrom + (now - playStart) / 1000, k = view.frame;
      while (k < n - 1 && ft[k + 1] <= tNow) ++k;
      if (k !== view.frame) SetFrame(k);
      if (k >= n - 1) Play(false);
    };
    var m = /[#&]t=([0-9.]+)/.exec(location.hash), k0 = 0;
    if (m) { var tq = parseFloat(m[1]); while (k0 < n - 1 && ft[k0 + 1] <= tq) ++k0; }
    SetFrame(k0);
    Fit(fp.subarray(0, 7 * links.length));
    if (!m && !/[#&]paused/.test(location.hash)) Play(true);
  }

  // --- live: Server-Sent Events ---------------------------------------------------------------
  if (meta.live) {
    var hist = {t: [], err: [], tau: []}, fitted = false;
    var ShowCounts = function (c) {
      view.counts = c;
      SetText("s-rejected", "bad MAC " + (c.bad_mac || 0) + ", NaN " + (c.nan || 0) + ", wrong joint count " +
              (c.wrong_joints || 0) + ", undecodable " + (c.undecodable || 0));
      SetText("s-received", String(c.accepted_states || 0) + " states, " + String(c.accepted_status || 0) + " status");
    };
    // Connected once the page has drawn its first frame (launch.sh --view-wait starts the run on
    // the connection, so a page that loads slowly misses nothing of it).
    view.connect = function () {
    var es = new EventSource("events");
    es.addEventListener("counts", function (e) { ShowCounts(JSON.parse(e.data)); });
    es.addEventListener("status", function (e) {
      var s = JSON.parse(e.data);
      SetText("s-scheme", s.scheme); SetText("s-solver", s.solver_status);
    });
    // Each state is counted and kept for the plots as it arrives; the newest is drawn once per
    // animation frame (view.tick), so a slow renderer skips states instead of queueing them.
    var pending = null, lastPlot = 0;
    es.addEventListener("state", function (e) {
      var s = JSON.parse(e.data);
      view.received += 1;
      pending = s;
      if (traceN < kTraceMax && s.ee) { traceBuf.set(s.ee, 3 * traceN); traceN += 1; }
      hist.t.push(s.t); hist.err.push(s.err); hist.tau.push(s.tau);
      while (hist.t.length && hist.t[0] < s.t - kLiveWindowS) { hist.t.shift(); hist.err.shift(); hist.tau.shift(); }
    });
    var PlotLive = function (tNow) {
      var t0 = Math.max(0, tNow - kLiveWindowS), nh = hist.t.length;
      Plot("plot-err", [{colour: "#1f77b4", n: nh, t: function (i) { return hist.t[i]; }, v: function (i) { return hist.err[i]; }}],
           t0, t0 + kLiveWindowS, -7, -1, undefined, true);
      var ser = [];
      for (var j = 0; j < nq; ++j) (function (j) {
        ser.push({colour: kJointColours[j % 8], n: nh, t: function (i) { return hist.t[i]; },
                  v: function (i) { return Math.abs(hist.tau[i][j]) / lim.tau_max[j]; }});
      })(j);
      Plot("plot-tau", ser, t0, t0 + kLiveWindowS, 0, 1.1, undefined, false, 1.0);
    };
    view.tick = function (now) {
      if (!pending) return;
      var s = pending;
      pending = null;
      Show(s);
      if (!fitted) { Fit(s.poses); fitted = true; }
      trace.geometry.attributes.position.needsUpdate = true;
      trace.geometry.setDrawRange(0, traceN);
      if (now - lastPlot > 100) { lastPlot = now; PlotLive(s.t); }  // the plots at 10 a second
    };
    es.onerror = function () { SetText("s-link", "disconnected (retrying)"); };
    es.onopen = function () { SetText("s-link", "connected"); };
    };
    camera.position.set(1.5, -1.8, 1.4);
    controls.target.set(0.3, 0, 0.5);
    controls.update();
  }

  // --- render loop ----------------------------------------------------------------------------
  // view.drawn: the time (s) of the state the canvas shows; view.fps: renders a second.
  var last = performance.now(), count = 0;
  function Loop(now) {
    if (view.tick) view.tick(now);
    if (dirty) {
      dirty = false;
      renderer.render(scene, camera);
      view.renderedFrames += 1;
      view.drawn = view.t;
      view.drawnFrame = view.frame;
      count += 1;
      if (view.connect) { var c = view.connect; view.connect = null; setTimeout(c, 0); }
    }
    if (now - last >= 1000) { view.fps = count * 1000 / (now - last); count = 0; last = now; SetText("s-fps", view.fps.toFixed(0)); }
    requestAnimationFrame(Loop);
  }
  requestAnimationFrame(Loop);
  view.ready = true;
})();
