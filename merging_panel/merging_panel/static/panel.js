// The operator panel's page: polls /api/state for the live view, sends the plan form to /api/preview, the previewed
// plan to /api/execute (after a confirmation naming its duration and target) and Stop to /api/stop.
"use strict";

const POLL_MS = 100; // live view period, start to start (10 Hz while a round trip takes less)
const FIELDS = ["start", "target", "profile", "duration", "standoff", "docking_axis", "creep_speed", "form"];
let preview = null; // the newest successful preview's summary
let updates = [];
let targetFilled = false;
let lastDrawing = null; // the newest drawing of the cell, from /api/state
let plannedPaths = null; // the previewed plan's paths: {joints: per positioner, reference}, [[x, y, z] mm, world]

// The two views of the cell: which world axes run right and up on the screen (REP 103: x forward, y left, z up)
const VIEWS = [
  { id: "drawing-top", right: 0, up: 1 },
  { id: "drawing-side", right: 0, up: 2 },
];
const VIEW_MARGIN = 0.12; // of the drawing's span, around the stroke boxes
const ARROW_OF_LIMIT = 0.3; // an arrow of the largest axis force limit spans this much of the view
const MAX_PATH_POINTS = 200;

const $ = (id) => document.getElementById(id);
const fmt = (value, digits) => (value === null || value === undefined ? "–" : Number(value).toFixed(digits));

function headers() {
  const result = { "Content-Type": "application/json" };
  const token = $("token").value;
  if (token) result["X-Operator-Token"] = token;
  return result;
}

async function post(path, body) {
  const response = await fetch(path, { method: "POST", headers: headers(), body: JSON.stringify(body) });
  return { status: response.status, body: await response.json() };
}

function renderPositioners(positioners) {
  const box = $("positioners");
  if (box.children.length !== positioners.length) {
    box.innerHTML = positioners
      .map(
        (p) => `<div class="positioner" id="pos-${p.name}"><h3>${p.name}: <span class="state"></span></h3>
        <div class="margin"></div><div class="message"></div>
        ${p.axes
          .map(
            (a) => `<div class="axis" id="axis-${a.joint}"><span>${a.joint}</span>
              <span><meter class="stroke"></meter> <span class="position"></span> mm</span>
              <span><meter class="force"></meter> <span class="force-value"></span> N</span></div>`
          )
          .join("")}</div>`
      )
      .join("");
  }
  for (const p of positioners) {
    const card = $(`pos-${p.name}`);
    const state = card.querySelector(".state");
    state.textContent = p.state;
    state.className = `state state-${p.state}`;
    card.querySelector(".margin").textContent =
      p.margin_ms === null ? "no heartbeat yet" : `heartbeat margin ${fmt(p.margin_ms, 0)} ms`;
    card.querySelector(".message").textContent = p.message;
    for (const a of p.axes) {
      const row = $(`axis-${a.joint}`);
      const stroke = row.querySelector(".stroke");
      [stroke.min, stroke.max] = a.stroke_mm;
      stroke.value = a.position_mm ?? 0;
      stroke.title = `stroke ${fmt(a.stroke_mm[0], 0)} … ${fmt(a.stroke_mm[1], 0)} mm`;
      row.querySelector(".position").textContent = fmt(a.position_mm, 4);
      const force = row.querySelector(".force");
      force.max = a.force_limit_n;
      force.high = 0.9 * a.force_limit_n;
      force.value = Math.abs(a.force_n ?? 0);
      force.title = `limit ${fmt(a.force_limit_n, 0)} N`;
      row.querySelector(".force-value").textContent = fmt(a.force_n, 0);
    }
  }
}

// The part's reference point: the centroid of its four ball joints (a point of the rigid part)
const centroid = (points) => [0, 1, 2].map((k) => points.reduce((sum, p) => sum + p[k], 0) / points.length);

