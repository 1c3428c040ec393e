// The page of `gpu-align report` (src/report): draws the sections the
// Rust side wrote as JSON into #report-data. Charts are uPlot (vendored);
// the trial player draws on a canvas. What the page did is kept in
// window.gpuAlignReport and in data- attributes, for the browser test
// (tests/report-browser.sh) and anyone curious.
"use strict";
(function () {
  const state = { errors: [], charts: [], player: null };
  window.gpuAlignReport = state;
  const body = document.body;
  function recordError(message) {
    state.errors.push(String(message));
    body.dataset.errors = String(state.errors.length);
    let box = document.getElementById("page-errors");
    if (!box) {
      box = document.createElement("pre");
      box.id = "page-errors";
      box.className = "errors";
      document.getElementById("report").prepend(box);
    }
    box.textContent = "This page hit an error: " + state.errors.join("\n");
  }
  window.addEventListener("error", (e) => recordError(e.message));
  body.dataset.errors = "0";

  // Categorical colours that stay apart for the colour-blind too (Okabe–Ito,
  // then Tableau's), cycled.
  const PALETTE = ["#0072b2", "#e69f00", "#009e73", "#d55e00", "#cc79a7", "#56b4e9",
    "#b8860b", "#000000", "#8c564b", "#7f7f7f", "#17becf", "#9467bd", "#2ca02c", "#bcbd22"];

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c);
    return e;
  }

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  const u16 = (b64) => new Uint16Array(bytes(b64).buffer);
  const u32 = (b64) => new Uint32Array(bytes(b64).buffer);
  const f32 = (b64) => new Float32Array(bytes(b64).buffer);

  function formatCell(text) {
    if (text === "" || !/^-?[0-9.]+(e-?[0-9]+)?$/i.test(text)) return text;
    const x = Number(text);
    if (Number.isInteger(x)) return text;
    return Math.abs(x) >= 1000 ? x.toFixed(1) : x.toPrecision(4);
  }

  // ---- charts ---------------------------------------------------------
  // The robot chart's two series: the command (blue) and the heading (vermilion).
  const COMMAND_HEADING = ["#0072b2", "#d55e00"];
  // The absolute heading, a toggled series beside the relative one.
  const ABSOLUTE_HEADING = "#777";
  const WINDOW_S = 20;
  // Under drive: the seconds of path drawn behind each robot, for up to this many robots.
  const TRAIL_S = 5;
  const TRAIL_ROBOTS = 4096;
  const INTEGER_STEPS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000];

  // The parent's content width (its padding aside), so that no chart
  // overflows the page.
  function chartWidth(div) {
    const parent = div.parentElement, css = getComputedStyle(parent);
    const inner = parent.clientWidth - parseFloat(css.paddingLeft) - parseFloat(css.paddingRight);
    return Math.max(300, Math.min(1100, Math.floor(inner) - 4));
  }

  // One line for each quantity a chart shows (SPEC §7), under the chart.
  const DEFINITIONS = [
    [/\bFF\b/, "FF: a genotype's training fitness, the mean of F_e over its trials; F_e: one trial's mean over its second half of 1 − H_t/π (or of R)."],
    [/mean F\b/, "mean F: a generation's best genotype, its mean F_e over fresh trials (post-evaluation)."],
    [/\bH_t\b/, "H_t: the largest angular distance between two robots' headings after step t, 0 (aligned) to π (opposite)."],
    [/\bP\b/, "P: polarisation, the sum over robots of the angular distance to the nearest other heading: 0 aligned, π on average for random headings."],
    [/\bR\b/, "R: the order parameter, the length of the mean of the robots' unit heading vectors: 1 aligned, about √(π/4N) for random headings."],
  ];

  function addChart(parent, spec, extra) {
    const div = el("div", { class: "chart", "data-chart": spec.title, "data-series": String(spec.series.length) });
    parent.append(div);
    const xAxis = { label: spec.x_label, stroke: "#333", grid: { stroke: "#eee" } };
    if (spec.x_integer) {
      xAxis.incrs = INTEGER_STEPS;
      xAxis.values = (u, splits) => splits.map((v) => (Number.isInteger(v) ? String(v) : ""));
    }
    // A run's best (solid) and mean (dashed) share a colour: the legend says which is which.
    const paired = isPaired(spec);
    const opts = {
      title: spec.title,
      width: chartWidth(div),
      height: (extra && extra.height) || 300,
      scales: { x: spec.x_log2 ? { time: false, distr: 3, log: 2 } : { time: false } },
      axes: [xAxis, { label: spec.y_label, stroke: "#333", grid: { stroke: "#eee" }, size: 60 }],
      series: [{ label: spec.x_label }].concat(spec.series.map((s, i) => ({
        label: paired ? `${s.label} (${s.dashed ? "dashed" : "solid"})` : s.label,
        stroke: PALETTE[Math.floor(seriesColour(spec, i)) % PALETTE.length],
        width: 1.5,
        dash: s.dashed ? [6, 4] : undefined,
        spanGaps: true,
        points: { show: spec.x.length <= 40 },
      }))),
      cursor: { drag: { x: true, y: false } },
      legend: { live: true },
      hooks: {
        draw: [(u) => {
          // A series counts as drawn when it is shown and has a value in view.
          let drawn = 0;
          for (let i = 1; i < u.series.length; i++) {
            if (u.series[i].show && u.data[i].some((v) => v !== null && v !== undefined)) drawn++;
          }
          div.dataset.drawnSeries = String(drawn);
        }],
      },
    };
    if (extra && extra.hooks) {
      for (const [name, fns] of Object.entries(extra.hooks)) opts.hooks[name] = (opts.hooks[name] || []).concat(fns);
    }
    if (extra && extra.scales) Object.assign(opts.scales, extra.scales);
    if (extra && extra.yAxis) Object.assign(opts.axes[1], extra.yAxis);
    if (extra && extra.axes) opts.axes = opts.axes.concat(extra.axes);
    if (extra && extra.seriesOptions) {
      extra.seriesOptions.forEach((o, i) => Object.assign(opts.series[i + 1], o));
    }
    // A series hidden until its legend entry is clicked does not count as one to draw.
    div.dataset.series = String(opts.series.slice(1).filter((s) => s.show !== false).length);
    const data = [spec.x].concat(spec.series.map((s) => s.values));
    const plot = new uPlot(opts, data, div);
    const words = [spec.title, spec.y_label].concat(spec.series.map((s) => s.label)).join(" ");
    const defined = DEFINITIONS.filter(([term]) => term.test(words)).map(([, text]) => text);
    if (defined.length) div.append(el("p", { class: "hint definitions", text: defined.join(" ") }));
    state.charts.push({ title: spec.title, series: spec.series.length, plot: plot, div: div });
    if (spec.series.length > 8) {
      div.append(el("p", { class: "hint", text: "Click a legend entry to hide or show its series; drag across the plot to zoom, double-click to zoom out." }));
    }
    return plot;
  }

  // A run's best and mean share a colour: series i of "seed S best/mean" pairs.
  function isPaired(spec) {
    return spec.series.length > 0 && spec.series.length % 2 === 0 && spec.series.every((s, j) => s.dashed === (j % 2 === 1));
  }
  function seriesColour(spec, i) {
    return isPaired(spec) ? i / 2 : i;
  }

  window.addEventListener("resize", () => {
    // A chart the page has let go (the robot panel's, on a new pick) goes.
    state.charts = state.charts.filter((c) => c.div.isConnected);
    for (const c of state.charts) c.plot.setSize({ width: chartWidth(c.div), height: c.plot.height });
  });

  function addTable(parent, spec) {
    const table = el("table", { class: "data" });
    table.append(el("caption", { text: spec.title }));
    const head = el("tr");
    for (const c of spec.columns) head.append(el("th", { text: c }));
    table.append(el("thead", {}, head));
    const tbody = el("tbody");
    for (const row of spec.rows) {
      const tr = el("tr");
      for (const cell of row) tr.append(el("td", { text: formatCell(cell), title: cell }));
      tbody.append(tr);
    }
    table.append(tbody);
    parent.append(el("div", { class: "table-wrap" }, table));
  }

  function addMeta(parent, spec) {
    const dl = el("dl", { class: "meta" });
    for (const [k, v] of spec.items) dl.append(el("dt", { text: k }), el("dd", { text: v }));
    parent.append(dl);
    if (spec.config) {
      parent.append(el("details", {}, el("summary", { text: "Config" }), el("pre", { text: spec.config })));
    }
  }

  // ---- the trial player ------------------------------------------------
  // One recorded trial (src/report/player.rs): the arena on a canvas with
  // its controls, the picked robot's panel beside it and the group's chart
  // under both, all showing the cursor's frame. `addPlayer` puts the parts
  // together; each part reads the trial's frames (`trialFrames`) and the
  // cursor, and draws its own.
  const TAU = 2 * Math.PI;

  // The player's data decoded once, with what every part derives from it.
  function trialFrames(p) {
    const n = p.robots;
    const heading = u16(p.heading);
    const pos = f32(p.positions);
    // Under drive each frame's centres (SPEC §10), else the layout's.
    const tracks = p.tracks ? f32(p.tracks) : null;
    const theta = (k, i) => (heading[k * n + i] / 65536) * TAU;
    const frameTime = (k) => k * p.stride * p.dt_s;
    // The group's mean heading at each frame, atan2(Σ sin θ, Σ cos θ):
    // what alignment is measured against.
    const meanHeading = Array.from({ length: p.frames }, (_, k) => {
      let x = 0, y = 0;
      for (let i = 0; i < n; i++) { const a = theta(k, i); x += Math.cos(a); y += Math.sin(a); }
      return Math.atan2(y, x);
    });
    return {
      n, pos, tracks, theta, frameTime,
      flags: p.flags ? bytes(p.flags) : null,
      senders: p.senders ? u32(p.senders) : null,
      // With proximity sensors (SPEC §11): per robot and frame, the sensors that read a contact.
      contacts: p.contacts ? bytes(p.contacts) : null,
      earshot: p.earshot ? { starts: u32(p.earshot.starts), senders: u32(p.earshot.senders) } : null,
      X: tracks ? (k, i) => tracks[2 * (k * n + i)] : (k, i) => pos[2 * i],
      Y: tracks ? (k, i) => tracks[2 * (k * n + i) + 1] : (k, i) => pos[2 * i + 1],
      // The robots with a step-by-step record, by number.
      details: new Map(p.detail.map((d) => [d.robot, d])),
      times: Array.from({ length: p.frames }, (_, k) => frameTime(k)),
      // Robot i's heading relative to the group's mean at frame k, degrees in (−180, 180].
      relative: (k, i) => {
        let d = ((theta(k, i) - meanHeading[k]) * 180) / Math.PI;
        d -= 360 * Math.round(d / 360);
        return d <= -180 ? d + 360 : d;
      },
    };
  }

  // A series of wrapped angles with a gap (null) where it wraps, so no
  // line crosses the chart.
  const unwrapGaps = (values) => values.map((v, k) => (k > 0 && values[k - 1] !== null && v !== null && Math.abs(v - values[k - 1]) > 180 ? null : v));

  // The section: title and notes, the arena's canvas with its controls and
  // legend, and the robot panel beside it.
  function playerLayout(parent, p, trial) {
    const section = el("section", { class: "player", "data-frames": String(p.frames), "data-frame": "0", "data-frame-seconds": String(p.stride * p.dt_s) });
    parent.append(section);
    section.append(el("h2", { text: "Trial player" }));
    section.append(el("p", { class: "sub", text: `${p.title}: N = ${trial.n} on ${p.layout}, ${p.model}; seed ${p.seed}, trial ${p.trial}, F_e = ${Number.isFinite(p.fitness) ? p.fitness.toFixed(4) : "not recorded"}` }));
    for (const note of p.notes) section.append(el("p", { class: "note", text: note }));

    const grid = el("div", { class: "player-grid" });
    section.append(grid);
    const stage = el("div", { class: "stage" });
    const canvas = el("canvas", { class: "arena", width: "640", height: "560" });
    stage.append(canvas);
    const controls = el("div", { class: "controls" });
    const button = (label, title) => el("button", { type: "button", title: title, text: label });
    const buttons = {
      first: button("|◀", "first frame"),
      back: button("◀", "one frame back"),
      play: button("▶", "play / pause (space)"),
      fwd: button("▶|", "one frame on"),
    };
    const scrub = el("input", { type: "range", min: "0", max: String(p.frames - 1), value: "0", step: "1", "aria-label": "frame" });
    const speed = el("select", { "aria-label": "speed" });
    for (const s of [1, 5, 10, 30, 100]) {
      const o = el("option", { value: String(s), text: `${s}× (sim s per s)` });
      if (s === 10) o.selected = true;
      speed.append(o);
    }
    const clock = el("span", { class: "clock" });
    controls.append(buttons.first, buttons.back, buttons.play, buttons.fwd, scrub, speed, clock);
    stage.append(controls);
    stage.append(el("p", { class: "legend", text: "Disc colour: heading (hue wheel, red = 0°); black mark: heading; orange ring: emitting at this step; blue line: a signal received, sender → receiver" + (trial.contacts ? "; red dot on the rim: a proximity sensor that reads a body within half its reach (x > 0.5)" : "") + (trial.tracks ? `; grey: each robot's path over the last ${TRAIL_S} s, the view following the swarm's centroid` : "") + ". Scroll to zoom, drag to pan, click a robot to pick it." }));
    grid.append(stage);
    const panel = el("div", { class: "robot-panel" });
    grid.append(panel);
    return { section, stage, canvas, panel, buttons, scrub, speed, clock };
  }

  // The arena at the cursor's frame. World (metres, y up) to canvas
  // pixels, with zoom and pan; robots that drive: the view centres on each
  // frame's centroid, at the scale that holds the widest frame. A click on
  // a robot calls `pick` with its number.
  function arenaView(p, trial, ui, cursor, pick) {
    const { n, pos, tracks, X, Y, theta, flags, senders, earshot, contacts, details } = trial;
    const { stage, canvas } = ui;
    let minX = Infinity, maxX = -Infinity, minY = Infinity, maxY = -Infinity;
    const centroid = [];
    for (let k = 0; k < (tracks ? p.frames : 1); k++) {
      let lx = Infinity, hx = -Infinity, ly = Infinity, hy = -Infinity, sx = 0, sy = 0;
      for (let i = 0; i < n; i++) {
        const x = X(k, i), y = Y(k, i);
        lx = Math.min(lx, x); hx = Math.max(hx, x); ly = Math.min(ly, y); hy = Math.max(hy, y);
        sx += x; sy += y;
      }
      centroid.push([sx / n, sy / n]);
      minX = Math.min(minX, lx - sx / n); maxX = Math.max(maxX, hx - sx / n);
      minY = Math.min(minY, ly - sy / n); maxY = Math.max(maxY, hy - sy / n);
    }
    if (!tracks) {
      // The layout's own box, centred on its middle.
      minX = Infinity; maxX = -Infinity; minY = Infinity; maxY = -Infinity;
      for (let i = 0; i < n; i++) {
        minX = Math.min(minX, pos[2 * i]); maxX = Math.max(maxX, pos[2 * i]);
        minY = Math.min(minY, pos[2 * i + 1]); maxY = Math.max(maxY, pos[2 * i + 1]);
      }
      centroid[0] = [(minX + maxX) / 2, (minY + maxY) / 2];
      minX -= centroid[0][0]; maxX -= centroid[0][0]; minY -= centroid[0][1]; maxY -= centroid[0][1];
    }
    const margin = 3 * p.body_radius_m;
    const view = { zoom: 1, panX: 0, panY: 0 };
    const ctx = canvas.getContext("2d");
    function fit() {
      const dpr = window.devicePixelRatio || 1;
      const w = Math.max(320, Math.min(720, stage.clientWidth || 640));
      const h = Math.round(w * 0.85);
      canvas.style.width = w + "px";
      canvas.style.height = h + "px";
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      view.w = w; view.h = h;
    }
    function scale() {
      const base = Math.min(view.w / (maxX - minX + 2 * margin), view.h / (maxY - minY + 2 * margin));
      return base * view.zoom;
    }
    function toScreen(x, y) {
      const s = scale();
      const [cx, cy] = centroid[tracks ? cursor.frame : 0];
      const mx = cx + (minX + maxX) / 2, my = cy + (minY + maxY) / 2;
      return [view.w / 2 + (x - mx) * s + view.panX, view.h / 2 - (y - my) * s + view.panY];
    }
    const at = (k, i) => toScreen(X(k, i), Y(k, i));

    // Paths under everything.
    function drawPaths(k) {
      const back = Math.max(1, Math.round(TRAIL_S / (p.stride * p.dt_s)));
      ctx.strokeStyle = "rgba(90, 90, 90, 0.45)";
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        const [x0, y0] = at(Math.max(0, k - back), i);
        ctx.moveTo(x0, y0);
        for (let j = Math.max(0, k - back) + 1; j <= k; j++) { const [x, y] = at(j, i); ctx.lineTo(x, y); }
      }
      ctx.stroke();
    }
    // Signals under the robots: sender → receiver, from the senders'
    // bits, or else from each receiver's earshot (spin).
    function drawSignals(k, r) {
      ctx.strokeStyle = "rgba(0, 90, 200, 0.55)";
      ctx.lineWidth = Math.max(1, Math.min(2.5, r / 8));
      ctx.beginPath();
      let lines = 0;
      for (let i = 0; i < n && lines < 20000; i++) {
        const [x1, y1] = at(k, i);
        if (senders) {
          const bits = senders[k * n + i];
          for (let j = 0; j < n; j++) {
            if ((bits >>> j) & 1) {
              const [x0, y0] = at(k, j);
              ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); lines++;
            }
          }
        } else if (earshot && (flags[k * n + i] & 2)) {
          for (let e = earshot.starts[i]; e < earshot.starts[i + 1]; e++) {
            const j = earshot.senders[e];
            if (flags[k * n + j] & 1) {
              const [x0, y0] = at(k, j);
              ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); lines++;
            }
          }
        }
      }
      ctx.stroke();
    }
    // Robot i at frame k, a disc of radius r (a square where it is small).
    function drawRobot(k, i, r, small) {
      const [x, y] = at(k, i);
      if (x < -r || y < -r || x > view.w + r || y > view.h + r) return;
      const t = theta(k, i);
      const emitting = flags && k > 0 && (flags[k * n + i] & 1);
      ctx.fillStyle = `hsl(${(t * 180) / Math.PI}, 75%, 58%)`;
      if (small) {
        ctx.fillRect(x - r, y - r, 2 * r, 2 * r);
        if (emitting) { ctx.fillStyle = "#ff7f0e"; ctx.fillRect(x - r / 2, y - r / 2, r, r); }
        return;
      }
      ctx.beginPath();
      ctx.arc(x, y, r, 0, TAU);
      ctx.fill();
      ctx.lineWidth = emitting ? Math.min(5, Math.max(2, r / 6)) : 1;
      ctx.strokeStyle = emitting ? "#ff7f0e" : "#555";
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + r * Math.cos(t), y - r * Math.sin(t));
      ctx.lineWidth = Math.max(1.5, r / 8);
      ctx.strokeStyle = "#111";
      ctx.stroke();
      if (contacts && k > 0 && contacts[k * n + i]) {
        // A red dot on the rim at each sensor that reads a body at arm's length.
        ctx.fillStyle = "#d62728";
        const bits = contacts[k * n + i];
        for (let j = 0; j < 8; j++) {
          if (!((bits >> j) & 1)) continue;
          const a = t + p.sensor_bearings_rad[j];
          ctx.beginPath();
          ctx.arc(x + r * Math.cos(a), y - r * Math.sin(a), Math.max(1.5, r / 4), 0, TAU);
          ctx.fill();
        }
      }
      if (n > 32 && details.has(i)) {
        ctx.setLineDash([3, 3]); ctx.lineWidth = 1; ctx.strokeStyle = "#000";
        ctx.beginPath(); ctx.arc(x, y, r + 2, 0, TAU); ctx.stroke(); ctx.setLineDash([]);
      }
    }
    function draw() {
      const k = cursor.frame;
      ctx.fillStyle = "#fff";
      ctx.fillRect(0, 0, view.w, view.h);
      const r = Math.max(p.body_radius_m * scale(), 0.75);
      if (tracks && n <= TRAIL_ROBOTS) drawPaths(k);
      if (k > 0 && flags) drawSignals(k, r);
      for (let i = 0; i < n; i++) drawRobot(k, i, r, r < 3);
      // The picked robot.
      const [px, py] = at(k, cursor.picked);
      ctx.lineWidth = 2.5;
      ctx.strokeStyle = "#000";
      ctx.beginPath();
      ctx.arc(px, py, Math.max(r + 4, 6), 0, TAU);
      ctx.stroke();
    }

    // Zoom about the pointer, pan by dragging, pick by clicking.
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      const f = e.deltaY < 0 ? 1.25 : 0.8;
      const rect = canvas.getBoundingClientRect();
      const mx = e.clientX - rect.left - view.w / 2, my = e.clientY - rect.top - view.h / 2;
      view.panX = mx - (mx - view.panX) * f;
      view.panY = my - (my - view.panY) * f;
      view.zoom *= f;
      draw();
    }, { passive: false });
    let drag = null;
    canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, moved: false }; });
    window.addEventListener("mousemove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) { view.panX += dx; view.panY += dy; drag.x = e.clientX; drag.y = e.clientY; draw(); }
    });
    window.addEventListener("mouseup", (e) => {
      if (drag && !drag.moved) {
        const rect = canvas.getBoundingClientRect();
        const mx = e.clientX - rect.left, my = e.clientY - rect.top;
        let best = -1, bestD = Infinity;
        for (let i = 0; i < n; i++) {
          const [x, y] = at(cursor.frame, i);
          const d = (x - mx) ** 2 + (y - my) ** 2;
          if (d < bestD) { bestD = d; best = i; }
        }
        const r = Math.max(p.body_radius_m * scale(), 6);
        if (best >= 0 && bestD <= (2 * r) ** 2) pick(best);
      }
      drag = null;
    });
    return { fit, draw };
  }

  // A chart hook that marks the cursor's frame with a red line.
  function frameMarker(trial, cursor) {
    return {
      draw: [(u) => {
        const x = u.valToPos(trial.frameTime(cursor.frame), "x", true);
        const c = u.ctx;
        c.save(); c.strokeStyle = "#d00"; c.lineWidth = 1.5;
        c.beginPath(); c.moveTo(x, u.bbox.top); c.lineTo(x, u.bbox.top + u.bbox.height); c.stroke(); c.restore();
      }],
    };
  }

  // Under the arena: H_t, P and R of the group (and K, C, Φ under drive).
  function groupChart(section, p, trial, marker) {
    const div = el("div", { class: "group-chart" });
    section.append(div);
    return addChart(div, {
      title: "The group over the trial",
      x_label: "second", y_label: "radians", x_integer: true, x_log2: false, x: trial.times,
      series: [
        { label: "H_t (rad)", values: p.spread, dashed: false },
        { label: "polarisation P (rad)", values: p.polarisation, dashed: false },
        { label: "order parameter R", values: p.order, dashed: true },
      ].concat(p.drive ? [
        { label: "K, not alone", values: p.drive.not_alone, dashed: true },
        { label: "C, largest cluster", values: p.drive.cluster, dashed: true },
        { label: `Φ, travel over the last ${p.drive.travel_window_s} s`, values: p.drive.travel, dashed: true },
      ] : []),
    }, {
      height: 240,
      hooks: marker,
      scales: { R: { range: [0, 1] } },
      axes: [{ scale: "R", side: 1, label: p.drive ? "R, K, C, Φ" : "R", grid: { show: false }, size: 50 }],
      seriesOptions: [{}, {}, { scale: "R" }].concat(p.drive ? [{ scale: "R" }, { scale: "R" }, { scale: "R" }] : []),
    });
  }

  // The picked robot, step by step: its command and heading in a window
  // that follows the cursor, the whole trial's overview (a click there
  // calls `seek` with a frame), and its neurons' firing rates.
  function robotPanel(p, trial, ui, cursor, marker, seek) {
    const { theta, relative, frameTime, times, details } = trial;
    const { section, panel } = ui;
    const neurons = p.neurons;
    // The chart of the picked robot, and where it has a step-by-step
    // record, that record decoded with the canvases it is drawn on.
    let plot = null, record = null;
    function pick() {
      const robot = cursor.picked;
      panel.replaceChildren();
      const d = details.get(robot);
      panel.append(el("h3", { text: `Robot ${robot}` }));
      const status = el("p", { class: "robot-status" });
      panel.append(status);
      const steps = p.steps;
      const headingSeries = times.map((_, k) => (theta(k, robot) * 180) / Math.PI);
      const relativeSeries = unwrapGaps(times.map((_, k) => relative(k, robot)));
      // The relative heading as a line that goes to 0 as the group aligns;
      // the absolute heading as dots on its own 0–360° scale, hidden until
      // its legend entry is clicked.
      const headingOptions = [
        { scale: "deg", stroke: COMMAND_HEADING[1], width: 1.5, spanGaps: false, points: { show: false } },
        { scale: "abs", show: false, stroke: ABSOLUTE_HEADING, paths: () => null, points: { show: true, size: 4, stroke: ABSOLUTE_HEADING, fill: ABSOLUTE_HEADING } },
      ];
      const headingScales = { deg: { range: [-180, 180] }, abs: { range: [0, 360] } };
      const headingAxis = { scale: "deg", label: "heading − group mean (°)", stroke: COMMAND_HEADING[1], grid: { show: false }, size: 50, incrs: [45, 90] };
      if (!d) {
        const kept = p.detail.map((x) => x.robot).join(", ");
        panel.append(el("p", { class: "note", text: `No step-by-step record for robot ${robot}: the page keeps it for robots ${kept} (dashed rings).` }));
        plot = addChart(panel, {
          title: "Heading relative to the group's mean", x_label: "second", y_label: "degrees", x_integer: true, x_log2: false, x: times,
          series: [{ label: "heading − group mean (°)", values: relativeSeries, dashed: false }, { label: "heading (°, 0–360)", values: headingSeries, dashed: false }],
        }, { height: 220, hooks: marker, scales: headingScales, yAxis: Object.assign({}, headingAxis, { side: 3 }), seriesOptions: headingOptions });
        record = null;
        return;
      }
      const command = f32(d.command);
      record = { rates: bytes(d.rates), sensors: bytes(d.sensors), messageIn: bytes(d.message_in), sent: bytes(d.sent), command, status, steps };
      const stepTimes = Array.from({ length: steps }, (_, t) => (t + 1) * p.dt_s);
      // Heading per frame, on the steps' axis (frame k ends step k·stride − 1).
      const relativeAtStep = new Array(steps).fill(null), headingAtStep = new Array(steps).fill(null);
      for (let k = 1; k < p.frames; k++) {
        relativeAtStep[k * p.stride - 1] = relativeSeries[k];
        headingAtStep[k * p.stride - 1] = headingSeries[k];
      }
      // The command swings every few steps: a window of WINDOW_S seconds
      // that follows the playhead shows it step by step; the overview
      // below it holds the whole trial and moves the playhead on a click.
      plot = addChart(panel, {
        title: `Wheel command and heading relative to the group's mean, ${WINDOW_S} s around the frame`, x_label: "second", y_label: "command c", x_integer: true, x_log2: false, x: stepTimes,
        series: [
          { label: "command c", values: Array.from(command), dashed: false },
          { label: "heading − group mean (°)", values: relativeAtStep, dashed: false },
          { label: "heading (°, 0–360)", values: headingAtStep, dashed: false },
        ],
      }, {
        height: 260, hooks: marker,
        yAxis: { stroke: COMMAND_HEADING[0] },
        scales: Object.assign({ y: { range: [-1.15, 1.15] } }, headingScales),
        axes: [Object.assign({}, headingAxis, { side: 1 })],
        // The relative heading is sampled once a frame: its line joins the frames across the steps between.
        seriesOptions: [{ stroke: COMMAND_HEADING[0], width: 1.25, points: { show: false } }, Object.assign({}, headingOptions[0], { spanGaps: p.stride > 1 }), headingOptions[1]],
      });
      const overview = el("canvas", { class: "overview", width: String(plot.width), height: "56", title: "The whole trial: click to move the playhead there" });
      panel.append(overview);
      overview.addEventListener("click", (e) => {
        const box = overview.getBoundingClientRect();
        const x = ((e.clientX - box.left) / box.width) * overview.width;
        const [left, w] = overviewSpan();
        const t = Math.max(0, Math.min(1, (x - left) / w)) * p.steps * p.dt_s;
        seek(Math.round(t / (p.stride * p.dt_s)));
      });
      record.overview = overview;
      const heat = el("canvas", { class: "heat", width: String(plot.width), height: String(neurons.length * 11 + 44) });
      panel.append(el("p", { class: "hint", text: `Above: the whole trial, the heading relative to the group's mean (−180° to 180°, 0 in the middle) and the command's range (the box is the window; click to move there). Below: the firing rates of the ${neurons.length} neurons in the same ${WINDOW_S} s, step by step, on the key at its foot (white 0, black 1; an input neuron with nothing sensed fires σ(0) = 0.5, mid grey): inputs S1–S8 and M1–M3, inter-neurons, outputs; red line: this frame. Click "heading (°, 0–360)" in the legend for the absolute heading.` }));
      panel.append(heat);
      record.heat = heat;
      followFrame();
      drawHeat();
    }
    // The x extent of the overview's plot area, lined up with the chart's.
    function overviewSpan() {
      const dpr = window.devicePixelRatio || 1;
      return [plot.bbox.left / dpr, plot.bbox.width / dpr];
    }
    // The window: WINDOW_S seconds around the frame, inside the trial.
    function windowAt(k) {
      const end = p.steps * p.dt_s;
      const lo = Math.max(0, Math.min(frameTime(k) - WINDOW_S / 2, end - WINDOW_S));
      return [lo, Math.min(end, lo + WINDOW_S)];
    }
    function followFrame() {
      if (!plot || !record) return;
      const [lo, hi] = windowAt(cursor.frame);
      plot.setScale("x", { min: lo, max: hi });
      section.dataset.robotWindow = `${lo},${hi}`;
      drawOverview(lo, hi);
    }
    // The whole trial in two lanes: the heading relative to the group's
    // mean (dots, −180° to 180° upwards), and under it the command's range
    // per pixel column (grey, −1 to 1).
    function drawOverview(lo, hi) {
      const c = record.overview.getContext("2d"), H = record.overview.height, lane = (H - 6) / 2;
      const [left, w] = overviewSpan(), end = p.steps * p.dt_s, steps = record.steps;
      c.fillStyle = "#fff"; c.fillRect(0, 0, record.overview.width, H);
      c.font = "9px sans-serif"; c.textBaseline = "middle"; c.fillStyle = COMMAND_HEADING[1];
      c.fillText("heading − mean", 2, 2 + lane / 2);
      c.fillStyle = COMMAND_HEADING[0];
      c.fillText("command", 2, 4 + 1.5 * lane);
      for (let k = 0; k < p.frames; k++) {
        const deg = relative(k, cursor.picked);
        c.fillStyle = COMMAND_HEADING[1];
        c.fillRect(left + (frameTime(k) / end) * w - 0.5, 2 + (1 - (deg + 180) / 360) * lane - 0.5, 1.5, 1.5);
      }
      const per = Math.max(1, Math.ceil(steps / w));
      c.fillStyle = "#9ab";
      for (let t0 = 0; t0 < steps; t0 += per) {
        let a = 1, b = -1;
        for (let t = t0; t < Math.min(steps, t0 + per); t++) { a = Math.min(a, record.command[t]); b = Math.max(b, record.command[t]); }
        const y = (v) => 4 + lane + ((1 - v) / 2) * lane;
        c.fillRect(left + (t0 / steps) * w, y(b), Math.max(1, (per / steps) * w), Math.max(1, y(a) - y(b)));
      }
      c.strokeStyle = "#000"; c.lineWidth = 1.5;
      c.strokeRect(left + (lo / end) * w, 1, Math.max(2, ((hi - lo) / end) * w), H - 2);
      c.strokeStyle = "#d00";
      const x = left + (frameTime(cursor.frame) / end) * w;
      c.beginPath(); c.moveTo(x, 0); c.lineTo(x, H); c.stroke();
    }
    // The firing rates of the window's steps, a row a neuron, with its key.
    function drawHeat() {
      if (!record) return;
      const c = record.heat.getContext("2d");
      const [left, w] = overviewSpan(), rowH = 11, steps = record.steps;
      const [lo, hi] = windowAt(cursor.frame);
      // The steps of the window: step t (0-based) ends at (t + 1)·dt.
      const first = Math.max(0, Math.round(lo / p.dt_s)), last = Math.min(steps, Math.round(hi / p.dt_s));
      c.fillStyle = "#fff"; c.fillRect(0, 0, record.heat.width, record.heat.height);
      c.font = "10px sans-serif"; c.fillStyle = "#222"; c.textBaseline = "middle";
      const cw = w / Math.max(1, last - first);
      for (let row = 0; row < neurons.length; row++) {
        c.fillStyle = "#222";
        c.fillText(neurons[row], 2, row * rowH + rowH / 2);
        for (let t = first; t < last; t++) {
          const v = 255 - record.rates[t * neurons.length + row];
          c.fillStyle = `rgb(${v}, ${v}, ${v})`;
          c.fillRect(left + (t - first) * cw, row * rowH, Math.ceil(cw), rowH - 1);
        }
      }
      const step = Math.max(0, cursor.frame * p.stride - 1);
      const x = left + ((step + 0.5 - first) / Math.max(1, last - first)) * w;
      c.strokeStyle = "#d00"; c.lineWidth = 1.5;
      c.beginPath(); c.moveTo(x, 0); c.lineTo(x, neurons.length * rowH); c.stroke();
      c.fillStyle = "#222";
      c.fillText(`${lo.toFixed(0)} s`, left, neurons.length * rowH + 10);
      const end = `${hi.toFixed(0)} s`;
      c.fillText(end, left + w - c.measureText(end).width, neurons.length * rowH + 10);
      // The key: the shades a firing rate takes, as the cells draw them.
      const keyY = neurons.length * rowH + 22, keyW = Math.min(240, w / 2);
      for (let x = 0; x < keyW; x++) {
        const v = 255 - Math.round((x / (keyW - 1)) * 255);
        c.fillStyle = `rgb(${v}, ${v}, ${v})`;
        c.fillRect(left + x, keyY, 1, 8);
      }
      c.strokeStyle = "#999"; c.lineWidth = 1;
      c.strokeRect(left, keyY, keyW, 8);
      c.beginPath(); c.moveTo(left + keyW / 2, keyY - 3); c.lineTo(left + keyW / 2, keyY + 11); c.stroke();
      c.fillStyle = "#222";
      c.fillText("firing rate 0 (white) to 1 (black); the mark: 0.5 = σ(0), an input neuron with nothing sensed", left + keyW + 8, keyY + 4);
      c.textBaseline = "middle";
      record.status.textContent = robotStatus();
    }
    // What the robot does at the cursor's step, in words.
    function robotStatus() {
      const { frame, picked } = cursor;
      if (frame === 0) {
        return `start, before step 0: heading ${((theta(0, picked) * 180) / Math.PI).toFixed(1)}° (${relative(0, picked).toFixed(1)}° from the group's mean), every potential 0`;
      }
      const t = frame * p.stride - 1;
      const bits = (x, k) => Array.from({ length: k }, (_, j) => (x >> j) & 1).join("");
      const s = record.sent[t];
      // Heading messages latch a Gray-coded sector of the sender's heading relative to the receiver's.
      const m = record.messageIn[t], k = m ^ (m >> 1) ^ (m >> 2);
      // A received signal always lights a sensor: none lit, nothing heard,
      // and the message input holds what the last step that heard set.
      let heard;
      if (record.sensors[t] === 0) {
        let from = t - 1;
        while (from >= 0 && record.sensors[from] === 0) from--;
        heard = from < 0
          ? `nothing heard yet (message in ${bits(m, 3)}, as at the start)`
          : `nothing heard (message in ${bits(m, 3)} held from step ${from})`;
      } else {
        heard = p.message === "heading"
          ? `message in ${bits(m, 3)} (a neighbour ${k * 45}° ± 22.5° from this heading)`
          : `message in ${bits(m, 3)}`;
      }
      return `step ${t} (as trace.csv numbers it): heading ${((theta(frame, picked) * 180) / Math.PI).toFixed(1)}° (${relative(frame, picked).toFixed(1)}° from the group's mean), sensors S1–S8 ${bits(record.sensors[t], 8)}, ${heard}, ` +
        (s & 1 ? (p.message === "heading" ? "emits its heading" : `emits ${bits(s >> 1, 3)}`) : "silent");
    }
    // The cursor moved: the window follows it, and the heat map redraws.
    function frameShown() {
      if (plot && record) followFrame();
      else if (plot) plot.redraw(false);
      drawHeat();
    }
    return { pick, frameShown };
  }

  // Play, pause, step and scrub: each moves the cursor through `show`.
  function playback(p, ui, cursor, show) {
    const { section, buttons, scrub, speed } = ui;
    let playing = false, last = null, owed = 0;
    function tick(now) {
      if (!playing) return;
      if (last !== null) owed += ((now - last) / 1000) * Number(speed.value);
      last = now;
      const perFrame = p.stride * p.dt_s;
      if (owed >= perFrame) {
        const k = Math.floor(owed / perFrame);
        owed -= k * perFrame;
        if (cursor.frame + k >= p.frames - 1) { show(p.frames - 1); setPlaying(false); return; }
        show(cursor.frame + k);
      }
      requestAnimationFrame(tick);
    }
    function setPlaying(on) {
      playing = on;
      buttons.play.textContent = on ? "❚❚" : "▶";
      section.dataset.playing = on ? "1" : "0";
      if (on) {
        if (cursor.frame >= p.frames - 1) show(0);
        last = null; owed = 0;
        requestAnimationFrame(tick);
      }
    }
    buttons.play.addEventListener("click", () => setPlaying(!playing));
    buttons.first.addEventListener("click", () => { setPlaying(false); show(0); });
    buttons.back.addEventListener("click", () => { setPlaying(false); show(cursor.frame - 1); });
    buttons.fwd.addEventListener("click", () => { setPlaying(false); show(cursor.frame + 1); });
    scrub.addEventListener("input", () => show(Number(scrub.value)));
    section.tabIndex = 0;
    section.addEventListener("keydown", (e) => {
      if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
      if (e.key === "ArrowRight") show(cursor.frame + 1);
      if (e.key === "ArrowLeft") show(cursor.frame - 1);
    });
    return { setPlaying };
  }

  function addPlayer(parent, p) {
    const trial = trialFrames(p);
    const ui = playerLayout(parent, p, trial);
    // The frame every part shows, and the robot the panel follows.
    const cursor = { frame: 0, picked: p.detail.length ? p.detail[0].robot : 0 };
    const arena = arenaView(p, trial, ui, cursor, pick);
    const marker = frameMarker(trial, cursor);
    const group = groupChart(ui.section, p, trial, marker);
    const robot = robotPanel(p, trial, ui, cursor, marker, show);
    const controls = playback(p, ui, cursor, show);
    function show(k) {
      const frame = Math.max(0, Math.min(p.frames - 1, k));
      cursor.frame = frame;
      ui.scrub.value = String(frame);
      ui.section.dataset.frame = String(frame);
      // Steps numbered from 0, as trace.csv does: frame k shows the group after step k·stride − 1.
      ui.clock.textContent = frame === 0
        ? `t = 0.0 s (start, before step 0; steps 0–${p.steps - 1})`
        : `t = ${trial.frameTime(frame).toFixed(1)} s (after step ${frame * p.stride - 1} of 0–${p.steps - 1})`;
      arena.draw();
      group.redraw(false);
      robot.frameShown();
    }
    function pick(i) {
      cursor.picked = i;
      robot.pick();
      show(cursor.frame);
    }
    window.addEventListener("resize", () => { arena.fit(); arena.draw(); });

    arena.fit();
    robot.pick();
    show(0);
    state.player = { section: ui.section, frames: p.frames, get frame() { return cursor.frame; }, setPlaying: controls.setPlaying, pick };
    if (location.hash.includes("autoplay")) controls.setPlaying(true);
  }

  // ---- the page -------------------------------------------------------
  try {
    const data = JSON.parse(document.getElementById("report-data").textContent);
    const root = document.getElementById("report");
    root.append(el("h1", { text: data.title }));
    root.append(el("p", { class: "sub", text: `gpu-align report of a ${data.kind === "unknown" ? "directory" : data.kind}` }));
    for (const s of data.sections) {
      if (s.type === "heading") root.append(el("h2", { text: s.text }));
      else if (s.type === "meta") addMeta(root, s);
      else if (s.type === "note") root.append(el("p", { class: "note", text: s.text }));
      else if (s.type === "chart") addChart(root, s);
      else if (s.type === "table") addTable(root, s);
      else if (s.type === "player") addPlayer(root, s);
    }
    body.dataset.charts = String(state.charts.length);
    // How far the page is wider than the window (0: no horizontal scrollbar).
    const page = document.documentElement;
    body.dataset.overflowX = String(Math.max(0, page.scrollWidth - page.clientWidth));
    body.dataset.status = "ready";
  } catch (e) {
    recordError(e && e.stack ? e.stack : e);
    body.dataset.status = "failed";
  }
})();
