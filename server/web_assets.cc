// The web page's static parts: HTML shells that app.js fills from /api, the
// script (vanilla JavaScript, no framework) and the style sheet.
#include "server/web.h"

namespace segfill::server {

std::string WebPage(const std::string& page, const std::string& title) {
  return R"(<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>segfill · )" +
         title + R"(</title><link rel="stylesheet" href="/static/style.css"></head>
<body data-page=")" +
         page + R"(">
<header><a class="brand" href="/">segfill</a>
<nav><a href="/" data-nav="jobs">Jobs</a><a href="/compare" data-nav="compare">Compare</a></nav>
<span id="status"></span></header>
<main id="main"><p class="muted">Loading…</p></main>
<script src="/static/app.js"></script>
</body></html>
)";
}

std::string WebLoginPage(const std::string& message) {
  return R"(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>segfill · log in</title>
<link rel="stylesheet" href="/static/style.css"></head>
<body><header><a class="brand" href="/">segfill</a></header>
<main><h1>Log in</h1>
<form method="post" action="/login" class="login">
<label>Token <input type="password" name="token" autocomplete="current-password" autofocus></label>
<button type="submit">Log in</button></form>
<p class="error">)" +
         message + R"(</p>
<p class="muted">The token is a line of the daemon's tokens file (segfilld serve --tokens).</p>
</main></body></html>
)";
}

