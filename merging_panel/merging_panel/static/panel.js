// The operator panel's page: polls /api/state for the live view, sends the plan form to /api/preview, the previewed
// plan to /api/execute (after a confirmation naming its duration and target) and Stop to /api/stop.
"use strict";

const POLL_MS = 100; // live view period, start to start (10 Hz while a round trip takes less)
const FIELDS = ["start", "target", "profile", "duration", "standoff", "docking_axis", "creep_speed", "form"];
let preview = null; // the newest successful preview's summary
let updates = [];
let targetFilled = false;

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
