// The run report's page: the summary table, interactive time plots (canvas; drag to
// zoom, double-click to reset, hover for values) and the 3-D animation of the turn.
// Plain browser JavaScript, no library and no network: the data is the JSON above.
"use strict";

const DATA = JSON.parse(document.getElementById("data").textContent);
const COLOURS = ["#2f6fd6", "#d6452f", "#2f9d55", "#9b4fd6", "#c79100", "#11939a"];

function fmt(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return "-";
  const a = Math.abs(v);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(3) : v.toPrecision(5);
}

function niceTicks(lo, hi, count) {
  const span = hi - lo || Math.abs(hi) || 1;
  const raw = span / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(v);
  return out;
}

function summary() {
  const table = document.getElementById("summary-table");
  for (const [label, value] of DATA.summary) {
    const row = table.insertRow();
    row.insertCell().textContent = label;
    row.insertCell().textContent = value;
  }
}

class Chart {
  constructor(spec, parent) {
    this.spec = spec;
    const box = document.createElement("div");
    box.className = "chart";
    const title = document.createElement("h2");
    title.textContent = `${spec.title} (${spec.yLabel})`;
    this.canvas = document.createElement("canvas");
    this.readout = document.createElement("div");
    this.readout.className = "readout";
    box.append(title, this.canvas, this.readout);
    parent.append(box);
    const ts = spec.series.flatMap((s) => s.t);
    this.full = [Math.min(...ts), Math.max(...ts)];
    this.range = this.full.slice();
    this.drag = null;
    this.hover = null;
    this.canvas.addEventListener("mousedown", (e) => { this.drag = [this.x(e), this.x(e)]; });
    this.canvas.addEventListener("mousemove", (e) => {
      if (this.drag) this.drag[1] = this.x(e);
      this.hover = this.x(e);
      this.draw();
    });
    this.canvas.addEventListener("mouseup", () => {
      if (this.drag && Math.abs(this.drag[1] - this.drag[0]) > 4) {
        const [a, b] = this.drag.map((px) => this.tAt(px)).sort((p, q) => p - q);
        this.range = [a, b];
      }
      this.drag = null;
      this.draw();
    });
    this.canvas.addEventListener("dblclick", () => { this.range = this.full.slice(); this.draw(); });
    this.canvas.addEventListener("mouseleave", () => { this.hover = null; this.draw(); });
  }

  x(e) { return e.clientX - this.canvas.getBoundingClientRect().left; }
  tAt(px) { return this.range[0] + (px - this.m.l) / this.w * (this.range[1] - this.range[0]); }

  draw() {
    const c = this.canvas, dpr = window.devicePixelRatio || 1;
    const width = c.clientWidth, height = c.clientHeight;
    c.width = width * dpr; c.height = height * dpr;
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    this.m = { l: 64, r: 10, t: 8, b: 36 };
    this.w = width - this.m.l - this.m.r;
    const h = height - this.m.t - this.m.b;
    const [t0, t1] = this.range;
    let lo = Infinity, hi = -Infinity;
    for (const s of this.spec.series) {
      s.t.forEach((t, i) => {
        const y = s.y[i];
        if (t >= t0 && t <= t1 && y !== null) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
      });
    }
    if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
    if (hi === lo) { hi += Math.abs(hi) * 0.05 || 1; lo -= Math.abs(lo) * 0.05 || 1; }
    const pad = (hi - lo) * 0.05; lo -= pad; hi += pad;
    const X = (t) => this.m.l + (t - t0) / (t1 - t0 || 1) * this.w;
    const Y = (y) => this.m.t + (1 - (y - lo) / (hi - lo)) * h;
    g.clearRect(0, 0, width, height);
    g.font = "11px system-ui, sans-serif";
    g.strokeStyle = "#e3e6ea"; g.fillStyle = "#5b6574"; g.lineWidth = 1;
    for (const v of niceTicks(lo, hi, 5)) {
      g.beginPath(); g.moveTo(this.m.l, Y(v)); g.lineTo(this.m.l + this.w, Y(v)); g.stroke();
      g.textAlign = "right"; g.fillText(fmt(v), this.m.l - 4, Y(v) + 4);
    }
    for (const v of niceTicks(t0, t1, 6)) {
      g.beginPath(); g.moveTo(X(v), this.m.t); g.lineTo(X(v), this.m.t + h); g.stroke();
      g.textAlign = "center"; g.fillText(fmt(v), X(v), this.m.t + h + 14);
    }
    g.fillText("simulated time, s", this.m.l + this.w / 2, height - 4);
    this.spec.series.forEach((s, k) => {
      g.strokeStyle = COLOURS[k % COLOURS.length]; g.lineWidth = 1.5; g.beginPath();
      let pen = false;
      s.t.forEach((t, i) => {
        if (s.y[i] === null) { pen = false; return; }
        if (pen) g.lineTo(X(t), Y(s.y[i])); else g.moveTo(X(t), Y(s.y[i]));
        pen = true;
      });
      g.stroke();
      g.fillStyle = COLOURS[k % COLOURS.length]; g.textAlign = "left";
      g.fillText(s.name, this.m.l + 8 + 150 * k, this.m.t + 12);
    });
    if (this.drag) {
      g.fillStyle = "rgba(47,111,214,0.15)";
      g.fillRect(Math.min(...this.drag), this.m.t, Math.abs(this.drag[1] - this.drag[0]), h);
    }
    if (this.hover !== null && this.hover >= this.m.l) {
      const t = this.tAt(this.hover);
      g.strokeStyle = "#1d2430"; g.beginPath();
      g.moveTo(this.hover, this.m.t); g.lineTo(this.hover, this.m.t + h); g.stroke();
      const values = this.spec.series.map((s) => {
        let best = 0;
        s.t.forEach((ti, i) => { if (Math.abs(ti - t) < Math.abs(s.t[best] - t)) best = i; });
        return `${s.name} ${fmt(s.y[best])}`;
      });
      this.readout.textContent = `t = ${fmt(t)} s: ${values.join(", ")}`;
    }
  }
}

