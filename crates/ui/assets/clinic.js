// The clinic's page (`nurse-ctl ui --clinic`): every patient across devices, their progress
// (the arm's, the hand's and VARONE's), the latest session and its log, and a prescription for
// the next session at home (the exercise, VARONE's levels). Every action is one call of the
// JSON API under /api/clinic; there is no device behind this server.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const { api, notice, cell, fixed, facts, numberOrNull, chart, colours } = Nurse;
  let selected = null; // the selected patient's record id
  let latestShown = null; // the latest session shown, for its pages of repetitions
  const REPETITIONS_PAGE = 100; // the API's default page (view::DEFAULT_REPETITIONS_PAGE)

  $("repetitions-prev").addEventListener("click", () => repetitionsPage(-1));
  $("repetitions-next").addEventListener("click", () => repetitionsPage(1));

  async function status() {
    const s = $("clinic-status");
    try {
      const doc = await api("GET", "/clinic/status");
      s.textContent = "clinic database: " + doc.role + ", schema " + doc.schema_version;
      s.className = "connection up";
    } catch (e) {
      s.textContent = "clinic database unreachable";
      s.className = "connection down";
      notice(e.message, "bad");
    }
  }

  /** Sessions per week as small bars, oldest first, with the numbers for a screen reader. */
  function weeks(td, perWeek) {
    const box = document.createElement("span");
    box.className = "weeks";
    const top = Math.max(1, ...perWeek);
    perWeek.forEach((n) => {
      const bar = document.createElement("i");
      bar.style.height = Math.max(8, (100 * n) / top) + "%";
      if (n === 0) bar.className = "none";
      box.appendChild(bar);
    });
    box.title = "sessions per week, oldest first: " + perWeek.join(", ");
    box.setAttribute("aria-label", box.title);
    td.appendChild(box);
    const last = document.createElement("span");
    last.className = "hint";
    last.textContent = " " + perWeek[perWeek.length - 1] + " this week";
    td.appendChild(last);
  }

  async function loadPatients() {
    const n = $("weeks-form").elements.weeks.value;
    let board;
    try {
      board = await api("GET", "/clinic/patients?weeks=" + encodeURIComponent(n));
    } catch (e) {
      notice(e.message, "bad");
      return;
    }
    const body = $("clinic-patients").tBodies[0];
    body.replaceChildren();
    for (const p of board.patients) {
      const tr = document.createElement("tr");
      tr.dataset.id = p.id;
      tr.tabIndex = 0;
      cell(tr, p.device);
      cell(tr, p.pseudonym);
      cell(tr, p.arm);
      cell(tr, String(p.sessions));
      weeks(cell(tr, ""), p.per_week);
      const last = p.last_session;
      cell(tr, last ? last.started_at.slice(0, 10) + " " + last.exercise + (last.stopped === "completed" ? "" : " (" + last.stopped + ")") : "none");
      cell(tr, last ? fixed(last.rms_error_mm, 2) : "–");
      cell(tr, last ? fixed(last.varone_rms_error_deg, 2) : "–");
      if (p.id === selected) tr.classList.add("selected");
      tr.addEventListener("click", () => selectPatient(p.id));
      tr.addEventListener("keydown", (e) => {
        if (e.key === "Enter") selectPatient(p.id);
      });
      body.appendChild(tr);
    }
    if (board.patients.length === 0) notice("No patient has been synced to the clinic yet.");
  }

  async function selectPatient(id) {
    selected = id;
    for (const tr of $("clinic-patients").tBodies[0].rows) tr.classList.toggle("selected", tr.dataset.id === id);
    $("refusal").hidden = true;
    let patient, trend, latest;
    try {
      [patient, trend, latest] = await Promise.all([
        api("GET", "/clinic/patients/" + id),
        api("GET", "/clinic/patients/" + id + "/progress"),
        api("GET", "/clinic/patients/" + id + "/latest"),
      ]);
    } catch (e) {
      notice(e.message, "bad");
      return;
    }
    $("clinic-patient").hidden = false;
    $("who").textContent = patient.pseudonym + " on " + patient.device;
    $("patient-title").textContent = "Patient " + patient.pseudonym + " (device " + patient.device + ")";
    facts($("patient-facts"), [
      ["Arm", patient.arm],
      ["Upper arm, mm", fixed(patient.upper_arm_mm, 1)],
      ["Forearm, mm", fixed(patient.forearm_mm, 1)],
    ]);
    drawTrend(trend.sessions);
    showVaroneTrend(trend.sessions);
    showLatest(latest);
    showPrescriptions(patient.prescriptions);
    showVaronePrescriptions(patient.varone_prescriptions);
  }

  function drawTrend(sessions) {
    const labels = sessions.length ? ["#" + sessions[0].device_seq, "#" + sessions[sessions.length - 1].device_seq] : [];
    const joint = (k, key) => sessions.map((s) => (s.joints ? s.joints[k][key] : null));
    const both = (key) => [
      { values: joint(0, key), colour: colours.blue },
      { values: joint(1, key), colour: colours.warn, square: true },
    ];
    chart($("chart-rms"), [{ values: sessions.map((s) => s.rms_error_mm), colour: colours.blue }], labels);
    chart($("chart-rom"), both("range_deg"), labels);
    chart($("chart-speed"), both("peak_speed_deg_s"), labels);
    chart($("chart-shake"), both("rms_acc_error_deg_s2"), labels);
    const assist = (f) => sessions.map((s) => (s.assist ? f(s.assist) : null));
    chart(
      $("chart-assist"),
      [
        { values: assist((a) => a.level), colour: colours.blue },
        { values: assist((a) => 100 * a.patient_work_share), colour: colours.warn, square: true },
      ],
      labels,
    );
    const hand = (key) => sessions.map((s) => (s.hand ? s.hand[key] : null));
    const varone = (f) => sessions.map((s) => (s.varone ? f(s.varone) : null));
    chart(
      $("chart-hand-speed"),
      [
        { values: hand("mean_speed_mm_s"), colour: colours.blue },
        { values: hand("peak_speed_mm_s"), colour: colours.warn, square: true },
      ],
      labels,
    );
    chart(
      $("chart-sparc"),
      [
        { values: hand("sparc"), colour: colours.blue },
        { values: varone((v) => v.sparc), colour: colours.warn, square: true },
      ],
      labels,
    );
    chart($("chart-varone-rms"), [{ values: varone((v) => v.rms_error_deg), colour: colours.blue }], labels);
    const range = (k) => varone((v) => (v.range_of_motion_deg ? v.range_of_motion_deg[k] : null));
    chart(
      $("chart-varone-rom"),
      [
        { values: range(0), colour: colours.blue },
        { values: range(1), colour: colours.warn, square: true },
        { values: range(2), colour: colours.good },
      ],
      labels,
    );
  }

  /** The figures of the latest wrist sessions, newest first, as numbers. */
  function showVaroneTrend(sessions) {
    const body = $("varone-trend").tBodies[0];
    body.replaceChildren();
    const wrist = sessions.filter((s) => s.varone).slice(-10).reverse();
    for (const s of wrist) {
      const v = s.varone;
      const tr = document.createElement("tr");
      cell(tr, "#" + s.device_seq + " " + s.started_at.slice(0, 10));
      cell(tr, v.motion);
      cell(tr, v.levels.join(", "));
      cell(tr, fixed(v.rms_error_deg, 2));
      cell(tr, v.range_of_motion_deg ? v.range_of_motion_deg.map((r) => fixed(r, 1)).join(" / ") : "–");
      cell(tr, fixed(v.sparc, 2));
      body.appendChild(tr);
    }
    if (wrist.length === 0) {
      const tr = document.createElement("tr");
      cell(tr, "no session with VARONE yet");
      body.appendChild(tr);
    }
  }

  /** Another page of the latest session's repetitions (the API answers a page at a time). */
  async function repetitionsPage(step) {
    const s = latestShown;
    if (!s || !selected) return;
    const offset = Math.max(0, s.repetitions_offset + step * REPETITIONS_PAGE);
    try {
      showLatest(await api("GET", "/clinic/patients/" + selected + "/latest?offset=" + offset + "&limit=" + REPETITIONS_PAGE));
    } catch (e) {
      notice(e.message, "bad");
    }
  }

  function showLatest(s) {
    latestShown = s;
    const reps = $("repetitions").tBodies[0];
    reps.replaceChildren();
    $("repetitions-page").hidden = true;
    if (!s) {
      facts($("latest"), [["none yet", ""]]);
      return;
    }
    facts($("latest"), [
      ["Session", "#" + s.device_seq + " " + s.exercise],
      ["Started", s.started_at],
      ["Ended", s.ended_at || "–"],
      ["Stopped", s.stopped + (s.reason ? ": " + s.reason : ""), "latest-stopped"],
      ["Played, s", fixed(s.duration_s, 1) + " of " + fixed(s.planned_s, 1)],
      ["RMS error, mm", fixed(s.rms_error_mm, 3), "latest-rms"],
      ["Max error, mm", fixed(s.max_error_mm, 3)],
      ["Range of motion, deg", s.joints ? fixed(s.joints[0].range_deg, 1) + " / " + fixed(s.joints[1].range_deg, 1) : "–"],
      ["Hand speed, mean / peak, mm/s", s.hand ? fixed(s.hand.mean_speed_mm_s, 1) + " / " + fixed(s.hand.peak_speed_mm_s, 1) : "–", "latest-hand-speed"],
      ["Hand smoothness (SPARC)", s.hand ? fixed(s.hand.sparc, 2) : "–", "latest-hand-sparc"],
      ["VARONE", s.varone ? s.varone.motion + " at levels " + s.varone.levels.join(",") + ", RMS " + fixed(s.varone.rms_error_deg, 2) + " deg" : "not used", "latest-varone"],
      ["VARONE range P / D / F, deg", s.varone && s.varone.range_of_motion_deg ? s.varone.range_of_motion_deg.map((r) => fixed(r, 1)).join(" / ") : "–", "latest-varone-rom"],
      ["VARONE smoothness (SPARC)", s.varone ? fixed(s.varone.sparc, 2) : "–"],
      ["Log", s.log_bytes === null ? "not sent" : (s.log_bytes / 1024).toFixed(0) + " KiB at the clinic ", "latest-log"],
      ["Received", s.received_at],
    ]);
    if (s.log_bytes !== null) {
      const a = document.createElement("a");
      a.id = "latest-log-download";
      a.href = "/api/clinic/patients/" + selected + "/sessions/" + s.id + "/log";
      a.download = "nurse-session-" + s.id + ".mcap";
      a.textContent = "download (MCAP)";
      $("latest-log").appendChild(a);
    }
    for (const r of s.repetitions) {
      const tr = document.createElement("tr");
      cell(tr, String(r.repetition));
      cell(tr, fixed(r.duration_s, 2));
      cell(tr, fixed(r.rms_error_mm, 3));
      cell(tr, fixed(r.max_error_mm, 3));
      reps.appendChild(tr);
    }
    const last = s.repetitions_offset + s.repetitions.length;
    $("repetitions-page").hidden = s.repetitions_total <= s.repetitions.length && s.repetitions_offset === 0;
    $("repetitions-range").textContent = "repetitions " + (s.repetitions.length ? s.repetitions_offset + 1 : 0) + " to " + last + " of " + s.repetitions_total;
    $("repetitions-prev").disabled = s.repetitions_offset === 0;
    $("repetitions-next").disabled = last >= s.repetitions_total;
  }

  function showPrescriptions(list) {
    const body = $("prescriptions").tBodies[0];
    body.replaceChildren();
    for (const rx of list) {
      const tr = document.createElement("tr");
      cell(tr, rx.exercise);
      cell(tr, fixed(rx.scale, 2));
      cell(tr, rx.center_mm ? rx.center_mm.map((v) => v.toFixed(0)).join(", ") : "default");
      cell(tr, rx.duration_s === null ? "default" : fixed(rx.duration_s, 1));
      cell(tr, String(rx.repetitions));
      cell(tr, rx.prescribed_by);
      cell(tr, rx.created_at.replace("T", " ").replace("Z", ""));
      body.appendChild(tr);
    }
  }

  function showVaronePrescriptions(list) {
    const body = $("varone-prescriptions").tBodies[0];
    body.replaceChildren();
    for (const rx of list) {
      const tr = document.createElement("tr");
      for (const level of rx.levels) cell(tr, String(level));
      cell(tr, rx.prescribed_by);
      cell(tr, rx.created_at.replace("T", " ").replace("Z", ""));
      body.appendChild(tr);
    }
    if (list.length) {
      const f = $("prescribe-varone").elements;
      [f.p.value, f.d.value, f.f.value] = list[0].levels;
    }
  }

  async function prescribeVarone(event) {
    event.preventDefault();
    const f = $("prescribe-varone").elements;
    const box = $("refusal");
    try {
      const rx = await api("POST", "/clinic/patients/" + selected + "/varone-prescriptions", {
        levels: [Number(f.p.value), Number(f.d.value), Number(f.f.value)],
      });
      box.hidden = true;
      notice("VARONE levels " + rx.levels.join(",") + " set for the next sessions, as " + rx.prescribed_by + ".", "good");
      const patient = await api("GET", "/clinic/patients/" + selected);
      showVaronePrescriptions(patient.varone_prescriptions);
    } catch (e) {
      box.textContent = e.message;
      box.hidden = false;
    }
  }

  async function loadLibrary() {
    const select = $("prescribe").elements.exercise;
    try {
      for (const e of await api("GET", "/exercises")) {
        const o = document.createElement("option");
        o.value = e.name;
        o.textContent = e.name;
        select.appendChild(o);
      }
    } catch (e) {
      notice(e.message, "bad");
    }
  }

  async function prescribe(event) {
    event.preventDefault();
    const f = $("prescribe").elements;
    const cx = numberOrNull(f.cx);
    const cy = numberOrNull(f.cy);
    const body = { exercise: f.exercise.value, scale: Number(f.scale.value), repeat: Number(f.repeat.value) };
    if (cx !== null || cy !== null) body.center_mm = [cx, cy];
    const d = numberOrNull(f.duration_s);
    if (d !== null) body.duration_s = d;
    const box = $("refusal");
    try {
      const rx = await api("POST", "/clinic/patients/" + selected + "/prescriptions", body);
      box.hidden = true;
      notice("Prescribed " + rx.exercise + " for the next session, as " + rx.prescribed_by + ".", "good");
      const patient = await api("GET", "/clinic/patients/" + selected);
      showPrescriptions(patient.prescriptions);
    } catch (e) {
      box.textContent = e.message;
      box.hidden = false;
    }
  }

  $("weeks-form").addEventListener("change", loadPatients);
  $("prescribe").addEventListener("submit", prescribe);
  $("prescribe-varone").addEventListener("submit", prescribeVarone);
  status();
  loadLibrary();
  loadPatients();
  // The dashboard follows what devices sync, without a reload.
  setInterval(() => {
    status();
    loadPatients();
  }, 30000);
})();