function renderView(view, drawing) {
  const svg = $(view.id);
  const boxes = drawing.positioners.flatMap((p) => p.stroke_box_mm);
  const rights = boxes.map((c) => c[view.right]);
  const ups = boxes.map((c) => c[view.up]);
  const span = Math.max(Math.max(...rights) - Math.min(...rights), Math.max(...ups) - Math.min(...ups));
  const margin = VIEW_MARGIN * span;
  const [left, top] = [Math.min(...rights) - margin, -Math.max(...ups) - margin];
  const width = Math.max(...rights) - Math.min(...rights) + 2 * margin;
  const height = Math.max(...ups) - Math.min(...ups) + 2 * margin;
  svg.setAttribute("viewBox", `${left} ${top} ${width} ${height}`);
  const x = (p) => p[view.right];
  const y = (p) => -p[view.up]; // the screen's y runs down
  const point = (p) => `${x(p)},${y(p)}`;
  const parts = [];
  const labels = new Map(); // one label per box on the screen: positioners behind one another share it
  for (const p of drawing.positioners) {
    const [low, high] = p.stroke_box_mm;
    parts.push(
      `<rect class="stroke-box" x="${Math.min(x(low), x(high))}" y="${Math.min(y(low), y(high))}" ` +
        `width="${Math.abs(x(high) - x(low))}" height="${Math.abs(y(high) - y(low))}"/>`
    );
    const corner = point(high.map(Math.round));
    labels.set(corner, [...(labels.get(corner) ?? []), p.name]);
  }
  const middle = (Math.min(...rights) + Math.max(...rights)) / 2;
  for (const [corner, names] of labels) {
    const [cx, cy] = corner.split(",").map(Number);
    const anchor = cx > middle ? "end" : "start"; // inside the view
    parts.push(
      `<text class="label" x="${cx}" y="${cy - 0.01 * span}" font-size="${0.035 * span}" text-anchor="${anchor}">` +
        `${names.join(" / ")}</text>`
    );
  }
  const joints = drawing.positioners.filter((p) => p.ball_joint_mm).map((p) => p.ball_joint_mm);
  if (joints.length >= 3) {
    const centre = centroid(joints);
    const angle = (j) => Math.atan2(y(j) - y(centre), x(j) - x(centre));
    const outline = [...joints].sort((a, b) => angle(a) - angle(b));
    parts.push(`<polygon class="part" points="${outline.map(point).join(" ")}"/>`);
  }
  for (const path of plannedPaths?.joints ?? []) {
    parts.push(`<polyline class="plan-joint-path" points="${path.map(point).join(" ")}"/>`);
  }
  if (plannedPaths) parts.push(`<polyline class="plan-path" points="${plannedPaths.reference.map(point).join(" ")}"/>`);
  if (joints.length === drawing.positioners.length) {
    const reference = centroid(joints);
    parts.push(`<circle class="reference" cx="${x(reference)}" cy="${y(reference)}" r="${0.008 * span}"/>`);
  }
  const scale = (ARROW_OF_LIMIT * span) / drawing.force_limit_n; // mm per N
  for (const p of drawing.positioners) {
    if (!p.ball_joint_mm) continue;
    const j = p.ball_joint_mm;
    parts.push(`<circle class="ball-joint" cx="${x(j)}" cy="${y(j)}" r="${0.012 * span}"/>`);
    if (!p.force_n) continue;
    const tip = j.map((c, k) => c + scale * p.force_n[k]);
    const [dx, dy] = [x(tip) - x(j), y(tip) - y(j)];
    const length = Math.hypot(dx, dy);
    const head = Math.min(0.025 * span, 0.5 * length);
    const [ux, uy] = length > 0 ? [dx / length, dy / length] : [0, 0];
    const wing = (side) => `${x(tip) - head * ux + side * 0.5 * head * uy},${y(tip) - head * uy - side * 0.5 * head * ux}`;
    parts.push(
      `<g class="force-arrow load-${p.load}" data-positioner="${p.name}" data-load="${p.load}">` +
        `<line x1="${x(j)}" y1="${y(j)}" x2="${x(tip)}" y2="${y(tip)}"/>` +
        `<polygon points="${point(tip)} ${wing(1)} ${wing(-1)}"/>` +
        `<title>${p.name}: ${p.force_n.map((f) => fmt(f, 0)).join(", ")} N; most loaded axis at ` +
        `${fmt(100 * p.load_ratio, 0)} % of its limit</title></g>`
    );
  }
  svg.innerHTML = parts.join("");
}