const std::string& WebStyle() {
  static const std::string kStyle = R"css(
* { box-sizing: border-box; }
body { margin: 0; font: 14px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color: #1d232a; background: #f6f7f9; }
header { display: flex; align-items: center; gap: 24px; padding: 8px 20px;
  background: #1f3a5f; color: #fff; }
header a { color: #fff; text-decoration: none; }
.brand { font-weight: 700; font-size: 17px; }
nav a { margin-right: 16px; opacity: .85; }
nav a.active { opacity: 1; border-bottom: 2px solid #fff; }
#status { margin-left: auto; font-size: 12px; opacity: .8; }
main { padding: 12px 20px 40px; max-width: 1500px; }
h1 { font-size: 20px; margin: 6px 0 10px; }
h2 { font-size: 16px; margin: 22px 0 8px; border-bottom: 1px solid #d5dae1; padding-bottom: 3px; }
h3 { font-size: 14px; margin: 14px 0 6px; }
a { color: #1c5fa8; }
.muted { color: #6b7480; }
.error { color: #b3261e; }
.warning { color: #8a5300; }
form.filters, .toolbar { display: flex; flex-wrap: wrap; align-items: end; gap: 10px;
  margin: 4px 0 10px; }
form.filters label, .toolbar label { display: flex; flex-direction: column; font-size: 12px;
  color: #4a525c; }
input, select, button { font: inherit; padding: 4px 6px; border: 1px solid #b8c0ca;
  border-radius: 4px; background: #fff; }
button { cursor: pointer; background: #1f3a5f; color: #fff; border-color: #1f3a5f; }
button:disabled { opacity: .5; cursor: default; }
button.plain { background: #fff; color: #1d232a; border-color: #b8c0ca; }
table { border-collapse: collapse; background: #fff; border: 1px solid #d5dae1; }
th, td { padding: 4px 8px; border-bottom: 1px solid #e6e9ed; text-align: left;
  white-space: nowrap; vertical-align: middle; }
th { background: #eef1f5; font-weight: 600; position: sticky; top: 0; }
th.sortable { cursor: pointer; user-select: none; }
th.sortable:hover { background: #e1e6ed; }
th .arrow { color: #1c5fa8; font-size: 11px; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
tr:hover td { background: #f7f9fc; }
table.kv td:first-child { color: #4a525c; }
.state { display: inline-block; padding: 0 7px; border-radius: 9px; font-size: 12px;
  background: #e6e9ed; }
.state.completed { background: #d5efdc; color: #14562b; }
.state.running { background: #d9e8fb; color: #134a8e; }
.state.queued { background: #f3ecd2; color: #6a5210; }
.state.failed { background: #f8d8d5; color: #8c1d18; }
.state.cancelled { background: #e6e9ed; color: #4a525c; }
.bar { display: inline-block; width: 90px; height: 9px; background: #e6e9ed;
  border-radius: 5px; overflow: hidden; vertical-align: middle; margin-right: 6px; }
.bar > span { display: block; height: 100%; background: #2f7ed8; }
.label { display: inline-block; font-size: 12px; background: #eef1f5; border: 1px solid #d5dae1;
  border-radius: 3px; padding: 0 4px; margin-right: 3px; }
.low { color: #a4570a; font-weight: 600; }
.pager { display: flex; gap: 10px; align-items: center; margin: 10px 0; }
.grid { display: grid; grid-template-columns: repeat(auto-fit, minmax(330px, 1fr)); gap: 14px 24px;
  align-items: start; }
.figure { background: #fff; border: 1px solid #d5dae1; padding: 8px; overflow-x: auto; }
.figure svg { max-width: 100%; height: auto; }
.figures { display: grid; grid-template-columns: repeat(auto-fit, minmax(560px, 1fr)); gap: 14px; }
.figures .figure.wide { grid-column: 1 / -1; text-align: center; }
.figures .figure.wide svg { max-width: 1200px; }
pre { background: #fff; border: 1px solid #d5dae1; padding: 8px; max-height: 420px; overflow: auto;
  font-size: 12px; }
.scroll { overflow-x: auto; max-width: 100%; }
form.login { display: flex; gap: 10px; align-items: end; }
.row { display: flex; flex-wrap: wrap; gap: 16px 24px; align-items: flex-start; }
.row .figure { flex: 1 1 520px; max-width: 760px; }
)css";
  return kStyle;
}

const std::string& WebScript() {
  static const std::string kScript = R"js("use strict";
// segfill's web page: fills the shells from /api (docs/api.md), polls while
// jobs run. No framework.
const $ = (sel, root = document) => root.querySelector(sel);
const main = $("#main");

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") e.className = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

async function api(path) {
  const r = await fetch(path, {credentials: "same-origin"});
  if (r.status === 401) { location.href = "/login"; throw new Error("log in"); }
  const body = await r.json();
  if (!r.ok) throw new Error(body.error || r.statusText);
  return body;
}

function num(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toLocaleString("en-US", {maximumFractionDigits: 6});
}
function fixed(v, d = 2) { return v === null || v === undefined ? "–" : v.toFixed(d); }
function duration(s) {
  if (s === null || s === undefined || s < 0) return "–";
  if (s < 60) return s.toFixed(s < 10 ? 1 : 0) + " s";
  if (s < 3600) return (s / 60).toFixed(1) + " min";
  return (s / 3600).toFixed(1) + " h";
}
function bytes(n) {
  if (n < 1024) return n + " B";
  if (n < 1 << 20) return (n / 1024).toFixed(1) + " KiB";
  return (n / (1 << 20)).toFixed(1) + " MiB";
}
function msTime(ms) { return ms ? new Date(ms).toISOString().replace("T", " ").slice(0, 19) : "–"; }
function stateBadge(s) { return el("span", {class: "state " + s}, s); }
function progressBar(fraction, state) {
  const pct = state === "completed" ? 100 : Math.round(1000 * (fraction || 0)) / 10;
  return [el("span", {class: "bar"}, el("span", {style: `width:${pct}%`})), pct.toFixed(pct < 100 ? 1 : 0) + " %"];
}
function labelChips(labels) {
  return Object.entries(labels || {}).map(([k, v]) => el("span", {class: "label"}, v === "" ? k : `${k}=${v}`));
}
function status(text) { $("#status").textContent = text; }
function kvTable(rows, id) {
  return el("table", {class: "kv", id}, rows.filter(r => r).map(([k, v]) => el("tr", {}, el("td", {}, k), el("td", {}, v))));
}
const FINAL = new Set(["completed", "failed", "cancelled"]);

// ---- Jobs ------------------------------------------------------------------
const COLUMNS = [
  ["id", "ID", true], ["name", "Name"], ["state", "State"], ["progress", "Progress"],
  ["material", "Material"], ["particles", "Particles", true], ["accuracy", "Accuracy"],
  ["owner", "Owner"], ["labels", "Labels"], ["estimate", "Estimate", true],
  ["actual", "Actual", true], ["submitted", "Submitted"]];

async function jobsPage() {
  const params = new URLSearchParams(location.search);
  const q = {
    state: params.get("state") || "", owner: params.get("owner") || "",
    material: params.get("material") || "", label: params.get("label") || "",
    sort: params.get("sort") || "id", order: params.get("order") || "desc",
    page: Number(params.get("page") || 0), page_size: Number(params.get("page_size") || 50)};
  const selected = new Set();
  let facets = {states: [], owners: [], materials: []};
  try { facets = await api("/api/facets"); } catch (e) { status(e.message); }

  const select = (name, label, values) => el("label", {}, label,
    el("select", {name, id: "f-" + name}, el("option", {value: ""}, "any"),
      values.map(v => el("option", {value: v, selected: v === q[name]}, v))));
  const form = el("form", {class: "filters", id: "filters"},
    select("state", "State", facets.states), select("owner", "Owner", facets.owners),
    select("material", "Material", facets.materials),
    el("label", {}, "Label (key=value)", el("input", {name: "label", id: "f-label", value: q.label, placeholder: "e.g. study=fill", size: 18})),
    el("label", {}, "Per page", el("select", {name: "page_size", id: "f-page_size"},
      [25, 50, 100, 250].map(n => el("option", {value: n, selected: n === q.page_size}, n)))),
    el("button", {type: "submit", id: "f-apply"}, "Filter"),
    el("button", {type: "button", class: "plain", onclick: () => { for (const k of ["state", "owner", "material", "label"]) q[k] = ""; q.page = 0; rebuild(); }}, "Clear"),
    el("button", {type: "button", id: "compare-selected", disabled: true,
      onclick: () => { location.href = "/compare?jobs=" + [...selected].join(","); }}, "Compare selected"));
  form.addEventListener("submit", ev => {
    ev.preventDefault();
    const data = new FormData(form);
    for (const k of ["state", "owner", "material", "label"]) q[k] = (data.get(k) || "").trim();
    q.page_size = Number(data.get("page_size"));
    q.page = 0;
    rebuild();
  });
  const table = el("table", {id: "jobs"});
  const pager = el("div", {class: "pager", id: "pager"});
  main.replaceChildren(el("h1", {}, "Jobs"), form, el("div", {class: "scroll"}, table), pager);

  function rebuild() {
    const sp = new URLSearchParams();
    for (const [k, v] of Object.entries(q)) if (v !== "" && !(k === "page" && v === 0)) sp.set(k, v);
    history.replaceState(null, "", "/?" + sp.toString());
    load();
  }
  function header() {
    return el("tr", {}, el("th", {}, ""), COLUMNS.map(([key, title, isNum]) => el("th", {
      class: "sortable" + (isNum ? " num" : ""), "data-sort": key,
      onclick: () => { q.order = q.sort === key && q.order === "desc" ? "asc" : "desc"; q.sort = key; q.page = 0; rebuild(); }},
      title, q.sort === key ? el("span", {class: "arrow"}, q.order === "asc" ? " ▲" : " ▼") : "")));
  }
  function row(j) {
    const box = el("input", {type: "checkbox", checked: selected.has(j.id), "aria-label": "select job " + j.id,
      onchange: ev => { ev.target.checked ? selected.add(j.id) : selected.delete(j.id); $("#compare-selected").disabled = selected.size < 1; }});
    return el("tr", {"data-id": j.id, "data-state": j.state},
      el("td", {}, box),
      el("td", {class: "num"}, el("a", {href: "/job/" + j.id}, j.id)),
      el("td", {}, el("a", {href: "/job/" + j.id}, j.name)),
      el("td", {}, stateBadge(j.state)),
      el("td", {class: "progress", "data-fraction": j.fraction}, progressBar(j.fraction, j.state)),
      el("td", {}, j.material || "–"),
      el("td", {class: "num"}, j.particles === null ? "–" : j.particles.toLocaleString("en-US")),
      el("td", {}, j.accuracy || "–"),
      el("td", {}, j.owner),
      el("td", {class: "labels"}, labelChips(j.labels)),
      el("td", {class: "num"}, duration(j.estimate_wall_seconds)),
      el("td", {class: "num"}, duration(j.actual_wall_seconds)),
      el("td", {}, j.submitted_at.replace("T", " ").slice(0, 19)));
  }
  let timer = null, shownText = "";
  async function load() {
    clearTimeout(timer);
    const sp = new URLSearchParams();
    for (const [k, v] of Object.entries(q)) if (v !== "") sp.set(k, v);
    let data;
    try { data = await api("/api/jobs?" + sp.toString()); } catch (e) { status(e.message); timer = setTimeout(load, 5000); return; }
    const text = JSON.stringify(data);
    if (text !== shownText) table.replaceChildren(el("thead", {}, header()), el("tbody", {}, data.jobs.map(row)));
    shownText = text;
    if (!data.jobs.length) table.append(el("tbody", {}, el("tr", {}, el("td", {colspan: COLUMNS.length + 1, class: "muted"}, "No jobs match."))));
    const pages = Math.max(1, Math.ceil(data.total / data.page_size));
    pager.replaceChildren(
      el("button", {class: "plain", disabled: q.page <= 0, onclick: () => { q.page--; rebuild(); }}, "‹ Previous"),
      el("span", {id: "page-info"}, `Page ${q.page + 1} of ${pages} · ${data.total.toLocaleString("en-US")} jobs`),
      el("button", {class: "plain", disabled: q.page + 1 >= pages, onclick: () => { q.page++; rebuild(); }}, "Next ›"));
    const live = data.jobs.some(j => !FINAL.has(j.state));
    status("updated " + new Date().toLocaleTimeString() + (live ? " · live" : ""));
    timer = setTimeout(load, live ? 1000 : 5000);
  }
  load();
}

// ---- A job -----------------------------------------------------------------
async function jobPage() {
  const id = Number(location.pathname.split("/").pop());
  let shown = null;
  async function load() {
    let d;
    try { d = await api("/api/jobs/" + id); } catch (e) { main.replaceChildren(el("p", {class: "error"}, e.message)); return; }
    const j = d.job;
    const key = j.state + (d.result ? "r" : "");
    if (shown === key && !FINAL.has(j.state)) { updateProgress(j); }
    else { render(d); shown = key; }
    if (!FINAL.has(j.state)) setTimeout(load, 1000);
    status("updated " + new Date().toLocaleTimeString());
  }
  function updateProgress(j) {
    const p = $("#progress");
    if (p) { p.dataset.fraction = j.progress.fraction; p.replaceChildren(...progressBar(j.progress.fraction, j.state), " · " + j.progress.phase + ", t = " + fixed(j.progress.simulated_time, 3) + " s"); }
  }
  function render(d) {
    const j = d.job, r = d.result, est = d.estimate;
    const parts = [el("h1", {}, `Job ${j.id} · ${j.name} `, stateBadge(j.state))];
    parts.push(el("div", {class: "grid"},
      el("div", {}, el("h2", {}, "Job"), kvTable([
        ["state", stateBadge(j.state)],
        ["progress", el("span", {id: "progress", "data-fraction": j.progress.fraction}, progressBar(j.progress.fraction, j.state), FINAL.has(j.state) || !j.progress.phase ? "" : " · " + j.progress.phase)],
        ["owner", j.owner], ["labels", el("span", {}, labelChips(j.labels))],
        j.note ? ["note", j.note] : null,
        j.result_job_id ? ["answered by", el("a", {href: "/job/" + j.result_job_id}, "job " + j.result_job_id + " (cache)")] : null,
        ["submitted", msTime(j.submitted_at_ms)], ["started", msTime(j.started_at_ms)], ["finished", msTime(j.finished_at_ms)],
        ["engine", j.engine_version], j.provenance && j.provenance.host ? ["ran on", j.provenance.host] : null,
        j.client && j.client.version ? ["client", j.client.version + (j.client.host ? " on " + j.client.host : "")] : null,
        j.state === "failed" && j.error ? ["error", el("span", {class: "error"}, j.error.code + ": " + j.error.message)] : null], "job-info")),
      el("div", {}, el("h2", {}, "Estimate against actual"), est ? kvTable([
        ["accuracy preset", est.accuracy], ["particles", num(est.particles)], ["steps", num(est.steps)],
        ["time step", num(est.time_step) + " s"],
        ["wall time, estimated", duration(est.wall_seconds)],
        ["wall time, actual", duration(r && r.estimate ? r.estimate.actual_wall_seconds : (est.actual_wall_seconds || null))]], "estimate")
        : el("p", {class: "muted"}, "No estimate stored.")),
      r ? el("div", {}, el("h2", {}, "Run statistics"), kvTable([
        ["particles", r.summary.particles.toLocaleString("en-US")], ["steps", r.summary.steps.toLocaleString("en-US")],
        ["time step", num(r.summary.time_step) + " s"], ["simulated time", fixed(r.summary.simulated_time, 3) + " s"],
        ["wall time", duration(r.summary.wall_time)], ["particle-steps/s", num(r.summary.particle_steps_per_second)],
        ["threads", r.summary.threads], ["end", r.summary.end_reason],
        ["max overlap / d", num(r.summary.max_overlap_ratio)], ["bed SHA-256", el("code", {}, r.bed_sha256.slice(0, 16) + "…")]], "summary")) : null,
      r && r.summary.energy ? el("div", {}, el("h2", {}, "Energy balance (J)"), kvTable(
        Object.entries(r.summary.energy).map(([k, v]) => [k.replace(/_/g, " "), typeof v === "number" ? num(v, 4) : String(v)]), "energy")) : null));
    // what the run did that costs accuracy, or did not do (ended on max_time)
    if (r && r.summary.warnings && r.summary.warnings.length)
      parts.push(el("div", {id: "warnings"}, el("h2", {}, "Warnings"),
        el("ul", {}, r.summary.warnings.map(w => el("li", {class: "warning"}, w)))));
    if (r) {
      const seg = r.segregation;
      parts.push(el("h2", {}, "Segregation index per size class"),
        el("p", {class: "muted"}, `${seg.x_sections} × ${seg.z_sections} sections; classes with fewer than ${seg.min_class_count} particles are flagged low count.`),
        el("table", {id: "iseg"}, el("thead", {}, el("tr", {}, ["class", "d (mm)", "count", "", "I_seg (%)"].map((h, k) => el("th", {class: k === 0 || k >= 2 ? "num" : ""}, h)))),
          el("tbody", {}, seg.classes.map(c => el("tr", {"data-key": c.key},
            el("td", {class: "num"}, c.class), el("td", {}, fixed(c.d_low * 1000, 2) + " – " + fixed(c.d_high * 1000, 2)),
            el("td", {class: "num"}, c.count), el("td", {class: "low"}, c.low_count ? "low count" : ""),
            el("td", {class: "num iseg"}, c.segregation_index === null ? "–" : fixed(c.segregation_index, 2)))))));
      parts.push(el("h2", {}, "Percolation indices a_ij"),
        seg.percolation.length ? el("table", {id: "aij"}, el("thead", {}, el("tr", {}, ["pair", "positions", "a", "points", "", "note"].map((h, k) => el("th", {class: k === 2 || k === 3 ? "num" : ""}, h)))),
          el("tbody", {}, seg.percolation.map(p => el("tr", {"data-key": p.key},
            el("td", {}, `${p.i} – ${p.j}`), el("td", {}, `${p.first} – ${p.last}`),
            el("td", {class: "num"}, p.a === null ? "–" : num(p.a, 4)), el("td", {class: "num"}, p.points),
            el("td", {class: "low"}, p.low_count ? "low count" : ""), el("td", {class: "muted"}, p.reason || "")))))
        : el("p", {class: "muted"}, "No a_ij (fewer than two classes)."));
      parts.push(el("h2", {}, "Figures"), el("div", {class: "figures", id: "figures"}, d.figures.map(f => {
        const box = el("div", {class: "figure", "data-file": f.file, title: f.title});
        box.innerHTML = f.svg;  // from the server's figure code (segfill report's), titled
        const svg = box.querySelector("svg");
        if (svg && Number(svg.getAttribute("width")) > 760) box.classList.add("wide");
        return box;
      })));
    }
    // the bed, summary, scene, VTK and traces first; snapshots, figures and logs (maybe thousands) folded
    const primary = ["bed", "summary", "scene", "vtk", "geometry", "collection", "trace"];
    const isPrimary = a => primary.includes(a.kind) && !a.path.startsWith("snapshots/");
    const fileTable = (list, id) => el("table", id ? {id} : {},
      el("thead", {}, el("tr", {}, ["kind", "file", "size", "SHA-256"].map((h, k) => el("th", {class: k === 2 ? "num" : ""}, h)))),
      el("tbody", {}, list.map(a => el("tr", {"data-kind": a.kind},
        el("td", {}, a.kind), el("td", {}, el("a", {href: `/download/${j.id}/${a.path}`, download: a.path.split("/").pop()}, a.path)),
        el("td", {class: "num"}, bytes(a.size_bytes)), el("td", {}, el("code", {}, a.sha256.slice(0, 16) + "…"))))));
    const others = d.artifacts.filter(a => !isPrimary(a));
    parts.push(el("h2", {}, "Downloads"), d.artifacts.length ? fileTable(d.artifacts.filter(isPrimary), "downloads")
      : el("p", {class: "muted"}, "No files yet."));
    if (others.length) {
      parts.push(el("details", {id: "more-downloads"},
        el("summary", {}, `${others.length} more files: snapshots, figures, logs`), fileTable(others)));
    }
    parts.push(el("h2", {}, "Resolved scene"), el("details", {}, el("summary", {}, "scene JSON"), el("pre", {id: "scene"}, JSON.stringify(d.scene, null, 2))));
    main.replaceChildren(...parts);
  }
  load();
}

// ---- Compare ---------------------------------------------------------------
async function comparePage() {
  const params = new URLSearchParams(location.search);
  const form = el("form", {class: "toolbar", id: "compare-form"},
    el("label", {}, "Jobs (ids, comma separated)", el("input", {name: "jobs", id: "c-jobs", value: params.get("jobs") || "", size: 24, placeholder: "e.g. 3,4,7"})),
    el("label", {}, "or a label (key=value)", el("input", {name: "label", id: "c-label", value: params.get("label") || "", size: 20, placeholder: "e.g. study=seeds"})),
    el("button", {type: "submit"}, "Compare"));
  form.addEventListener("submit", ev => {
    ev.preventDefault();
    const sp = new URLSearchParams();
    const data = new FormData(form);
    for (const k of ["jobs", "label"]) { const v = (data.get(k) || "").trim(); if (v) sp.set(k, v); }
    location.search = sp.toString();
  });
  const body = el("div", {id: "compare"});
  main.replaceChildren(el("h1", {}, "Compare"), form, body);
  if (!params.get("jobs") && !params.get("label")) { body.append(el("p", {class: "muted"}, "Pick jobs on the Jobs page, or give their ids or a label.")); return; }
  let d;
  try { d = await api("/api/compare?" + params.toString()); } catch (e) { body.append(el("p", {class: "error"}, e.message)); return; }
  if (!d.jobs.length) { body.append(el("p", {class: "muted"}, "No completed jobs to compare.")); return; }
  const cell = v => v && v.value !== null ? el("td", {class: "num" + (v.low_count ? " low" : "")}, fixed(v.value, 2) + (v.low_count ? " *" : "")) : el("td", {class: "num"}, "–");
  const seeds = d.groups.some(g => g.job_ids.length > 1);
  const figure = file => d.figures.filter(f => f.file === file).map(f => {
    const box = el("div", {class: "figure", "data-file": f.file, title: f.title});
    box.innerHTML = f.svg;  // from the server's figure code (segfill report's), titled
    return box;
  });
  // one block per quantity: the jobs side by side, the means over seeds, the figure
  function block(title, keys, suffix, file) {
    if (!keys.length) return null;
    const perJob = el("table", {id: "compare-jobs" + suffix},
      el("thead", {}, el("tr", {}, el("th", {}, "index"), d.jobs.map(j => el("th", {class: "num", "data-id": j.id}, el("a", {href: "/job/" + j.id}, "job " + j.id), el("br"), el("span", {class: "muted"}, j.name))))),
      el("tbody", {}, keys.map(k => el("tr", {"data-key": k}, el("td", {}, k), d.jobs.map(j => cell(j.values[k]))))));
    const groups = seeds ? el("table", {id: "compare-groups" + suffix},
      el("thead", {}, el("tr", {}, el("th", {}, "index"), d.groups.map(g => el("th", {class: "num"}, "mean ± sd, n = " + g.job_ids.length, el("br"), el("span", {class: "muted"}, "jobs " + g.job_ids.join(", ")))))),
      el("tbody", {}, keys.map(k => el("tr", {}, el("td", {}, k), d.groups.map(g => {
        const s = g.stats[k];
        if (!s || !s.n) return el("td", {class: "num"}, "–");
        return el("td", {class: "num" + (s.low_count ? " low" : "")}, fixed(s.mean, 2) + (s.n > 1 ? " ± " + fixed(s.sd, 2) : "") + (s.n < g.job_ids.length ? ` (n=${s.n})` : "") + (s.low_count ? " *" : ""));
      }))))) : null;
    return [el("h2", {}, title), el("div", {class: "row"}, el("div", {class: "scroll"}, perJob), groups ? el("div", {class: "scroll"}, groups) : null, figure(file))];
  }
  body.append(
    el("p", {class: "muted"}, `${d.jobs.length} jobs` + (seeds ? `; seeds of one setting (the same scene but its seed) are averaged: ${d.groups.length} setting(s)` : "") + ". * a value from a low-count class."),
    ...(block("Segregation index I_seg (%)", d.keys.filter(k => k.startsWith("I_seg")), "", "fig5_segregation_index.svg") || []),
    ...(block("Percolation indices a_ij", d.keys.filter(k => !k.startsWith("I_seg")), "-a", "fig8_percolation.svg") || []));
  if (d.skipped.length) body.append(el("p", {class: "muted"}, "Not completed, left out: jobs " + d.skipped.join(", ")));
}

const page = document.body.dataset.page;
for (const a of document.querySelectorAll("nav a")) if (a.dataset.nav === page) a.classList.add("active");
({jobs: jobsPage, job: jobPage, compare: comparePage})[page]();
)js";
  return kScript;
}

}  // namespace segfill::server
