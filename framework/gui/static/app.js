// Kickoff's GUI page: draws what the server sends over the WebSocket (live) or what the replay
// API returns (replays). Units from the server are SI (m, rad, s); the field frame is
// SSL-Vision's (origin at the centre spot, x to the right, y up on screen). See docs/gui.md.
"use strict";

const COLORS = { blue: "#2f6fdf", yellow: "#f2d21b", ball: "#ff8c1a", field: "#2e7d32",
                 line: "#f5f5f5", goal: "#dddddd" };
const TRAIL_POINTS = 90;        // 3 s of trail at 30 frames a second
const VELOCITY_HORIZON_S = 0.5; // a velocity arrow shows where the object is in 0.5 s
const MANUAL_PERIOD_MS = 100;   // the manual command is refreshed 10 times a second

const state = {
  hello: null, field: null, frame: null, frames: 0, live: null, mode: "live",
  trails: new Map(), replay: null, manualOn: false, selected: new Set(), keys: new Set(),
  dribble: false, ws: null,
};

// What was drawn, for tests and for curious students: field and canvas (CSS pixel) positions
// computed by the same transform that draws them.
window.kickoff = { state, drawn: { robots: [], ball: null }, toPx: null, frames: 0 };

const $ = (id) => document.getElementById(id);
const canvas = $("field");
const ctx = canvas.getContext("2d");

// --- the WebSocket ---------------------------------------------------------------------------

function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  state.ws = ws;
  ws.onopen = () => setTag("connection", "online", "good");
  ws.onclose = () => {
    setTag("connection", "offline", "bad");
    state.ws = null;
    setTimeout(connect, 1000);
  };
  ws.onmessage = (event) => {
    const message = JSON.parse(event.data);
    const handler = HANDLERS[message.type];
    if (handler) handler(message);
  };
}

function send(message) {
  if (state.ws && state.ws.readyState === WebSocket.OPEN) state.ws.send(JSON.stringify(message));
}

const HANDLERS = {
  hello(message) {
    state.hello = message;
    $("mode").textContent = message.mode === "live" ? `live: ${message.source}` : "replay viewer";
    $("open-label").hidden = !message.upload;
    $("manual-unavailable").hidden = message.control;
    $("manual-panel").hidden = !message.control;
    if (message.source === "sim") {
      $("panel-log").querySelector("summary").firstChild.textContent = "Referee events ";
    }
    if (message.mode === "replay" && message.replays.length && !state.replay) {
      openReplay(message.replays[message.replays.length - 1].id);
    }
  },
  field(message) {
    state.liveField = message;
    if (state.mode === "live") setField(message);
  },
  frame(message) {
    state.live = message;
    if (state.mode === "live") showFrame(message);
  },
  log(message) {
    state.liveLog = message;
    if (state.mode === "live") showLog(message.lines);
  },
  error(message) { $("errors").textContent = message.text; },
};

function setTag(id, text, kind) {
  const element = $(id);
  element.textContent = text;
  element.className = `tag ${kind || ""}`;
}

// --- field geometry and the transform -------------------------------------------------------

function setField(field) {
  state.field = field;
  buildManualRobots(field.robots_per_team);
}

function transform() {
  const field = state.field;
  const rect = canvas.getBoundingClientRect();
  const halfX = field.length / 2 + field.boundary;
  const halfY = field.width / 2 + field.boundary;
  const scale = Math.min(rect.width / (2 * halfX), rect.height / (2 * halfY));
  const cx = rect.width / 2, cy = rect.height / 2;
  return { scale, cx, cy, toPx: (x, y) => [cx + x * scale, cy - y * scale] };
}

function resize() {
  const rect = canvas.getBoundingClientRect();
  const ratio = window.devicePixelRatio || 1;
  const width = Math.round(rect.width * ratio), height = Math.round(rect.height * ratio);
  if (canvas.width !== width || canvas.height !== height) {
    canvas.width = width;
    canvas.height = height;
  }
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
}

// --- drawing -----------------------------------------------------------------------------------