function renderDetail(drawing) {
  // the reference point from above, mm from the previewed plan's end: a merge's millimetres, which the cell's
  // metres hide
  const svg = $("drawing-detail");
  const joints = drawing.positioners.map((p) => p.ball_joint_mm);
  if (!plannedPaths || joints.some((j) => !j)) {
    svg.setAttribute("viewBox", "-1 -1 2 2");
    svg.innerHTML = `<text class="label" x="0" y="0" font-size="0.1" text-anchor="middle">preview a plan to see its path</text>`;
    return;
  }
  const end = plannedPaths.reference[plannedPaths.reference.length - 1];
  const relative = (p) => p.map((c, k) => c - end[k]);
  const path = plannedPaths.reference.map(relative);
  const now = relative(centroid(joints));
  const xs = path.map((p) => p[0]).concat([now[0], 0]);
  const ys = path.map((p) => -p[1]).concat([-now[1], 0]);
  const span = 1.3 * Math.max(1, Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys));
  const [cx, cy] = [(Math.max(...xs) + Math.min(...xs)) / 2, (Math.max(...ys) + Math.min(...ys)) / 2];
  svg.setAttribute("viewBox", `${cx - span / 2} ${cy - span / 2} ${span} ${span}`);
  const font = 0.04 * span;
  svg.innerHTML =
    `<line class="stroke-box" x1="${-0.04 * span}" y1="0" x2="${0.04 * span}" y2="0"/>` +
    `<line class="stroke-box" x1="0" y1="${-0.04 * span}" x2="0" y2="${0.04 * span}"/>` +
    `<polyline class="plan-path" points="${path.map((p) => `${p[0]},${-p[1]}`).join(" ")}"/>` +
    `<circle class="reference" cx="${now[0]}" cy="${-now[1]}" r="${0.012 * span}"/>` +
    `<text class="label" x="${cx - 0.47 * span}" y="${cy - 0.42 * span}" font-size="${font}">` +
    `x ${fmt(now[0], 2)}, y ${fmt(now[1], 2)}, z ${fmt(now[2], 2)} mm from the plan's end</text>`;
}

function renderDrawing(drawing) {
  for (const view of VIEWS) renderView(view, drawing);
  renderDetail(drawing);
  $("drawing").dataset.count = String(Number($("drawing").dataset.count || 0) + 1);
}

function plannedPath(series, drawing) {
  // the ball joints (axis base + axis position) and the reference point along the previewed plan, mm, world
  const step = Math.max(1, Math.ceil(series.time.length / MAX_PATH_POINTS));
  const samples = [];
  for (let n = 0; n < series.time.length; n += step) samples.push(n);
  samples.push(series.time.length - 1);
  const joints = drawing.positioners.map((p) => {
    const columns = ["x", "y", "z"].map((axis) => series.position_mm[series.joints.indexOf(`${p.name}_${axis}`)]);
    return samples.map((n) => p.base_mm.map((b, k) => b + columns[k][n]));
  });
  return { joints, reference: samples.map((_, m) => centroid(joints.map((path) => path[m]))) };
}

function renderMerge(merge) {
  if (!merge || !merge.phase) return;
  $("merge").hidden = false;
  $("merge-phase").textContent = merge.phase;
  $("merge-progress").value = merge.progress ?? 0;
  $("merge-message").textContent = merge.message ?? "";
  $("merge-result").textContent =
    merge.active || merge.position_error_mm === undefined
      ? ""
      : `final error ${fmt(merge.position_error_mm, 4)} mm, ${fmt(merge.orientation_error_deg, 5)} deg; ` +
        `peak internal force ${fmt(merge.peak_internal_force_n, 0)} N`;
}

async function poll() {
  const started = performance.now();
  try {
    const response = await fetch("/api/state", { headers: headers() });
    const state = await response.json();
    const now = performance.now();
    updates = updates.filter((t) => now - t < 2000).concat([now]);
    $("live").textContent = `live: ${(updates.length / 2).toFixed(1)} Hz`;
    $("live").dataset.count = String(Number($("live").dataset.count || 0) + 1);
    $("backend").textContent = `backend: ${state.backend}`;
    $("role").textContent = state.token_required ? `role: ${state.role}` : "role: operator (no token set)";
    $("token-box").hidden = !state.token_required;
    renderPositioners(state.positioners);
    lastDrawing = state.drawing;
    renderDrawing(state.drawing);
    if (!targetFilled) {
      document.querySelector("[name=target]").value = state.target;
      targetFilled = true;
    }
    $("target-text").textContent = `(${state.target})`;
    if (state.part) {
      $("part-pose").textContent = state.part.pose;
      $("pose-error").textContent = `${fmt(state.part.error_mm, 4)} mm, ${fmt(state.part.error_deg, 5)} deg`;
    }
    $("internal").textContent = fmt(state.internal_force_n, 0);
    $("peak-internal").textContent = fmt(state.peak_internal_force_n, 0);
    $("alarm").textContent = fmt(state.internal_force_alarm_n, 0);
    const banner = $("stop-banner");
    banner.hidden = !state.stop;
    if (state.stop) banner.textContent = `COORDINATED STOP by ${state.stop.origin}: ${state.stop.reason}`;
    $("stop").hidden = !state.moving;
    renderMerge(state.merge);
  } catch (error) {
    $("live").textContent = `live: lost (${error})`;
  }
  setTimeout(poll, Math.max(0, POLL_MS - (performance.now() - started))); // every POLL_MS from start to start
}

