// The therapist's page: patients and prescriptions, the exercise library with its preview,
// runs, the device and the history. Every action is one call of the JSON API.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const api = Nurse.api;
  const state = {
    patient: null, // the selected patient's details
    library: [],
    workspace: null,
    run: null, // the run under way (its `started` event)
    lastSample: null,
    livePath: [],
    defaults: null, // GET /api/defaults: what each form offers first, the command line's
    varoneFilledFor: null, // the patient whose levels the run form was last filled with
  };

  // The helpers both therapist pages share (common.js).
  const { notice, cell, fixed, facts, numberOrNull, chart } = Nurse;

  // ---- views ----
  // Each view has its address (#patients, #exercises, #run, #device, #history): a tab
  // changes the hash, so the browser's back button and a bookmark reach the view.
  const VIEWS = Array.from(document.querySelectorAll(".tab")).map((t) => t.dataset.view);
  function viewOfHash() {
    const v = location.hash.replace(/^#/, "");
    return VIEWS.includes(v) ? v : "patients";
  }
  function render(view) {
    document.querySelectorAll(".tab").forEach((t) => {
      t.classList.toggle("active", t.dataset.view === view);
      if (t.dataset.view === view) t.setAttribute("aria-current", "page");
      else t.removeAttribute("aria-current");
    });
    document.querySelectorAll(".view").forEach((v) => v.classList.toggle("active", v.id === "view-" + view));
    if (view === "device") loadDevice();
    if (view === "history") loadHistory();
    if (view === "exercises") preview();
    if (view === "run") drawLive();
  }
  function show(view) {
    if (viewOfHash() === view && location.hash) render(view);
    else location.hash = view; // renders on hashchange, one history entry per view
  }
  window.addEventListener("hashchange", () => render(viewOfHash()));
  document.querySelectorAll(".tab").forEach((t) => t.addEventListener("click", () => show(t.dataset.view)));
  $("patient-link").href = Nurse.link("patient.html");

  // ---- patients ----
  async function loadPatients() {
    const list = await api("GET", "/patients");
    const body = $("patient-list").tBodies[0];
    body.replaceChildren();
    for (const p of list) {
      const row = body.insertRow();
      row.dataset.id = p.id;
      row.tabIndex = 0;
      row.className = state.patient && state.patient.id === p.id ? "selected" : "";
      [p.id, p.name, p.arm, p.upper_arm_mm + " mm", p.forearm_mm + " mm"].forEach((t) => cell(row, t));
      const pick = () => selectPatient(p.id);
      row.addEventListener("click", pick);
      row.addEventListener("keydown", (e) => e.key === "Enter" && pick());
    }
    if (list.length === 0) {
      const row = body.insertRow();
      cell(row, "No patients yet: add one below.").colSpan = 5;
    }
  }

  async function selectPatient(id) {
    const p = await api("GET", "/patients/" + encodeURIComponent(id));
    state.patient = p;
    $("who").textContent = "Patient " + p.id + (p.name ? " (" + p.name + ")" : "") + ", " + p.arm + " arm";
    $("patient-panel").hidden = false;
    $("patient-title").textContent = "Patient " + p.id;
    const f = $("edit-patient").elements;
    f.name.value = p.name;
    f.arm.value = p.arm;
    f.upper_arm_mm.value = p.upper_arm_mm;
    f.forearm_mm.value = p.forearm_mm;
    f.notes.value = p.notes;
    const body = $("prescriptions").tBodies[0];
    body.replaceChildren();
    for (const rx of p.prescriptions.slice().reverse()) {
      const row = body.insertRow();
      cell(row, rx.exercise);
      cell(row, rx.scale);
      cell(row, rx.center_mm ? rx.center_mm.join(", ") : "default");
      cell(row, rx.duration_s === null ? "default" : rx.duration_s);
      cell(row, rx.repetitions);
      const b = document.createElement("button");
      b.textContent = "Change";
      b.addEventListener("click", () => {
        const c = $("customise").elements;
        c.exercise.value = rx.exercise;
        c.scale.value = rx.scale;
        if (rx.center_mm) [c.cx.value, c.cy.value] = rx.center_mm;
        c.duration_s.value = rx.duration_s === null ? "" : rx.duration_s;
        c.repeat.value = rx.repetitions;
        show("exercises");
      });
      cell(row, "").appendChild(b);
    }
    if (p.prescriptions.length === 0) {
      cell(body.insertRow(), "Nothing prescribed yet: see the Exercises view.").colSpan = 6;
    }
    fillStart();
    fillVarone();
    await loadPatients();
  }

  function profile(form) {
    const f = form.elements;
    return {
      name: f.name.value,
      arm: f.arm.value,
      upper_arm_mm: Number(f.upper_arm_mm.value),
      forearm_mm: Number(f.forearm_mm.value),
      notes: f.notes ? f.notes.value : "",
    };
  }

  $("add-patient").addEventListener("submit", async (e) => {
    e.preventDefault();
    const body = { id: e.target.elements.id.value.trim(), ...profile(e.target) };
    try {
      const p = await api("POST", "/patients", body);
      notice("Added patient " + p.id + ".", "good");
      e.target.reset();
      await selectPatient(p.id);
    } catch (err) {
      notice(err.message, "bad");
    }
  });

  $("edit-patient").addEventListener("submit", async (e) => {
    e.preventDefault();
    if (!state.patient) return;
    try {
      await api("PUT", "/patients/" + encodeURIComponent(state.patient.id), profile(e.target));
      notice("Saved patient " + state.patient.id + ".", "good");
      await selectPatient(state.patient.id);
    } catch (err) {
      notice(err.message, "bad");
    }
  });

  /** The forms' first values, from the server (`GET /api/defaults`): as a form's own default,
   * so that resetting it after an add comes back to them. */
  function applyFormDefaults(d) {
    const f = $("add-patient").elements;
    f.upper_arm_mm.defaultValue = d.patient.upper_arm_mm;
    f.forearm_mm.defaultValue = d.patient.forearm_mm;
    for (const o of f.arm.options) o.defaultSelected = o.value === d.patient.arm;
    $("add-patient").reset();
    fillVarone();
  }

  // ---- exercises ----
  async function loadLibrary() {
    state.library = await api("GET", "/exercises");
    const select = $("customise").elements.exercise;
    const list = $("library");
    for (const ex of state.library) {
      select.add(new Option(ex.name, ex.name));
      const li = document.createElement("li");
      const b = document.createElement("strong");
      b.textContent = ex.name;
      li.append(b, " – " + ex.description + " (" + ex.defaults.duration_s + " s per repetition)");
      li.addEventListener("click", () => {
        select.value = ex.name;
        applyDefaults();
        preview();
      });
      list.appendChild(li);
    }
    select.value = "figure-eight";
    applyDefaults();
    select.addEventListener("change", () => {
      applyDefaults();
      preview();
    });
  }

  function applyDefaults() {
    const c = $("customise").elements;
    const ex = state.library.find((x) => x.name === c.exercise.value);
    if (!ex) return;
    c.scale.value = ex.defaults.scale;
    [c.cx.value, c.cy.value] = ex.defaults.center_mm;
    c.duration_s.value = ex.defaults.duration_s;
    c.repeat.value = ex.defaults.repeat;
  }

  function customisation() {
    const c = $("customise").elements;
    const cx = numberOrNull(c.cx);
    const cy = numberOrNull(c.cy);
    return {
      exercise: c.exercise.value,
      scale: numberOrNull(c.scale),
      center_mm: cx === null || cy === null ? null : [cx, cy],
      duration_s: numberOrNull(c.duration_s),
      repeat: numberOrNull(c.repeat),
    };
  }

  function refusal(text) {
    const r = $("refusal");
    r.hidden = !text;
    r.textContent = text ? "Refused: " + text : "";
    if (text) {
      // A refused customisation has no path to show: never leave the last one standing.
      $("preview-facts").textContent = "";
      drawPreview(null);
      r.scrollIntoView({ block: "nearest" });
    }
  }

  async function preview() {
    const body = customisation();
    if (state.patient) body.patient = state.patient.id;
    if (!state.workspace) {
      try {
        state.workspace = await api("GET", "/workspace");
      } catch (err) {
        notice(err.message, "bad");
      }
    }
    try {
      const p = await api("POST", "/preview", body);
      refusal("");
      $("preview-facts").textContent =
        p.exercise + ": " + p.repetitions + " x " + fixed(p.period_s, 1) + " s = " + fixed(p.duration_s, 1) +
        " s, scale " + p.scale + ", centre (" + p.center_mm.map((v) => fixed(v, 0)).join(", ") + ") mm" +
        (state.patient ? ", shaped for " + state.patient.id + "'s " + state.patient.arm + " arm" : "");
      drawPreview(p.path_mm);
      return true;
    } catch (err) {
      refusal(err.message);
      return false;
    }
  }

  function drawWorkspace(ctx, v) {
    const ws = state.workspace;
    if (!ws) return;
    const size = Math.ceil(ws.step_mm * v.scale_px_per_mm) + 1;
    for (const [x, y, ti] of ws.points) {
      const [px, py] = v.toPx([x, y]);
      // Light (low index) to dark blue (high index): one hue, readable without colour.
      const shade = Math.round(235 - 150 * Math.min(1, Math.max(0, ti)));
      ctx.fillStyle = "rgb(" + shade + "," + (shade + 10) + ",255)";
      ctx.fillRect(px - size / 2, py - size / 2, size, size);
    }
  }

  function drawPreview(path) {
    const canvas = $("preview");
    const ctx = Nurse.fit(canvas);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const ws = state.workspace;
    if (!ws) return;
    const w = ws.window_mm;
    const v = Nurse.view({ x_min: w.x_min, x_max: w.x_max, y_min: w.y_min, y_max: w.y_max }, canvas.width, canvas.height, 10, false);
    drawWorkspace(ctx, v);
    // The motors at O, for orientation.
    const [ox, oy] = v.toPx([0, 0]);
    ctx.fillStyle = "#000";
    ctx.fillRect(ox - 5, oy - 5, 10, 10);
    ctx.font = "14px sans-serif";
    ctx.fillText("O (motors)", ox + 8, oy + 4);
    if (!path) return;
    ctx.strokeStyle = Nurse.colours.stop;
    ctx.lineWidth = 3;
    Nurse.polyline(ctx, v, path);
    const [sx, sy] = v.toPx(path[0]);
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(sx, sy, 7, 0, 2 * Math.PI);
    ctx.stroke();
  }

  $("preview-button").addEventListener("click", () => preview());
  // The preview follows every change of the customisation.
  for (const name of ["scale", "cx", "cy", "duration_s", "repeat"]) {
    $("customise").elements[name].addEventListener("change", () => preview());
  }
  $("customise").addEventListener("submit", async (e) => {
    e.preventDefault();
    if (!state.patient) {
      refusal("select a patient first (Patients view)");
      return;
    }
    const body = customisation();
    try {
      await api("POST", "/patients/" + encodeURIComponent(state.patient.id) + "/prescriptions", {
        exercise: body.exercise,
        scale: body.scale,
        center_mm: body.center_mm,
        duration_s: body.duration_s,
        repeat: body.repeat,
      });
      refusal("");
      notice("Prescribed " + body.exercise + " to " + state.patient.id + ".", "good");
      await selectPatient(state.patient.id);
      await preview();
    } catch (err) {
      refusal(err.message);
    }
  });

  // ---- runs ----
  function fillStart() {
    const select = $("start").elements.prescription;
    select.replaceChildren();
    if (!state.patient) {
      select.add(new Option("select a patient first", ""));
      return;
    }
    const seen = new Set();
    for (const rx of state.patient.prescriptions.slice().reverse()) {
      if (seen.has(rx.exercise)) continue;
      seen.add(rx.exercise);
      select.add(new Option(rx.exercise + " x" + rx.repetitions + ", scale " + rx.scale, rx.exercise));
    }
    if (seen.size === 0) select.add(new Option("nothing prescribed yet", ""));
  }

  $("start").addEventListener("submit", async (e) => {
    e.preventDefault();
    const exercise = e.target.elements.prescription.value;
    if (!state.patient || !exercise) {
      notice("Select a patient with a prescription first.", "bad");
      return;
    }
    $("start-button").disabled = true;
    const body = { exercise, patient: state.patient.id };
    const v = varoneChoice();
    if (v) body.varone = v;
    try {
      const started = await api("POST", "/runs", body);
      notice("Session " + started.session + " started: " + started.exercise + ".", "good");
    } catch (err) {
      notice(err.message, "bad");
      $("start-button").disabled = false;
    }
  });

  // ---- VARONE on F (the 5-DoF session) ----
  const start = $("start").elements;
  const LEVELS = ["level_p", "level_d", "level_f"];
  /** The levels the run will play: the selected patient's stored ones, else the
   * configuration's (`GET /api/defaults`), as `exercise run` chooses them. */
  function fillVarone() {
    const d = state.defaults;
    // Once per patient selected: the therapist's own choice stays across their runs.
    const who = state.patient ? state.patient.id : "";
    if (!d || state.varoneFilledFor === who) return;
    state.varoneFilledFor = who;
    const stored = state.patient && state.patient.varone_levels;
    const levels = stored || d.run.varone.levels;
    LEVELS.forEach((name, i) => (start[name].value = levels[i]));
    start.motion.value = d.run.varone.motion;
    $("varone-origin").textContent = stored
      ? "The levels stored for " + state.patient.id + " (patient prescribe --varone-levels)."
      : "The configuration's [varone] levels: " + (state.patient ? state.patient.id + " has none stored." : "no patient selected.");
  }
  function syncVaroneFields() {
    const on = start.varone.checked;
    for (const name of [...LEVELS, "motion"]) start[name].disabled = !on;
  }
  start.varone.addEventListener("change", syncVaroneFields);
  /** The run's `varone` part, or null when VARONE is not mounted. */
  function varoneChoice() {
    if (!start.varone.checked) return null;
    return { levels: LEVELS.map((name) => Number(start[name].value)), motion: start.motion.value };
  }

  const JOINTS = ["pronosupination", "deviation", "flexion"];
  /** The wrist's three angles beside the plane: a bar per joint from -60 to 60 deg, the
   * exercised one with its prescription as a yellow ring. */
  function drawWrist(w) {
    const box = $("wrist-live");
    box.hidden = !w;
    if (!w) return;
    JOINTS.forEach((j, i) => ($("wrist-" + j).textContent = fixed(w.angles_deg[i], 1) + " deg" + (w.joint === j ? " (exercised)" : "")));
    $("wrist-prescribed").textContent = w.joint + " " + fixed(w.prescribed_deg, 1) + " deg";
    const canvas = $("wrist-plot");
    const ctx = Nurse.fit(canvas);
    const W = canvas.width;
    const H = canvas.height;
    ctx.fillStyle = "#111";
    ctx.fillRect(0, 0, W, H);
    const span = 60;
    const x = (deg) => 10 + ((W - 20) * (Math.max(-span, Math.min(span, deg)) + span)) / (2 * span);
    ctx.font = "12px sans-serif";
    JOINTS.forEach((j, i) => {
      const y = 30 + i * ((H - 40) / 3);
      ctx.strokeStyle = "#666";
      ctx.lineWidth = 6;
      ctx.beginPath();
      ctx.moveTo(x(-span), y);
      ctx.lineTo(x(span), y);
      ctx.stroke();
      ctx.fillStyle = "#ccc";
      ctx.fillText(j, 10, y - 10);
      ctx.fillRect(x(0) - 1, y - 8, 2, 16);
      if (w.joint === j) {
        ctx.strokeStyle = Nurse.colours.target;
        ctx.lineWidth = 4;
        ctx.beginPath();
        ctx.arc(x(w.prescribed_deg), y, 10, 0, 2 * Math.PI);
        ctx.stroke();
      }
      ctx.fillStyle = Nurse.colours.hand;
      ctx.strokeStyle = "#fff";
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(x(w.angles_deg[i]), y, 6, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    });
  }

  /** The VARONE lines of a run's summary, from the result's block. */
  function varoneSummary(result, pairs) {
    const v = result.varone;
    if (!v) return;
    pairs.push(
      ["VARONE", v.motion + " at levels " + v.levels.join(", "), "summary-varone"],
      ["Wrist against the prescription, RMS", fixed(v.rms_error_deg, 2) + " deg", "summary-wrist-rms"],
      ["Wrist range of motion", JOINTS.map((j, i) => j + " " + fixed(v.range_of_motion_deg[i], 1)).join(", ") + " deg", "summary-wrist-rom"],
      ["Wrist smoothness (SPARC)", fixed(v.sparc, 2), "summary-wrist-sparc"],
    );
  }

  function onStarted(run) {
    state.run = run;
    state.livePath = run.path_mm;
    Nurse.setRunning(true);
    $("start-button").disabled = true;
    document.body.classList.add("running");
    facts($("run-facts"), [
      ["Session", run.session, "run-session"],
      ["Exercise", run.exercise],
      ["Patient", run.patient || "–"],
      ["State", "approaching the start", "run-state"],
      ["Repetition", "–", "run-repetition"],
      ["Time", "–", "run-time"],
    ]);
  }

  function onEnded(result) {
    state.run = null;
    Nurse.setRunning(false);
    $("start-button").disabled = false;
    document.body.classList.remove("running");
    facts($("run-facts"), [["State", "no run under way", "run-state"]]);
    if (result.error) {
      facts($("summary"), [["Stopped", "fault", "summary-stopped"], ["Reason", result.error, "summary-reason"]]);
      notice("The run failed: " + result.error, "bad");
      return;
    }
    const pairs = [
      ["Session", result.session, "summary-session"],
      ["Exercise", result.exercise],
      ["Ended", result.stopped, "summary-stopped"],
    ];
    if (result.reason) pairs.push(["Reason", result.stopped_by || result.reason, "summary-reason"]);
    pairs.push(
      ["Played", fixed(result.duration_s, 1) + " of " + fixed(result.planned_s, 1) + " s"],
      ["Tracking error, RMS", fixed(result.rms_error_mm, 3) + " mm", "summary-rms"],
      ["Tracking error, max", fixed(result.max_error_mm, 3) + " mm"],
      ["Samples", result.samples],
    );
    varoneSummary(result, pairs);
    facts($("summary"), pairs);
    notice(
      "Session " + result.session + " " + (result.stopped === "completed" ? "completed" : "stopped: " + (result.stopped_by || result.reason)) + ".",
      result.stopped === "completed" ? "good" : "bad",
    );
    if (state.patient) selectPatient(state.patient.id);
  }

  function drawLive() {
    const canvas = $("live-plot");
    const ctx = Nurse.fit(canvas);
    ctx.fillStyle = "#111";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (state.livePath.length < 2) return;
    const v = Nurse.view(Nurse.bounds(state.livePath, 30), canvas.width, canvas.height, 10, false);
    ctx.strokeStyle = "#666";
    ctx.lineWidth = 3;
    Nurse.polyline(ctx, v, state.livePath);
    const s = state.lastSample;
    if (!s) return;
    const [tx, ty] = v.toPx(s.target_mm);
    ctx.strokeStyle = Nurse.colours.target;
    ctx.lineWidth = 4;
    ctx.beginPath();
    ctx.arc(tx, ty, 10, 0, 2 * Math.PI);
    ctx.stroke();
    const [hx, hy] = v.toPx(s.measured_mm);
    ctx.fillStyle = Nurse.colours.hand;
    ctx.beginPath();
    ctx.arc(hx, hy, 7, 0, 2 * Math.PI);
    ctx.fill();
  }

  let drawPending = false;
  function onSample(s) {
    state.lastSample = s;
    if (!drawPending) {
      drawPending = true;
      requestAnimationFrame(() => {
        drawPending = false;
        drawLive();
        const st = $("run-state");
        if (st && state.run) st.textContent = s.phase === "approach" ? "approaching the start" : "exercise";
        const rep = $("run-repetition");
        if (rep && state.run) rep.textContent = s.repetition + " / " + state.run.repetitions;
        const t = $("run-time");
        if (t && state.run) t.textContent = fixed(s.exercise_t_s, 1) + " of " + fixed(state.run.planned_s, 1) + " s";
        if (s.wrist || !$("wrist-live").hidden) drawWrist(s.wrist || null);
      });
    }
  }

  Nurse.live(
    (e) => {
      if (e.type === "state") {
        if (e.state === "running" && e.run) onStarted(e.run);
        if (e.last && e.state !== "running") onEnded(e.last);
        if (e.state === "elsewhere") notice("A run from another process (pid " + e.elsewhere_pid + ") holds this data folder's device.", "bad");
      } else if (e.type === "started") onStarted(e);
      else if (e.type === "sample") onSample(e);
      else if (e.type === "stop_pressed") notice(e.by === "dead_man" ? "No interface connected for 2 s: the run is stopping." : "Emergency stop pressed: the arm stops smoothly, motors off.", "bad");
      else if (e.type === "ended") {
        // When the page learnt of the end (the browser test measures the stop with it).
        window.nurseEnded = e.received_ms;
        onEnded(e.result);
      }
    },
    (up) => {
      $("connection").textContent = up ? "connected" : "reconnecting";
      $("connection").className = "connection " + (up ? "up" : "down");
    },
  );
  Nurse.wireStop($("estop"), { set textContent(t) { notice(t, "bad"); } });

  // ---- device ----
  // Showing the panel reads only what the server knows (a GET never touches the device);
  // "Read the boards" brings the bus up (a POST, which the origin and token checks guard).
  async function loadDevice(read) {
    try {
      const d = read === true ? await api("POST", "/device/read") : await api("GET", "/device");
      const pairs = [["Device", d.device]];
      if (d.run_under_way) {
        pairs.push(["Boards", "in use by the run under way"]);
        if (d.sample) pairs.push(["Hand F", d.sample.measured_mm.map((v) => fixed(v, 1)).join(", ") + " mm"]);
      } else if (d.status) {
        pairs.push(["Bus", d.status.baud + " baud"], ["Boards found", d.status.boards.length]);
        pairs.push(["Read at", new Date(d.read_at).toLocaleTimeString()]);
      } else {
        pairs.push(["Boards", "not read yet: Read the boards"]);
      }
      pairs.push(["Last fault", d.last_fault ? "session " + d.last_fault.session + ": " + d.last_fault.reason : "none"]);
      facts($("device-facts"), pairs);
      showHoming(d.homing);
      const body = $("boards").tBodies[0];
      body.replaceChildren();
      for (const b of (d.status && d.status.boards) || []) {
        const row = body.insertRow();
        cell(row, "M" + b.address + " (address " + b.address + ")");
        const supply = cell(row, b.flags.includes("power_on") ? "on" : "OFF");
        supply.className = b.flags.includes("power_on") ? "good" : "bad";
        cell(row, b.position_counts);
        cell(row, b.flags.join(", ") || "none");
        cell(row, "type " + b.device_type + ", version " + b.version);
      }
    } catch (err) {
      notice(err.message, "bad");
    }
  }
  $("device-refresh").addEventListener("click", () => loadDevice(true));

  // ---- homing (docs/device.md "Home") ----
  function showHoming(h) {
    const line = $("homing-state");
    if (!h) return;
    if (h.born_homed) {
      line.textContent = "Homed: the simulated device starts at home for every run.";
    } else if (h.homed) {
      line.textContent = "Homed " + new Date(h.homed_at_unix_s * 1000).toLocaleString() + ".";
    } else {
      line.textContent = "Not homed: " + h.not_homed;
    }
    line.className = h.homed ? "good" : "bad";
    $("homing-steps").hidden = h.born_homed;
    $("home-button").hidden = h.born_homed;
  }
  $("home-button").addEventListener("click", async () => {
    const ok = window.confirm(
      "Is the arm at the home alignment mark, with the motors off and hands clear? " +
        "Each motor will turn slowly by less than 6 degrees.",
    );
    if (!ok) return;
    $("home-button").disabled = true;
    try {
      const r = await api("POST", "/home", { at_mark: true });
      const m = r.homed.axes.map((a) => "M" + a.motor + " corrected by " + fixed(a.correction_deg, 3) + " deg");
      notice("Homed: " + m.join(", ") + ".", "good");
    } catch (err) {
      notice(err.message, "bad");
    } finally {
      $("home-button").disabled = false;
      loadDevice();
    }
  });

  // ---- history ----
  async function loadHistory() {
    const body = $("sessions").tBodies[0];
    body.replaceChildren();
    if (!state.patient) {
      cell(body.insertRow(), "Select a patient first (Patients view).").colSpan = 7;
      return;
    }
    const id = encodeURIComponent(state.patient.id);
    const [sessions, progress] = await Promise.all([
      api("GET", "/sessions?patient=" + id),
      api("GET", "/patients/" + id + "/progress"),
    ]);
    for (const s of sessions.slice().reverse()) {
      const row = body.insertRow();
      row.dataset.session = s.id;
      cell(row, s.id);
      cell(row, s.started_at.replace("T", " ").replace("Z", ""));
      cell(row, s.exercise);
      const ended = cell(row, s.stopped + (s.reason ? ": " + s.reason : ""));
      ended.className = "stopped-" + s.stopped;
      cell(row, fixed(s.rms_error_mm, 2));
      cell(row, s.varone ? s.varone.motion + " " + s.varone.levels.join(",") : "–");
      const actions = cell(row, "");
      const plot = document.createElement("button");
      plot.textContent = "Plot";
      plot.addEventListener("click", () => loadTracking(s.id));
      actions.appendChild(plot);
      if (s.log_path) {
        const a = document.createElement("a");
        a.textContent = "MCAP log";
        a.href = Nurse.link("/api/sessions/" + s.id + "/log");
        a.download = "session-" + s.id + ".mcap";
        actions.append(" ", a);
      }
    }
    if (sessions.length === 0) cell(body.insertRow(), "No sessions yet.").colSpan = 7;
    const p = progress.sessions;
    const labels = p.map((s) => "#" + s.session);
    const c = Nurse.colours;
    chart($("chart-rms"), [{ values: p.map((s) => s.rms_error_mm), colour: c.stop }], labels);
    chart($("chart-rom"), [
      { values: p.map((s) => (s.range_of_motion_deg ? s.range_of_motion_deg[0] : null)), colour: c.blue },
      { values: p.map((s) => (s.range_of_motion_deg ? s.range_of_motion_deg[1] : null)), colour: c.warn, square: true },
    ], labels);
    chart($("chart-speed"), [{ values: p.map((s) => s.mean_speed_mm_s), colour: c.good }], labels);
    chart($("chart-sparc"), [{ values: p.map((s) => s.sparc), colour: c.blue }], labels);
    // VARONE's figures of the 5-DoF sessions (none for NURSE alone).
    const wrist = (f) => p.map((s) => (s.varone ? f(s.varone) : null));
    chart($("chart-wrist-rom"), [
      { values: wrist((v) => v.range_of_motion_deg[0]), colour: c.blue },
      { values: wrist((v) => v.range_of_motion_deg[1]), colour: c.warn, square: true },
      { values: wrist((v) => v.range_of_motion_deg[2]), colour: c.good, triangle: true },
    ], labels);
    chart($("chart-wrist-rms"), [{ values: wrist((v) => v.rms_error_deg), colour: c.stop }], labels);
    chart($("chart-wrist-sparc"), [{ values: wrist((v) => v.sparc), colour: c.blue }], labels);
    window.nurseWristProgress = p.map((s) => s.varone);
    if (sessions.length > 0) await loadTracking(sessions[sessions.length - 1].id);
  }

  async function loadTracking(id) {
    const canvas = $("tracking");
    const ctx = Nurse.fit(canvas);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    $("tracking-title").textContent = "Tracking of session " + id;
    let t;
    try {
      t = await api("GET", "/sessions/" + id + "/tracking");
    } catch (err) {
      ctx.fillStyle = "#333";
      ctx.fillText(err.message, 10, 20);
      return;
    }
    if (t.t_s.length < 2) return;
    const half = canvas.width / 2;
    const v = Nurse.view(Nurse.bounds(t.commanded_mm.concat(t.measured_mm), 10), half, canvas.height, 10, false);
    ctx.lineWidth = 3;
    ctx.strokeStyle = "#B8A800";
    Nurse.polyline(ctx, v, t.commanded_mm);
    ctx.lineWidth = 1.5;
    ctx.strokeStyle = Nurse.colours.blue;
    Nurse.polyline(ctx, v, t.measured_mm);
    // Error over time on the right half.
    const max = Math.max(...t.error_mm, 1e-6);
    const t0 = t.t_s[0];
    const span = t.t_s[t.t_s.length - 1] - t0 || 1;
    ctx.strokeStyle = Nurse.colours.stop;
    ctx.beginPath();
    t.error_mm.forEach((e, i) => {
      const x = half + 40 + ((half - 50) * (t.t_s[i] - t0)) / span;
      const y = canvas.height - 20 - ((canvas.height - 30) * e) / max;
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    ctx.stroke();
    ctx.fillStyle = "#333";
    ctx.font = "12px sans-serif";
    ctx.fillText(max.toFixed(2) + " mm", half + 2, 14);
    ctx.fillText("0", half + 28, canvas.height - 20);
    ctx.fillText(span.toFixed(0) + " s", canvas.width - 40, canvas.height - 4);
  }

  // ---- start ----
  (async () => {
    try {
      const [defaults] = await Promise.all([api("GET", "/defaults"), loadPatients(), loadLibrary()]);
      state.defaults = defaults;
      applyFormDefaults(defaults);
      fillStart();
      // The address always names the view on screen (replaced, not a new history entry).
      if (viewOfHash() !== location.hash.replace(/^#/, "")) history.replaceState(null, "", "#" + viewOfHash());
      render(viewOfHash());
    } catch (err) {
      notice(err.message, "bad");
    }
  })();
  window.addEventListener("resize", () => drawLive());
})();