function drawField(t) {
  const f = state.field;
  const rect = canvas.getBoundingClientRect();
  ctx.fillStyle = "#1b5e20";
  ctx.fillRect(0, 0, rect.width, rect.height);
  const [x0, y0] = t.toPx(-f.length / 2 - f.boundary, f.width / 2 + f.boundary);
  ctx.fillStyle = COLORS.field;
  ctx.fillRect(x0, y0, (f.length + 2 * f.boundary) * t.scale, (f.width + 2 * f.boundary) * t.scale);
  ctx.strokeStyle = COLORS.line;
  ctx.lineWidth = Math.max(1, 0.01 * t.scale);
  const [lx, ly] = t.toPx(-f.length / 2, f.width / 2);
  ctx.strokeRect(lx, ly, f.length * t.scale, f.width * t.scale);
  line(t, 0, -f.width / 2, 0, f.width / 2);
  ctx.beginPath();
  const [cx, cy] = t.toPx(0, 0);
  ctx.arc(cx, cy, f.center_radius * t.scale, 0, 2 * Math.PI);
  ctx.stroke();
  for (const side of [-1, 1]) {
    const gx = side * f.length / 2;
    // Goal: posts and back wall.
    ctx.strokeStyle = COLORS.goal;
    ctx.lineWidth = Math.max(2, 0.02 * t.scale);
    polyline(t, [[gx, f.goal_width / 2], [gx + side * f.goal_depth, f.goal_width / 2],
                 [gx + side * f.goal_depth, -f.goal_width / 2], [gx, -f.goal_width / 2]]);
    ctx.strokeStyle = COLORS.line;
    ctx.lineWidth = Math.max(1, 0.01 * t.scale);
    if (f.defense_depth > 0) {
      const d = f.defense_depth, w = f.defense_width / 2;
      polyline(t, [[gx, w], [gx - side * d, w], [gx - side * d, -w], [gx, -w]]);
    } else {
      // 2010: two quarter circles around the posts' ends of the stretch, joined by a line.
      const r = f.defense_radius, s = f.defense_stretch / 2;
      const [ax, ay] = t.toPx(gx, s);
      const [bx, by] = t.toPx(gx, -s);
      ctx.beginPath();
      if (side > 0) {
        ctx.arc(ax, ay, r * t.scale, 1.5 * Math.PI, Math.PI, true);
        ctx.lineTo(bx - r * t.scale, by);
        ctx.arc(bx, by, r * t.scale, Math.PI, 0.5 * Math.PI, true);
      } else {
        ctx.arc(ax, ay, r * t.scale, 1.5 * Math.PI, 2 * Math.PI, false);
        ctx.lineTo(bx + r * t.scale, by);
        ctx.arc(bx, by, r * t.scale, 0, 0.5 * Math.PI, false);
      }
      ctx.stroke();
    }
  }
}

function line(t, x1, y1, x2, y2) { polyline(t, [[x1, y1], [x2, y2]]); }

