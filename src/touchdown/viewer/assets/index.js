/* touchdown results index: the report's tables (sortable, filterable), its figures, and per
   study the grids where two policies differ most (links into the episode viewer).
   Data: the JSON in #td-data (touchdown/viewer/results.py). */
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("td-data").textContent);
  var state = { study: "", regime: "", sensor: "", terrain: "", policy: "", text: "" };

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function num(v) { return typeof v === "number" ? v : (v !== null && v !== "" && !isNaN(Number(v)) ? Number(v) : null); }
  function show(v) {
    if (v === null || v === undefined) return "";
    if (typeof v === "number" && !Number.isInteger(v)) return Math.abs(v) >= 1000 ? v.toFixed(0) : v.toFixed(3);
    return String(v);
  }
  function regimeOf(k, s) { return k === null || k === undefined ? null : "k=" + Number(k) + ", σ=" + (s === null || s === undefined ? "terrain" : Number(s)); }

  document.getElementById("description").textContent = (D.description || "") + " (from " + D.source + ")";
  var notes = document.getElementById("notes");
  D.notes.forEach(function (n) { notes.appendChild(el("li", {}, n)); });

  /* columns of each table that the filters read */
  var tables = D.tables.map(function (t) {
    var col = {}; t.columns.forEach(function (c, n) { col[c] = n; });
    return { t: t, col: col, sort: null, dir: 1 };
  });
  var labelOf = {};
  tables.forEach(function (x) {
    if (x.col.policy !== undefined && x.col.label !== undefined)
      x.t.rows.forEach(function (r) { labelOf[r[x.col.policy]] = r[x.col.label]; });
  });

  /* filter options: every value the tables, figures and lists hold */
  var options = { study: {}, regime: {}, sensor: {}, terrain: {}, policy: {} };
  tables.forEach(function (x) {
    x.t.rows.forEach(function (r) {
      ["study", "sensor", "terrain"].forEach(function (f) { if (x.col[f] !== undefined && r[x.col[f]] !== null) options[f][r[x.col[f]]] = true; });
      if (x.col.k !== undefined && x.col.sigma_noise !== undefined) { var g = regimeOf(r[x.col.k], r[x.col.sigma_noise]); if (g) options.regime[g] = true; }
      if (x.col.policy !== undefined && r[x.col.policy] !== null) options.policy[r[x.col.policy]] = true;
    });
  });
  D.diffs.forEach(function (d) { options.study[d.study] = true; });
  var nav = document.getElementById("filters");
  var NAMES = { study: "study", regime: "regime", sensor: "sensor", terrain: "terrain", policy: "policy" };
  D.filters.forEach(function (f) {
    var label = el("label", {}, NAMES[f] + " ");
    var select = el("select", { id: "filter-" + f, "data-filter": f });
    select.appendChild(el("option", { value: "" }, "all"));
    Object.keys(options[f]).sort().forEach(function (v) {
      var text = f === "policy" && labelOf[v] ? labelOf[v] + " (" + v + ")" : v;
      select.appendChild(el("option", { value: v }, text));
    });
    select.addEventListener("change", function () { state[f] = select.value; apply(); });
    label.appendChild(select); nav.appendChild(label);
  });
  var search = el("input", { type: "text", id: "filter-text", placeholder: "search rows…" });
  search.addEventListener("input", function () { state.text = search.value.toLowerCase(); apply(); });
  nav.appendChild(search);

  function rowMatches(x, r) {
    var c = x.col;
    if (state.study && c.study !== undefined && r[c.study] !== state.study) return false;
    if (state.sensor && c.sensor !== undefined && r[c.sensor] !== state.sensor) return false;
    if (state.terrain && c.terrain !== undefined && r[c.terrain] !== state.terrain) return false;
    if (state.regime && c.k !== undefined && c.sigma_noise !== undefined && regimeOf(r[c.k], r[c.sigma_noise]) !== state.regime) return false;
    if (state.policy) {
      var hasP = c.policy !== undefined, hasL = c.label !== undefined;
      if (hasP && r[c.policy] !== state.policy) return false;
      if (!hasP && hasL && r[c.label] !== labelOf[state.policy]) return false;
    }
    if (state.text) {
      var hit = false;
      for (var k = 0; k < r.length && !hit; k++) if (r[k] !== null && String(r[k]).toLowerCase().indexOf(state.text) >= 0) hit = true;
      if (!hit) return false;
    }
    return true;
  }
  function tableApplies(x) {
    /* a table that cannot be filtered by an active filter is hidden: it says nothing about it */
    var c = x.col;
    if (state.study && c.study === undefined) return false;
    if (state.sensor && c.sensor === undefined) return false;
    if (state.terrain && c.terrain === undefined) return false;
    if (state.regime && (c.k === undefined || c.sigma_noise === undefined)) return false;
    if (state.policy && c.policy === undefined && c.label === undefined) return false;
    return true;
  }

  var host = document.getElementById("tables");
  tables.forEach(function (x, n) {
    var sec = el("section", { class: "table", "data-table": x.t.name });
    var h = el("h3", {}, x.t.name + " "); var count = el("span", { class: "count" }); h.appendChild(count);
    sec.appendChild(h);
    var wrap = el("div", { class: "tablewrap" }), table = el("table", { id: "table-" + n });
    var thead = el("thead"), hr = el("tr");
    x.t.columns.forEach(function (c, k) {
      var th = el("th", { "data-col": String(k) }, c);
      th.addEventListener("click", function () {
        if (x.sort === k) x.dir = -x.dir; else { x.sort = k; x.dir = 1; }
        Array.prototype.forEach.call(hr.children, function (o) { o.className = ""; });
        th.className = x.dir > 0 ? "asc" : "desc";
        render(x);
      });
      hr.appendChild(th);
    });
    thead.appendChild(hr); table.appendChild(thead);
    x.tbody = el("tbody"); table.appendChild(x.tbody);
    wrap.appendChild(table); sec.appendChild(wrap);
    x.sec = sec; x.count = count;
    host.appendChild(sec);
  });
  function render(x) {
    var rows = x.t.rows.filter(function (r) { return rowMatches(x, r); });
    if (x.sort !== null) {
      var k = x.sort, dir = x.dir;
      rows = rows.slice().sort(function (a, b) {
        var na = num(a[k]), nb = num(b[k]);
        if (na !== null && nb !== null) return dir * (na - nb);
        if (a[k] === null) return 1; if (b[k] === null) return -1;
        return dir * String(a[k]).localeCompare(String(b[k]));
      });
    }
    var frag = document.createDocumentFragment();
    rows.forEach(function (r) {
      var tr = el("tr");
      r.forEach(function (v) { tr.appendChild(el("td", {}, show(v))); });
      frag.appendChild(tr);
    });
    x.tbody.replaceChildren(frag);
    x.count.textContent = "(" + rows.length + " of " + x.t.rows.length + " rows)";
    x.count.dataset.shown = String(rows.length);
    x.shown = rows.length;
  }

  /* figures */
  var gallery = document.querySelector("#figures .gallery");
  var figures = D.figures.map(function (f) {
    var fig = el("figure", { "data-figure": f.name });
    var img = el("img", { src: f.src, alt: f.name, loading: "lazy" });
    fig.appendChild(img); fig.appendChild(el("figcaption", {}, f.name));
    gallery.appendChild(fig);
    return { f: f, el: fig };
  });
  function figureMatches(f) {
    var m = f.meta || {};
    if (state.study && m.study !== undefined && m.study !== state.study) return false;
    if (state.sensor && m.sensor !== undefined && m.sensor !== state.sensor) return false;
    if (state.terrain && m.terrain !== undefined && m.terrain !== state.terrain) return false;
    if (state.regime && m.k !== undefined && regimeOf(m.k, m.sigma_noise) !== state.regime) return false;
    if (state.text && f.name.toLowerCase().indexOf(state.text) < 0) return false;
    return true;
  }

  /* per study: grids where the pair differs most */
  var dhost = document.getElementById("diffs");
  if (!D.diffs.length) dhost.appendChild(el("p", { class: "count" }, "no episode rows in this folder: see the note above"));
  var diffSections = D.diffs.map(function (d) {
    var sec = el("section", { class: "diff", "data-study": d.study });
    sec.appendChild(el("h3", {}, "study " + d.study + (d.labels ? ": " + d.labels[0] + " − " + d.labels[1] + " (" + d.grids + " grids compared)" : "")));
    if (d.note) { sec.appendChild(el("p", { class: "count" }, d.note)); dhost.appendChild(sec); return { d: d, el: sec, trs: [] }; }
    var table = el("table"), thead = el("thead"), hr = el("tr");
    ["regime", "sensor", "terrain", "seed", "grid", "v " + d.labels[0], "v " + d.labels[1], "difference", "episode"].forEach(function (c) { hr.appendChild(el("th", {}, c)); });
    thead.appendChild(hr); table.appendChild(thead);
    var tbody = el("tbody"), trs = [];
    d.rows.forEach(function (r) {
      var tr = el("tr", { "data-regime": regimeOf(r.k, r.sigma_noise), "data-sensor": r.sensor, "data-terrain": r.terrain });
      [regimeOf(r.k, r.sigma_noise), r.sensor, r.terrain, r.seed, r.grid, show(r.v_a), show(r.v_b), show(r.diff)].forEach(function (v) { tr.appendChild(el("td", {}, String(v))); });
      var td = el("td");
      if (r.href) { var a = el("a", { href: r.href }, "open in viewer"); td.appendChild(a); if (r.check) td.appendChild(el("span", { class: "count" }, " · " + r.check)); }
      else td.textContent = "not written (only the top N are; see --top)";
      tr.appendChild(td); tbody.appendChild(tr); trs.push({ r: r, el: tr });
    });
    table.appendChild(tbody); sec.appendChild(table); dhost.appendChild(sec);
    return { d: d, el: sec, trs: trs };
  });

  function apply() {
    tables.forEach(function (x) {
      var ok = tableApplies(x);
      x.sec.classList.toggle("hidden", !ok);
      if (ok) render(x);
    });
    figures.forEach(function (f) { f.el.classList.toggle("hidden", !figureMatches(f.f)); });
    diffSections.forEach(function (s) {
      var studyOk = !state.study || s.d.study === state.study;
      var policyOk = !state.policy || !s.d.pair || s.d.pair.indexOf(state.policy) >= 0;
      s.el.classList.toggle("hidden", !(studyOk && policyOk));
      s.trs.forEach(function (t) {
        var r = t.r, ok = (!state.regime || regimeOf(r.k, r.sigma_noise) === state.regime) &&
          (!state.sensor || r.sensor === state.sensor) && (!state.terrain || r.terrain === state.terrain);
        t.el.classList.toggle("hidden", !ok);
      });
    });
    document.body.dataset.filtered = JSON.stringify(state);
  }
  apply();
  window.resultsIndex = {
    data: D,
    state: state,
    shown: function () { return tables.map(function (x) { return { name: x.t.name, shown: x.sec.classList.contains("hidden") ? 0 : x.shown, total: x.t.rows.length, visible: !x.sec.classList.contains("hidden") }; }); }
  };
  window.viewerReadyMs = performance.now();
  window.viewerReady = true;
})();