function showErrors(field, text) {
  for (const name of FIELDS) $(`error-${name}`).textContent = "";
  if (field) $(`error-${field}`).textContent = text;
}

async function renderPreview(summary) {
  $("preview-result").hidden = false;
  const phases = summary.phases.map((p) => `${p.name} ${p.duration.toFixed(3)} s`).join(", ");
  $("plan-summary").textContent = `${summary.message} — total ${summary.duration.toFixed(3)} s (${phases})`;
  const labels = ["velocity mm/s", "acceleration mm/s^2", "jerk mm/s^3", "force N"];
  const head = `<tr><th>axis</th><th>travel mm (stroke)</th>${labels.map((l) => `<th>peak ${l} / limit</th>`).join("")}</tr>`;
  const rows = summary.peaks
    .map((row) => {
      const travel = `${fmt(row.stroke_mm[0], 3)} … ${fmt(row.stroke_mm[1], 3)} (${fmt(row.stroke_limits_mm[0], 0)} … ${fmt(row.stroke_limits_mm[1], 0)})`;
      const cells = labels.map((l) => {
        const [peak, limit] = row[l];
        const ratio = Math.abs(peak) / limit;
        return `<td class="${ratio > 1 ? "over" : ""}">${fmt(peak, 3)} / ${fmt(limit, 1)} (${(ratio * 100).toFixed(1)} %)</td>`;
      });
      return `<tr><th>${row.joint}</th><td>${travel}</td>${cells.join("")}</tr>`;
    })
    .join("");
  $("peaks").innerHTML = head + rows;
  const s = summary.series;
  const traces = s.joints.flatMap((joint, k) => [
    { x: s.time, y: s.position_mm[k], name: `${joint} position`, xaxis: "x", yaxis: "y", legendgroup: joint },
    { x: s.time, y: s.velocity_mm_s[k], name: `${joint} velocity`, xaxis: "x2", yaxis: "y2", legendgroup: joint,
      showlegend: false },
  ]);
  const layout = {
    height: 520,
    grid: { rows: 2, columns: 1, pattern: "independent" },
    yaxis: { title: { text: "axis position mm" } },
    yaxis2: { title: { text: "axis velocity mm/s" } },
    xaxis2: { title: { text: "time s from the start" } },
    margin: { t: 20 },
  };
  await Plotly.newPlot("plot", traces, layout, { displaylogo: false });
}

async function onPreview(event) {
  event.preventDefault();
  const fields = Object.fromEntries(new FormData($("plan-form")).entries());
  $("preview").disabled = true;
  $("execute").disabled = true;
  $("preview-result").hidden = true;
  $("plan-summary").textContent = "";
  try {
    const { body } = await post("/api/preview", fields);
    preview = body.success ? body : null;
    $("execute").disabled = !preview;
    plannedPaths = body.success && lastDrawing ? plannedPath(body.series, lastDrawing) : null;
    if (body.success) {
      showErrors(null, "");
      await renderPreview(body);
    } else {
      $("preview-result").hidden = true;
      showErrors(body.field, `${body.error_code}: ${body.message}`);
    }
  } finally {
    $("preview").disabled = false;
  }
}

async function onExecute() {
  if (!preview) return;
  const question = `Execute the merge of ${preview.duration.toFixed(3)} s to the target ${preview.target} (X,Y,Z mm, RX,RY,RZ deg)?`;
  if (!window.confirm(question)) return;
  const { status, body } = await post("/api/execute", { preview_id: preview.preview_id });
  showErrors(status === 200 ? null : "form", status === 200 ? "" : `refused (${status}): ${body.message}`);
}

async function onStop() {
  const { status, body } = await post("/api/stop", {});
  if (status !== 200) showErrors("form", `refused (${status}): ${body.message}`);
}

async function loadHistory() {
  const bags = await (await fetch("/api/history")).json();
  $("bags").innerHTML = bags
    .map((b) => (b.report ? `<li><a href="/history/${b.name}/">${b.name}</a></li>` : `<li>${b.name} (no report)</li>`))
    .join("");
}

$("plan-form").addEventListener("submit", onPreview);
$("execute").addEventListener("click", onExecute);
$("stop").addEventListener("click", onStop);
poll();
loadHistory();
setInterval(loadHistory, 5000);