function polyline(t, points) {
  ctx.beginPath();
  points.forEach(([x, y], i) => {
    const [px, py] = t.toPx(x, y);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.stroke();
}

function drawRobot(t, robot, options) {
  const [team, number, x, y, heading, vx, vy] = robot;
  const f = state.field;
  const radius = f.robot_radius, front = f.robot_front;
  const cut = Math.acos(Math.min(1, front / radius)); // half-angle of the flat front
  ctx.beginPath();
  for (let i = 0; i <= 24; i++) {
    const angle = heading + cut + (2 * Math.PI - 2 * cut) * i / 24;
    const [px, py] = t.toPx(x + radius * Math.cos(angle), y + radius * Math.sin(angle));
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  }
  ctx.closePath();
  ctx.fillStyle = COLORS[team];
  ctx.fill();
  const manual = state.frame && state.frame.manual.some(([tm, n]) => tm === team && n === number);
  ctx.strokeStyle = manual ? "#ff1744" : "#111";
  ctx.lineWidth = manual ? 3 : 1;
  ctx.stroke();
  const [px, py] = t.toPx(x, y);
  if (options.numbers) {
    ctx.fillStyle = team === "yellow" ? "#111" : "#fff";
    ctx.font = `bold ${Math.max(10, Math.round(radius * t.scale))}px system-ui, sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(String(number), px, py);
  }
  if (options.velocity && (vx || vy)) arrow(t, x, y, vx, vy, "#ffffff");
  return { team, number, x, y, heading, px, py };
}

function arrow(t, x, y, vx, vy, color) {
  const [x1, y1] = t.toPx(x, y);
  const [x2, y2] = t.toPx(x + vx * VELOCITY_HORIZON_S, y + vy * VELOCITY_HORIZON_S);
  ctx.strokeStyle = color;
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.moveTo(x1, y1);
  ctx.lineTo(x2, y2);
  const angle = Math.atan2(y2 - y1, x2 - x1);
  ctx.lineTo(x2 - 6 * Math.cos(angle - 0.4), y2 - 6 * Math.sin(angle - 0.4));
  ctx.moveTo(x2, y2);
  ctx.lineTo(x2 - 6 * Math.cos(angle + 0.4), y2 - 6 * Math.sin(angle + 0.4));
  ctx.stroke();
}

function drawBall(t, ball, options) {
  const [x, y, vx, vy] = ball;
  const [px, py] = t.toPx(x, y);
  ctx.beginPath();
  ctx.arc(px, py, Math.max(3, state.field.ball_radius * t.scale), 0, 2 * Math.PI);
  ctx.fillStyle = COLORS.ball;
  ctx.fill();
  if (options.velocity && (vx || vy)) arrow(t, x, y, vx, vy, COLORS.ball);
  return { x, y, px, py };
}

function drawTrails(t) {
  ctx.lineWidth = 1;
  for (const [key, points] of state.trails) {
    ctx.strokeStyle = key === "ball" ? "rgba(255,140,26,0.6)"
      : key.startsWith("blue") ? "rgba(110,168,255,0.6)" : "rgba(242,210,27,0.6)";
    polyline(t, points);
  }
}

function rememberTrails(frame) {
  const seen = new Set();
  const add = (key, x, y) => {
    seen.add(key);
    const points = state.trails.get(key) || [];
    points.push([x, y]);
    if (points.length > TRAIL_POINTS) points.shift();
    state.trails.set(key, points);
  };
  for (const r of frame.robots) add(`${r[0]}-${r[1]}`, r[2], r[3]);
  if (frame.ball) add("ball", frame.ball[0], frame.ball[1]);
  for (const key of [...state.trails.keys()]) if (!seen.has(key)) state.trails.delete(key);
}

// A debug drawing is [team, number, shape, ...]: ["line", x1, y1, x2, y2], ["circle", x, y, r],
// ["point", x, y], ["text", x, y, words] (metres; docs/gui.md).
function drawDrawings(t, drawings) {
  for (const [team, , shape, ...args] of drawings) {
    ctx.strokeStyle = ctx.fillStyle = team === "blue" ? "#90caf9" : "#fff59d";
    ctx.lineWidth = 1.5;
    if (shape === "line") line(t, ...args);
    else if (shape === "circle") {
      const [px, py] = t.toPx(args[0], args[1]);
      ctx.beginPath();
      ctx.arc(px, py, args[2] * t.scale, 0, 2 * Math.PI);
      ctx.stroke();
    } else if (shape === "point") {
      const [px, py] = t.toPx(args[0], args[1]);
      ctx.fillRect(px - 2, py - 2, 4, 4);
    } else if (shape === "text") {
      const [px, py] = t.toPx(args[0], args[1]);
      ctx.font = "12px system-ui, sans-serif";
      ctx.textAlign = "left";
      ctx.fillText(String(args[2]), px, py);
    }
  }
}

function render() {
  requestAnimationFrame(render);
  if (state.mode === "replay") advanceReplay();
  if (!state.field) return;
  resize();
  const t = transform();
  window.kickoff.toPx = t.toPx;
  drawField(t);
  const frame = state.frame;
  if (!frame) return;
  const options = { velocity: $("opt-velocity").checked, numbers: $("opt-numbers").checked };
  if ($("opt-trails").checked) drawTrails(t);
  if ($("opt-drawings").checked && frame.drawings) drawDrawings(t, frame.drawings);
  const robots = frame.robots.map((robot) => drawRobot(t, robot, options));
  const ball = frame.ball ? drawBall(t, frame.ball, options) : null;
  window.kickoff.drawn = { robots, ball, time: frame.time };
}

// --- panels --------------------------------------------------------------------------------------

function showFrame(frame) {
  state.frame = frame;
  state.frames += 1;
  window.kickoff.frames = state.frames;
  rememberTrails(frame);
  showReferee(frame.referee);
  $("clock").textContent = `t = ${Number(frame.server_time ?? frame.time).toFixed(2)} s`;
  showPositions(frame);
  showClients(frame.clients || []);
  showCommands(frame.commands || []);
  showRadio(frame.radio || []);
}

// One tag per serial radio: "radio blue ok", or what is wrong (the full text in its tooltip).
function showRadio(links) {
  $("radio-status").replaceChildren(...links.map((link) => {
    const tag = document.createElement("span");
    tag.className = link.state === "ok" ? "tag" : "tag bad";
    tag.textContent = `radio ${link.team} ${link.state === "ok" ? "ok" : link.state}`;
    tag.title = `${link.device}: ${link.sent} sent, ${link.dropped} dropped`
      + (link.problem ? `\n${link.problem}` : "");
    return tag;
  }));
}

function showReferee(referee) {
  if (!referee) {
    ["referee-stage", "referee-command", "time-left", "referee-status"].forEach(
      (id) => { $(id).textContent = ""; });
    return;
  }
  $("referee-stage").textContent = words(referee.stage);
  $("referee-command").textContent = words(referee.command);
  $("score-blue").textContent = referee.blue;
  $("score-yellow").textContent = referee.yellow;
  $("time-left").textContent = referee.time_left === null ? ""
    : `${Math.floor(Math.max(0, referee.time_left) / 60)}:${String(Math.floor(Math.max(0, referee.time_left) % 60)).padStart(2, "0")} left`;
  $("referee-status").textContent = referee.status;
}

const words = (name) => String(name).replace(/_/g, " ").toLowerCase();

function fillTable(id, rows) {
  const body = $(id).tBodies[0];
  body.replaceChildren(...rows.map(({ cells, className, cellClass }) => {
    const tr = document.createElement("tr");
    if (className) tr.className = className;
    cells.forEach((value, i) => {
      const td = document.createElement("td");
      td.textContent = value;
      if (i === 0 && cellClass) td.className = cellClass;
      tr.appendChild(td);
    });
    return tr;
  }));
}

function showPositions(frame) {
  const mm = (v) => Math.round(v * 1000);
  const rows = frame.robots.map(([team, number, x, y, heading, vx, vy]) => ({
    cells: [`${team} ${number}`, mm(x), mm(y), (heading * 180 / Math.PI).toFixed(1),
            mm(Math.hypot(vx, vy))], cellClass: team }));
  if (frame.ball) {
    const [x, y, vx, vy] = frame.ball;
    rows.push({ cells: ["ball", mm(x), mm(y), "", mm(Math.hypot(vx, vy))] });
  }
  fillTable("positions", rows);
}

function showClients(clients) {
  fillTable("clients", clients.map((c) => ({
    cells: [c.id, c.name, `${c.team} ${c.number}`, c.address, c.version, c.commands,
            c.silent_s.toFixed(2)], cellClass: "" })));
}

function showCommands(commands) {
  fillTable("commands", commands.map((c) => ({
    cells: [`${c.team} ${c.number}`, c.source, ...c.protocol,
            ...(c.radio || ["refused", "", "", "", "", ""])],
    className: c.source === "manual" ? "manual" : "", cellClass: c.team })));
}

function showLog(lines) {
  const list = $("log");
  const atBottom = list.scrollTop + list.clientHeight >= list.scrollHeight - 4;
  list.replaceChildren(...lines.map((entry) => {
    const li = document.createElement("li");
    li.className = entry.kind;
    li.textContent = `${entry.time.toFixed(2)}  ${entry.text}`;
    return li;
  }));
  if (atBottom) list.scrollTop = list.scrollHeight;
}

// --- manual control (Fig. 11b) -----------------------------------------------------------------

function buildManualRobots(count) {
  const box = $("manual-robots");
  if (box.dataset.count === String(count)) return;
  box.dataset.count = String(count);
  box.style.gridTemplateColumns = `repeat(${count}, auto)`;
  box.replaceChildren();
  for (const team of ["blue", "yellow"]) {
    for (let number = 1; number <= count; number++) {
      const label = document.createElement("label");
      const input = document.createElement("input");
      input.type = "checkbox";
      input.id = `manual-${team}-${number}`;
      input.onchange = () => {
        const key = `${team}:${number}`;
        if (input.checked) state.selected.add(key); else state.selected.delete(key);
        sendManual();
      };
      label.append(input, ` ${team} ${number}`);
      label.className = `${team}-text`;
      box.appendChild(label);
    }
  }
}

function manualCommand() {
  const k = state.keys;
  const forward = (k.has("w") ? 1 : 0) - (k.has("s") ? 1 : 0);
  const left = (k.has("a") ? 1 : 0) - (k.has("d") ? 1 : 0);
  const turn = (k.has("q") ? 1 : 0) - (k.has("e") ? 1 : 0);
  const moving = forward !== 0 || left !== 0;
  const kick = k.has(" ");
  return {
    speed_mps: moving ? Number($("manual-speed").value) : 0,
    direction_rad: moving ? Math.atan2(left, forward) : 0,
    omega_radps: turn * Number($("manual-turn").value),
    kick_mode: kick ? 1 : 0,
    kick_power: kick ? Number($("manual-power").value) : 0,
    dribble_mode: state.dribble ? 1 : 0,
  };
}

function selectedRobots() {
  return [...state.selected].map((key) => {
    const [team, number] = key.split(":");
    return [team, Number(number)];
  });
}

function sendManual() {
  if (!state.hello || !state.hello.control) return;
  if (!state.manualOn) return;
  send({ type: "manual", robots: selectedRobots(), command: manualCommand() });
}

function setManual(on) {
  state.manualOn = on;
  const button = $("manual-toggle");
  button.textContent = `Manual control: ${on ? "on" : "off"}`;
  button.classList.toggle("on", on);
  $("manual-state").textContent = on ? "the server sends these commands instead of the clients'" : "";
  if (on) sendManual(); else send({ type: "manual", robots: [] });
}

const KEY_ALIASES = { arrowup: "w", arrowdown: "s", arrowleft: "a", arrowright: "d" };

function keyName(event) {
  const key = event.key.toLowerCase();
  return KEY_ALIASES[key] || key;
}

function typing(event) {
  const tag = event.target.tagName;
  return (tag === "INPUT" && ["text", "number"].includes(event.target.type)) || tag === "SELECT";
}

document.addEventListener("keydown", (event) => {
  if (typing(event)) return;
  const key = keyName(event);
  if (key === "m") { setManual(!state.manualOn); return; }
  if (key === "escape") { setManual(false); return; }
  if (key === "x") { toggleDribble(); return; }
  if (key === "p" && state.mode === "replay") { togglePlay(); return; }
  if (["w", "a", "s", "d", "q", "e", " "].includes(key)) {
    if (state.manualOn) event.preventDefault();
    state.keys.add(key);
    sendManual();
  }
});
document.addEventListener("keyup", (event) => {
  state.keys.delete(keyName(event));
  sendManual();
});
window.addEventListener("blur", () => { state.keys.clear(); sendManual(); });

function toggleDribble() {
  state.dribble = !state.dribble;
  $("dribble").textContent = `dribble: ${state.dribble ? "on" : "off"}`;
  $("dribble").classList.toggle("on", state.dribble);
  sendManual();
}

for (const button of document.querySelectorAll("button[data-key]")) {
  const key = button.dataset.key;
  const release = () => { state.keys.delete(key); button.classList.remove("held"); sendManual(); };
  button.addEventListener("pointerdown", () => {
    state.keys.add(key);
    button.classList.add("held");
    sendManual();
  });
  button.addEventListener("pointerup", release);
  button.addEventListener("pointerleave", release);
}
$("manual-toggle").onclick = () => setManual(!state.manualOn);
$("dribble").onclick = toggleDribble;
for (const id of ["manual-speed", "manual-turn", "manual-power"]) {
  $(id).oninput = () => { $(`${id}-value`).textContent = Number($(id).value).toFixed(id === "manual-power" ? 0 : 1); };
}
setInterval(sendManual, MANUAL_PERIOD_MS);

// --- replays -------------------------------------------------------------------------------------

async function openReplay(id) {
  const response = await fetch(`/api/replays/${id}`);
  if (!response.ok) { $("errors").textContent = await response.text(); return; }
  startReplay(await response.json());
}

async function uploadReplay(file) {
  $("errors").textContent = `opening ${file.name} …`;
  const response = await fetch(`/api/replays?name=${encodeURIComponent(file.name)}`,
                               { method: "POST", body: file });
  if (!response.ok) { $("errors").textContent = await response.text(); return; }
  $("errors").textContent = "";
  startReplay(await response.json());
}

function startReplay(info) {
  state.mode = "replay";
  document.body.classList.add("replay-mode");
  state.replay = { info, t: 0, playing: false, speed: 1, wall: null, inFlight: false,
                   wanted: 0, shown: null };
  state.trails.clear();
  setField(info.field);
  $("replay-bar").hidden = false;
  $("back-live").hidden = !(state.hello && state.hello.mode === "live");
  $("replay-seek").max = info.duration;
  $("replay-name").textContent = `${info.name} (${info.vision_records} vision, ${info.referee_records} referee records)`;
  showLog([]);
  buildTimeline(info);
  seek(0);
}

function buildTimeline(info) {
  const strip = $("timeline");
  strip.replaceChildren();
  const list = $("replay-events");
  list.replaceChildren();
  const duration = info.duration || 1;
  for (const event of info.events) {
    const mark = document.createElement("div");
    mark.className = `mark ${event.kind}`;
    mark.style.left = `${(100 * event.time / duration).toFixed(3)}%`;
    mark.title = `${event.time.toFixed(1)} s: ${event.text}`;
    strip.appendChild(mark);
    const li = document.createElement("li");
    li.className = event.kind;
    li.textContent = `${event.time.toFixed(1)} s  ${event.kind}: ${event.text}`;
    li.onclick = () => seek(event.time);
    list.appendChild(li);
  }
  const cursor = document.createElement("div");
  cursor.className = "cursor";
  cursor.id = "timeline-cursor";
  strip.appendChild(cursor);
  strip.onclick = (event) => {
    const rect = strip.getBoundingClientRect();
    seek(duration * (event.clientX - rect.left) / rect.width);
  };
}

function seek(t) {
  const replay = state.replay;
  if (!replay) return;
  replay.t = Math.min(Math.max(0, Number(t) || 0), replay.info.duration);
  replay.wall = null;
  state.trails.clear();
  requestReplayFrame();
}

function togglePlay() {
  const replay = state.replay;
  if (!replay) return;
  if (!replay.playing && replay.t >= replay.info.duration) replay.t = 0;
  replay.playing = !replay.playing;
  replay.wall = null;
  $("replay-play").textContent = replay.playing ? "Pause" : "Play";
}

function advanceReplay() {
  const replay = state.replay;
  if (!replay) return;
  const now = performance.now();
  if (replay.playing) {
    if (replay.wall !== null) replay.t += (now - replay.wall) / 1000 * replay.speed;
    replay.wall = now;
    if (replay.t >= replay.info.duration) { replay.t = replay.info.duration; togglePlay(); }
    requestReplayFrame();
  }
  $("replay-seek").value = replay.t;
  $("replay-time").textContent = `${replay.t.toFixed(2)} / ${replay.info.duration.toFixed(2)} s`;
  $("timeline-cursor").style.left = `${(100 * replay.t / (replay.info.duration || 1)).toFixed(3)}%`;
}

// One request at a time: a slow server or network lowers the replay's frame rate, never piles up.
async function requestReplayFrame() {
  const replay = state.replay;
  replay.wanted = replay.t;
  if (replay.inFlight) return;
  replay.inFlight = true;
  try {
    while (true) {
      const t = replay.wanted;
      const response = await fetch(`/api/replays/${replay.info.id}/frame?t=${t.toFixed(3)}`);
      if (!response.ok) { $("errors").textContent = await response.text(); break; }
      const frame = await response.json();
      if (state.replay !== replay) break;
      replay.shown = frame.time;
      showFrame(frame);
      if (replay.wanted === t) break;
    }
  } finally {
    replay.inFlight = false;
  }
}

$("replay-play").onclick = togglePlay;
$("replay-seek").oninput = () => seek($("replay-seek").value);
$("replay-go").onclick = () => seek($("replay-time-input").value);
$("replay-time-input").onkeydown = (event) => { if (event.key === "Enter") seek(event.target.value); };
$("replay-speed").onchange = () => { if (state.replay) state.replay.speed = Number($("replay-speed").value); };
$("open-file").onchange = (event) => { if (event.target.files[0]) uploadReplay(event.target.files[0]); };
$("back-live").onclick = () => {
  state.mode = "live";
  document.body.classList.remove("replay-mode");
  state.replay = null;
  $("replay-bar").hidden = true;
  $("back-live").hidden = true;
  state.trails.clear();
  if (state.liveField) setField(state.liveField);
  if (state.liveLog) showLog(state.liveLog.lines);
  if (state.live) showFrame(state.live);
};
window.kickoff.seek = seek;

connect();
requestAnimationFrame(render);
