/* touchdown episode viewer: one terrain, one or more policies' descents, frame by frame.
   Data: the JSON in #td-data (touchdown/viewer/episode.py); maps are base64 float32, a
   stack of frames is its first frame plus the cells each later frame changes
   (touchdown/viewer/encode.py holds the Python twin of the decoder below). */
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("td-data").textContent);
  var R = D.rows, C = D.cols, N = R * C, T = D.altitudes.length, LAST = T - 1;

  function bytes(text) {
    var s = atob(text), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  function f32(text) { return new Float32Array(bytes(text).buffer); }
  function u32(text) { return new Uint32Array(bytes(text).buffer); }

  /* A stack of T maps: the first, then per frame the changed cells; frames are rebuilt
     from a checkpoint every EVERY frames, so memory stays ~ T/EVERY maps. */
  var EVERY = 8;
  function Stack(enc) {
    this.idx = u32(enc.idx); this.val = f32(enc.val); this.ptr = enc.ptr;
    var cur = f32(D.shared[enc.first]);  /* first frames are pooled: every policy starts alike */
    this.checks = [];
    for (var t = 0; t < T; t++) {
      if (t > 0) this.apply(cur, t);
      if (t % EVERY === 0) this.checks.push(Float32Array.from(cur));
    }
    this.cur = new Float32Array(N); this.at = -1;
  }
  Stack.prototype.apply = function (a, t) {
    for (var k = this.ptr[t - 1]; k < this.ptr[t]; k++) a[this.idx[k]] = this.val[k];
  };
  Stack.prototype.get = function (t) {
    if (t === this.at) return this.cur;
    if (!(this.at >= 0 && t > this.at && t - this.at < EVERY)) {
      var c = Math.floor(t / EVERY);
      this.cur.set(this.checks[c]); this.at = c * EVERY;
    }
    while (this.at < t) { this.at++; this.apply(this.cur, this.at); }
    return this.cur;
  };
  /* masks as runs along rows: triples (i, j_start, j_stop) per frame (encode.py) */
  function Masks(enc) { this.spans = u32(enc.spans); this.ptr = enc.ptr; }
  Masks.prototype.has = function (t, c) {
    var i = Math.floor(c / C), j = c % C, s = this.spans;
    for (var k = this.ptr[t]; k < this.ptr[t + 1]; k++)
      if (s[3 * k] === i && j >= s[3 * k + 1] && j < s[3 * k + 2]) return true;
    return false;
  };

  var truth = f32(D.truth);
  var tables = {};
  Object.keys(D.colours).forEach(function (k) { tables[k] = bytes(D.colours[k]); });
  var VLO = D.value_range[0], VHI = D.value_range[1];
  var PATH_COLOURS = ["#ffffff", "#ff5ad1", "#4dd2ff", "#ffd34d", "#7dff7a", "#ff8a4d"];

  var policies = D.policies.map(function (p, n) {
    return {
      data: p, n: n,
      mu: null, sigma: new Stack(p.sigma), rho: null,
      foot: new Masks(p.footprint), panels: []
    };
  });
  policies.forEach(function (q) {  /* a score that is μ itself (mean) is sent as "mu" */
    q.mu = new Stack(q.data.mu);
    q.rho = q.data.rho === "mu" ? q.mu : (q.data.rho ? new Stack(q.data.rho) : null);
  });

  /* Display: each panel draws its map at one pixel per cell on an offscreen canvas and
     scales it (nearest neighbour) to the panel: a large grid is downsampled on screen,
     while hover reads the full-resolution cell. */
  /* four panels a row: body padding 32 px, each panel 8 px of padding and 10 px of gap */
  var SIDE = Math.max(160, Math.min(300, Math.floor((window.innerWidth - 40 - 4 * 18) / 4)));
  var SCALE = SIDE / Math.max(R, C);
  var W = Math.max(1, Math.round(C * SCALE)), H = Math.max(1, Math.round(R * SCALE));
  var DPR = window.devicePixelRatio || 1;

  function makeCanvas(w, h) {
    var c = document.createElement("canvas");
    c.width = Math.round(w * DPR); c.height = Math.round(h * DPR);
    c.style.width = w + "px"; c.style.height = h + "px";
    c.className = "map";
    return c;
  }
  function Panel(parent, kind, policy, caption) {
    var box = document.createElement("div"); box.className = "panel";
    this.canvas = makeCanvas(W, H);
    this.canvas.dataset.kind = kind;
    if (policy) this.canvas.dataset.policy = String(policy.n);
    box.appendChild(this.canvas);
    this.caption = document.createElement("p"); this.caption.className = "caption";
    this.caption.textContent = caption; this.caption.style.maxWidth = W + "px"; box.appendChild(this.caption);
    parent.appendChild(box);
    this.kind = kind; this.policy = policy;
    this.off = document.createElement("canvas"); this.off.width = C; this.off.height = R;
    this.offctx = this.off.getContext("2d");
    this.image = this.offctx.createImageData(C, R);
    this.ctx = this.canvas.getContext("2d");
    attachHover(this.canvas);
  }
  function colour(values, lo, hi, table, image, dimMask) {
    var px = image.data, scale = hi > lo ? 255 / (hi - lo) : 0;
    for (var c = 0; c < N; c++) {
      var v = values[c], o = 4 * c;
      if (v !== v) { px[o] = 255; px[o + 1] = 0; px[o + 2] = 255; px[o + 3] = 255; continue; }
      var k = Math.max(0, Math.min(255, Math.floor((v - lo) * scale))) * 3;
      var f = dimMask && !dimMask[c] ? 0.35 : 1;
      px[o] = table[k] * f; px[o + 1] = table[k + 1] * f; px[o + 2] = table[k + 2] * f; px[o + 3] = 255;
    }
  }
  function fill(image, rgb) {
    var px = image.data;
    for (var c = 0; c < N; c++) { var o = 4 * c; px[o] = rgb[0]; px[o + 1] = rgb[1]; px[o + 2] = rgb[2]; px[o + 3] = 255; }
  }

  /* state */
  var frame = 0, revealShown = false, playing = null, hovered = null;
  function revealed() { return frame === LAST || revealShown; }
  function reachMask(cell, z) {
    var m = new Uint8Array(N);
    for (var i = 0; i < R; i++) for (var j = 0; j < C; j++)
      if (Math.abs(i - cell[0]) + Math.abs(j - cell[1]) <= z) m[i * C + j] = 1;
    return m;
  }

  function centre(cell) { return [(cell[1] + 0.5) * SCALE, (cell[0] + 0.5) * SCALE]; }
  function drawPath(ctx, path, colourCss) {
    var pts = path.map(centre);
    if (pts.length > 1) {
      ctx.strokeStyle = "#000"; ctx.lineWidth = 4; ctx.beginPath();
      pts.forEach(function (p, k) { if (k) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]); });
      ctx.stroke();
      ctx.strokeStyle = colourCss; ctx.lineWidth = 2; ctx.stroke();
    }
    var h = Math.max(3, 0.45 * SCALE), s = pts[0], e = pts[pts.length - 1];
    ctx.strokeStyle = colourCss; ctx.lineWidth = 2; ctx.strokeRect(s[0] - h, s[1] - h, 2 * h, 2 * h);
    ctx.fillStyle = colourCss; ctx.strokeStyle = "#000"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.arc(e[0], e[1], h, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
  function drawSensing(ctx, cell, t) {
    var z = D.altitudes[t], c = centre(cell);
    var r = D.radius[t] * SCALE;
    if (r > 0) {
      ctx.strokeStyle = "#00ffff"; ctx.lineWidth = 2; ctx.setLineDash([]);
      ctx.beginPath(); ctx.arc(c[0], c[1], r, 0, 2 * Math.PI); ctx.stroke();
    }
    var d = (z + 0.5) * SCALE;
    ctx.strokeStyle = "#ffa500"; ctx.lineWidth = 1.3; ctx.setLineDash([5, 4]);
    ctx.beginPath(); ctx.moveTo(c[0] + d, c[1]); ctx.lineTo(c[0], c[1] + d);
    ctx.lineTo(c[0] - d, c[1]); ctx.lineTo(c[0], c[1] - d); ctx.closePath(); ctx.stroke();
    ctx.setLineDash([]);
  }
  function star(ctx, cell) {
    var c = centre(cell), ro = Math.max(6, 0.9 * SCALE), ri = ro * 0.45;
    ctx.beginPath();
    for (var k = 0; k < 10; k++) {
      var a = -Math.PI / 2 + k * Math.PI / 5, r = k % 2 ? ri : ro;
      ctx.lineTo(c[0] + r * Math.cos(a), c[1] + r * Math.sin(a));
    }
    ctx.closePath(); ctx.fillStyle = "gold"; ctx.fill();
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.stroke();
  }
  function cross(ctx, cell, colourCss, plus) {
    var c = centre(cell), k = Math.max(4, 0.7 * SCALE);
    ctx.lineWidth = 3; ctx.strokeStyle = "#000";
    var seg = plus ? [[-k, 0, k, 0], [0, -k, 0, k]] : [[-k, -k, k, k], [-k, k, k, -k]];
    [5, 3].forEach(function (w, pass) {
      ctx.lineWidth = w; ctx.strokeStyle = pass ? colourCss : "#000";
      seg.forEach(function (s) { ctx.beginPath(); ctx.moveTo(c[0] + s[0], c[1] + s[1]); ctx.lineTo(c[0] + s[2], c[1] + s[3]); ctx.stroke(); });
    });
  }
  function marks(ctx, p) {
    cross(ctx, p.data.landing_cell, "#ffffff", false);
    if (D.oracle.cell) cross(ctx, D.oracle.cell, "#ff2828", true);
  }
  function hoverBox(ctx) {
    if (!hovered) return;
    ctx.strokeStyle = "#ff0"; ctx.lineWidth = 1.5;
    ctx.strokeRect(hovered[1] * SCALE, hovered[0] * SCALE, SCALE, SCALE);
  }

  function paintPanel(panel, t) {
    var p = panel.policy, ctx = panel.ctx, cell = p ? p.data.path[t] : null;
    var z = D.altitudes[t];
    if (panel.kind === "mu") colour(p.mu.get(t), VLO, VHI, tables.value, panel.image, null);
    else if (panel.kind === "sigma") colour(p.sigma.get(t), 0, D.sigma_max, tables.sigma, panel.image, null);
    else if (panel.kind === "rho") {
      if (p.rho) colour(p.rho.get(t), VLO, VHI, tables.value, panel.image, reachMask(cell, z));
      else fill(panel.image, [60, 60, 60]);
    } else if (panel.kind === "truth") {
      if (revealed()) colour(truth, VLO, VHI, tables.value, panel.image, null);
      else fill(panel.image, [200, 200, 200]);
    }
    panel.offctx.putImageData(panel.image, 0, 0);
    panel.dirty = false;
  }
  function overlay(panel, t) {
    var p = panel.policy, ctx = panel.ctx, cell = p.data.path[t];
    ctx.setTransform(DPR, 0, 0, DPR, 0, 0);
    ctx.lineJoin = "round"; ctx.setLineDash([]);  /* the same state for every draw */
    ctx.imageSmoothingEnabled = false;
    ctx.clearRect(0, 0, W, H);
    ctx.drawImage(panel.off, 0, 0, W, H);
    if (panel.kind === "truth" && !revealed()) {
      ctx.fillStyle = "#555"; ctx.font = "13px system-ui, sans-serif"; ctx.textAlign = "center";
      ctx.fillText("hidden until touchdown (R reveals)", W / 2, H / 2);
    } else if (panel.kind === "rho" && !p.rho) {
      ctx.fillStyle = "#bbb"; ctx.font = "13px system-ui, sans-serif"; ctx.textAlign = "center";
      ctx.fillText("this policy ranks cells by no score", W / 2, H / 2);
    }
    if (t < LAST && panel.kind !== "truth") drawSensing(ctx, cell, t);
    drawPath(ctx, p.data.path.slice(0, t + 1), "#ffffff");
    var target = p.data.targets[t];
    if (target && t < LAST && panel.kind !== "truth") star(ctx, target);
    if (t === LAST || (panel.kind === "truth" && revealed())) marks(ctx, p);
    hoverBox(ctx);
  }

  /* layers of a DEM terrain */
  var layerPanel = null, hillshade = null, layerValues = {};
  function setupLayers() {
    var L = D.layers || {}, names = [];
    if (L.hillshade) names.push(["hillshade", "hillshade of the DEM"]);
    if (L.slope_deg) names.push(["slope_deg", "slope (degrees)"]);
    if (L.roughness_m) names.push(["roughness_m", "roughness (m)"]);
    if (!names.length) return;
    var box = document.getElementById("layers"); box.hidden = false;
    var select = document.getElementById("layer");
    names.forEach(function (n) { var o = document.createElement("option"); o.value = n[0]; o.textContent = n[1]; select.appendChild(o); });
    var canvas = document.getElementById("layer-canvas");
    var big = makeCanvas(W, H); canvas.replaceWith(big); big.id = "layer-canvas"; big.dataset.kind = "layer";
    attachHover(big);
    layerPanel = { canvas: big, ctx: big.getContext("2d"), select: select };
    if (L.hillshade) {
      hillshade = new Image();
      hillshade.onload = function () { draw(); };
      hillshade.src = "data:image/png;base64," + L.hillshade;
    }
    ["slope_deg", "roughness_m"].forEach(function (k) {
      if (!L[k]) return;
      var off = document.createElement("canvas"); off.width = C; off.height = R;
      var octx = off.getContext("2d"), img = octx.createImageData(C, R);
      var vals = f32(L[k].values);
      colour(vals, L[k].range[0], L[k].range[1], tables.hazard, img, null);
      octx.putImageData(img, 0, 0);
      layerValues[k] = { values: vals, canvas: off };
    });
    select.addEventListener("change", draw);
  }
  function drawLayer(t) {
    if (!layerPanel) return;
    var ctx = layerPanel.ctx, kind = layerPanel.select.value;
    ctx.setTransform(DPR, 0, 0, DPR, 0, 0);
    ctx.lineJoin = "round"; ctx.setLineDash([]);
    ctx.clearRect(0, 0, W, H);
    if (kind === "hillshade") { if (hillshade && hillshade.complete) { ctx.imageSmoothingEnabled = true; ctx.drawImage(hillshade, 0, 0, W, H); } }
    else { ctx.imageSmoothingEnabled = false; ctx.drawImage(layerValues[kind].canvas, 0, 0, W, H); }
    policies.forEach(function (p) { drawPath(ctx, p.data.path.slice(0, t + 1), PATH_COLOURS[p.n % PATH_COLOURS.length]); });
    if (t === LAST && D.oracle.cell) cross(ctx, D.oracle.cell, "#ff2828", true);
    hoverBox(ctx);
    var cap = document.getElementById("layer-caption");
    if (!cap.childNodes.length) policies.forEach(function (p) {
      var sw = document.createElement("span"); sw.textContent = "\u25A0 "; sw.style.color = PATH_COLOURS[p.n % PATH_COLOURS.length];
      cap.appendChild(sw); cap.appendChild(document.createTextNode(p.data.label + "  "));
    });
  }

  /* page */
  function fmt(v, d) { return v === null || v === undefined || v !== v ? "—" : Number(v).toFixed(d === undefined ? 3 : d); }
  function cellText(c) { return c ? "(" + c[0] + ", " + c[1] + ")" : "—"; }
  function build() {
    var problem = D.rows + "×" + D.cols + " grid, z0 = " + D.z0 + ", z_upd = " + D.z_upd +
      ", k = " + D.k + ", σ_noise = " + fmt(D.sigma_noise, 3) + ", θ = " + fmt(D.theta, 4) +
      ", c_move = " + D.c_move + ", sensor " + D.sensor + ", start " + cellText(D.start);
    var tr = D.terrain || {};
    if (tr.seed !== null && tr.seed !== undefined) problem += ", seed " + tr.seed + " grid " + tr.grid;
    if (tr.generator) problem += ", terrain " + tr.generator;
    document.getElementById("problem").textContent = problem;
    var notes = document.getElementById("notes");
    (D.notes || []).forEach(function (n) { var li = document.createElement("li"); li.textContent = n; notes.appendChild(li); });
    var host = document.getElementById("policies");
    policies.forEach(function (p) {
      var sec = document.createElement("section"); sec.className = "policy"; sec.dataset.policy = String(p.n);
      var h = document.createElement("h2"); h.textContent = p.data.label + "  (" + p.data.key + ")"; sec.appendChild(h);
      var st = document.createElement("p"); st.className = "status"; st.id = "status-" + p.n; sec.appendChild(st);
      p.status = st;
      var row = document.createElement("div"); row.className = "panels"; sec.appendChild(row);
      p.panels.push(new Panel(row, "mu", p, "belief mean μ [" + fmt(VLO, 1) + ", " + fmt(VHI, 1) + "]"));
      p.panels.push(new Panel(row, "sigma", p, "ambiguity σ [0, " + fmt(D.sigma_max, 2) + "]"));
      p.panels.push(new Panel(row, "rho", p, p.data.score ? "score ρ: " + p.data.score + " (dim outside the reachable set)" : "score ρ: none"));
      p.panels.push(new Panel(row, "truth", p, "true terrain Y"));
      host.appendChild(sec);
    });
    var tbody = document.querySelector("#summary tbody");
    policies.forEach(function (p) {
      var d = p.data, tr2 = document.createElement("tr"), gap = D.oracle.value === null ? null : D.oracle.value - d.landing_value;
      [d.label, cellText(d.landing_cell), fmt(d.landing_truth), String(d.lateral_moves), fmt(d.landing_value), fmt(D.oracle.value), fmt(gap)].forEach(function (x) {
        var td = document.createElement("td"); td.textContent = x; tr2.appendChild(td);
      });
      tr2.dataset.policy = String(p.n); tbody.appendChild(tr2);
    });
    var slider = document.getElementById("frame"); slider.max = String(LAST);
    setupLayers();
  }

  function statusText(p, t) {
    var d = p.data, z = D.altitudes[t];
    var moves = 0; for (var k = 0; k < t; k++) if (d.actions[k] !== "none") moves++;
    if (t === LAST) {
      var gap = D.oracle.value === null ? "" : " · oracle-exact " + fmt(D.oracle.value) + " at " + cellText(D.oracle.cell) + ", gap " + fmt(D.oracle.value - d.landing_value);
      return "touchdown at " + cellText(d.landing_cell) + ": Y = " + fmt(d.landing_truth) + ", v = Y − " + D.c_move + "×" + d.lateral_moves + " moves = " + fmt(d.landing_value) + gap;
    }
    return "at " + cellText(d.path[t]) + " · decision " + (t + 1) + " of " + D.z0 + " · action " + d.actions[t] +
      " · lateral moves so far " + moves + " · target " + cellText(d.targets[t]) + (z > D.z_upd ? " · look not informative yet (z > z_upd)" : "");
  }

  var drawn = -1;
  function draw() {
    var t = frame;
    document.getElementById("frame").value = String(t);
    var z = D.altitudes[t];
    document.getElementById("altitude").textContent = t === LAST ? "z = 0 of " + D.z0 + " (touchdown)" : "z = " + z + " of " + D.z0 + " (decision " + (t + 1) + ")";
    document.body.dataset.frame = String(t);
    policies.forEach(function (p) {
      p.status.textContent = statusText(p, t);
      p.panels.forEach(function (panel) {
        if (drawn !== t || panel.kind === "truth" || panel.revealAt !== revealed()) { paintPanel(panel, t); panel.revealAt = revealed(); }
        overlay(panel, t);
      });
    });
    drawn = t;
    drawLayer(t);
    document.getElementById("summary").hidden = !revealed();
    document.getElementById("summary-hint").hidden = revealed();
    if (hovered) showHover(hovered, null);
  }
  function setFrame(t) {
    frame = Math.max(0, Math.min(LAST, t | 0));
    draw();
  }

  /* hover */
  var hoverBoxEl = document.getElementById("hover");
  function values(p, t, c) {
    return { mu: p.mu.get(t)[c], sigma: p.sigma.get(t)[c], rho: p.rho ? p.rho.get(t)[c] : null, look: p.foot.has(t, c) };
  }
  function showHover(cell, ev) {
    var c = cell[0] * C + cell[1], t = frame;
    var html = "<div>cell <b id='hover-cell'>(" + cell[0] + ", " + cell[1] + ")</b> · Y = <b id='hover-y'>" +
      (revealed() ? fmt(truth[c]) : "hidden") + "</b></div><table><thead><tr><th>policy</th><th>μ</th><th>σ</th><th>ρ</th><th>in look</th></tr></thead><tbody>";
    policies.forEach(function (p) {
      var v = values(p, t, c);
      html += "<tr data-policy='" + p.n + "'><td>" + p.data.label.replace(/</g, "&lt;") + "</td><td class='mu'>" + fmt(v.mu) +
        "</td><td class='sigma'>" + fmt(v.sigma) + "</td><td class='rho'>" + fmt(v.rho) + "</td><td class='look'>" + (v.look ? "yes" : "no") + "</td></tr>";
    });
    hoverBoxEl.innerHTML = html + "</tbody></table>";
    hoverBoxEl.dataset.i = String(cell[0]); hoverBoxEl.dataset.j = String(cell[1]);
    hoverBoxEl.hidden = false;
    if (ev) {
      var x = ev.clientX + 16, y = ev.clientY + 16;
      var bw = hoverBoxEl.offsetWidth, bh = hoverBoxEl.offsetHeight;
      if (x + bw > window.innerWidth) x = ev.clientX - bw - 12;
      if (y + bh > window.innerHeight) y = ev.clientY - bh - 12;
      hoverBoxEl.style.left = x + "px"; hoverBoxEl.style.top = y + "px";
    }
  }
  function attachHover(canvas) {
    canvas.addEventListener("mousemove", function (ev) {
      var r = canvas.getBoundingClientRect();
      var j = Math.floor((ev.clientX - r.left) / SCALE), i = Math.floor((ev.clientY - r.top) / SCALE);
      if (i < 0 || j < 0 || i >= R || j >= C) return;
      var changed = !hovered || hovered[0] !== i || hovered[1] !== j;
      hovered = [i, j];
      showHover(hovered, ev);
      if (changed) redrawOverlays();
    });
    canvas.addEventListener("mouseleave", function () { hovered = null; hoverBoxEl.hidden = true; redrawOverlays(); });
  }
  function redrawOverlays() {
    policies.forEach(function (p) { p.panels.forEach(function (panel) { overlay(panel, frame); }); });
    drawLayer(frame);
  }

  /* controls */
  function play() {
    if (playing) { clearInterval(playing); playing = null; document.getElementById("play").textContent = "play"; return; }
    if (frame === LAST) setFrame(0);
    var fps = Number(document.getElementById("speed").value) || 3;
    document.getElementById("play").textContent = "pause";
    playing = setInterval(function () {
      if (frame >= LAST) { play(); return; }
      setFrame(frame + 1);
    }, 1000 / fps);
  }
  function wire() {
    document.getElementById("frame").addEventListener("input", function (e) { setFrame(Number(e.target.value)); });
    document.getElementById("first").addEventListener("click", function () { setFrame(0); });
    document.getElementById("prev").addEventListener("click", function () { setFrame(frame - 1); });
    document.getElementById("next").addEventListener("click", function () { setFrame(frame + 1); });
    document.getElementById("last").addEventListener("click", function () { setFrame(LAST); });
    document.getElementById("play").addEventListener("click", play);
    document.getElementById("reveal").addEventListener("change", function (e) { revealShown = e.target.checked; draw(); });
    document.addEventListener("keydown", function (e) {
      if (e.target && e.target.tagName === "SELECT") return;
      if (e.key === "ArrowRight") { setFrame(frame + 1); e.preventDefault(); }
      else if (e.key === "ArrowLeft") { setFrame(frame - 1); e.preventDefault(); }
      else if (e.key === " " || e.key === "Spacebar") { play(); e.preventDefault(); }
      else if (e.key === "Home") { setFrame(0); e.preventDefault(); }
      else if (e.key === "End") { setFrame(LAST); e.preventDefault(); }
      else if (e.key === "r" || e.key === "R") {
        var box = document.getElementById("reveal"); box.checked = !box.checked; revealShown = box.checked; draw();
      }
    });
  }

  build();
  wire();
  draw();
  window.viewer = {
    data: D,
    setFrame: setFrame,
    frame: function () { return frame; },
    playing: function () { return playing !== null; },
    revealed: revealed,
    values: function (p, t, i, j) { var v = values(policies[p], t, i * C + j); v.y = truth[i * C + j]; return v; },
    scale: SCALE
  };
  window.viewerReadyMs = performance.now();
  window.viewerReady = true;
})();