// -- 3-D -------------------------------------------------------------------------------
function rotate(q, v) {   // q = [x, y, z, w], frame-to-inertial: v in the frame -> in I
  const [x, y, z, w] = q;
  const tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]);
  const tz = 2 * (x * v[1] - y * v[0]);
  return [v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz),
    v[2] + w * tz + (x * ty - y * tx)];
}

function reflectivityColour(r) {
  const lo = [64, 13, 89], hi = [217, 224, 242];
  return `rgb(${lo.map((c, i) => Math.round(c + (hi[i] - c) * r)).join(",")})`;
}

const AXES = {
  spin_axis: ["spin axis z_B", "#33e64d"], sun_line: ["sun line", "#ffd91a"],
  target_axis: ["target axis", "#1accE6"], momentum_hub_film: ["L hub + film", "#f25940"],
  momentum_flywheel: ["L flywheel", "#5980ff"], momentum_total: ["L total", "#ffffff"],
};

class Scene {
  constructor(anim) {
    this.anim = anim;
    this.canvas = document.getElementById("scene");
    this.slider = document.getElementById("time");
    this.clock = document.getElementById("clock");
    this.yaw = 0.7; this.pitch = 0.45; this.index = 0; this.playing = true;
    this.slider.max = String(Math.max(anim.frames.length - 1, 0));
    this.slider.addEventListener("input", () => { this.index = Number(this.slider.value); this.draw(); });
    const play = document.getElementById("play");
    play.addEventListener("click", () => {
      this.playing = !this.playing; play.textContent = this.playing ? "pause" : "play";
    });
    let last = null;
    this.canvas.addEventListener("mousedown", (e) => { last = [e.clientX, e.clientY]; });
    window.addEventListener("mouseup", () => { last = null; });
    window.addEventListener("mousemove", (e) => {
      if (!last) return;
      this.yaw += (e.clientX - last[0]) * 0.01;
      this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + (e.clientY - last[1]) * 0.01));
      last = [e.clientX, e.clientY];
      this.draw();
    });
    const legend = document.getElementById("legend3d");
    for (const [name, colour] of Object.values(AXES)) {
      const item = document.createElement("span");
      item.innerHTML = `<i style="background:${colour}"></i>${name}`;
      legend.append(item);
    }
  }

  project(p) {   // I -> screen: turn by yaw about z_I, tilt by pitch, orthographic
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    const cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const x = cy * p[0] - sy * p[1], y = sy * p[0] + cy * p[1];
    const depth = cp * y - sp * p[2], up = sp * y + cp * p[2];
    const s = this.canvas.height / (4.2 * this.anim.filmRadius);
    return [this.canvas.width / 2 + s * x, this.canvas.height / 2 - s * up, depth];
  }

  draw() {
    const g = this.canvas.getContext("2d");
    g.fillStyle = "#0d1117"; g.fillRect(0, 0, this.canvas.width, this.canvas.height);
    const f = this.anim.frames[this.index];
    if (!f) return;
    const k = this.anim.panels, delta = 2 * Math.PI / k;
    const quads = [];
    for (let i = 0; i < k; i++) {
      const a0 = i * delta + f.phase, a1 = a0 + delta;
      const corners = [[this.anim.hubRadius, a0], [this.anim.filmRadius, a0],
        [this.anim.filmRadius, a1], [this.anim.hubRadius, a1]]
        .map(([r, a]) => this.project(rotate(f.q, [r * Math.cos(a), r * Math.sin(a), 0])));
      quads.push([corners.reduce((d, c) => d + c[2], 0) / 4, corners, f.rho[i]]);
    }
    quads.sort((p, q) => q[0] - p[0]);
    for (const [, corners, rho] of quads) {
      g.fillStyle = reflectivityColour(rho); g.strokeStyle = "rgba(0,0,0,0.35)";
      g.beginPath(); corners.forEach(([x, y], j) => (j ? g.lineTo(x, y) : g.moveTo(x, y)));
      g.closePath(); g.fill(); g.stroke();
    }
    const o = this.project([0, 0, 0]);
    g.lineWidth = 3; g.font = "12px system-ui, sans-serif";
    for (const [name, v] of Object.entries(f.axes)) {
      const [label, colour] = AXES[name];
      const tip = this.project(v);
      g.strokeStyle = colour; g.fillStyle = colour;
      g.beginPath(); g.moveTo(o[0], o[1]); g.lineTo(tip[0], tip[1]); g.stroke();
      g.beginPath(); g.arc(tip[0], tip[1], 4, 0, 2 * Math.PI); g.fill();
      g.fillText(label, tip[0] + 6, tip[1] - 6);
    }
    g.lineWidth = 1;
    this.slider.value = String(this.index);
    this.clock.textContent = `t = ${f.t.toFixed(1)} s`;
  }

  tick() {
    if (this.playing && this.anim.frames.length) {
      this.index = (this.index + 1) % this.anim.frames.length;
      this.draw();
    }
  }
}

summary();
const charts = DATA.charts.map((spec) => new Chart(spec, document.getElementById("charts")));
charts.forEach((c) => c.draw());
const scene = new Scene(DATA.animation);
scene.draw();
window.addEventListener("resize", () => charts.forEach((c) => c.draw()));
setInterval(() => scene.tick(), 50);
window.reportReady = { charts: charts.length, frames: DATA.animation.frames.length };
