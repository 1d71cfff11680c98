// The patient's view: the path, the target moving along it, the hand with a short trail, the
// repetition and the score (share of the exercise's samples within the tolerance of the target).
"use strict";

(() => {
  const canvas = document.getElementById("view");
  const message = document.getElementById("message");
  const repetition = document.getElementById("repetition");
  const score = document.getElementById("score");
  const own = document.getElementById("own");
  const ownFigure = document.getElementById("own-figure");
  const gauge = document.getElementById("wrist-gauge");
  const gaugeCanvas = document.getElementById("wrist-view");
  const wristJoint = document.getElementById("wrist-joint");
  const wristAngle = document.getElementById("wrist-angle");
  const wristTarget = document.getElementById("wrist-target");
  const params = new URLSearchParams(location.search);
  // Within this distance of the target counts as on target, mm.
  const toleranceMm = Number(params.get("tolerance_mm")) || 10;
  const TRAIL = 40; // samples: 0.8 s at 50 Hz

  const state = {
    run: null,
    latest: null,
    trail: [],
    inside: 0,
    counted: 0,
    drawnSeq: -1,
    seq: 0,
  };
  // What was drawn, for the browser test and for measuring the delay: one entry per frame
  // with a new sample.
  const record = { frames: [], samples: 0, view: null, latencies_ms: [], exercise_received_ms: [] };
  window.nurseRecord = record;

  Nurse.wireStop(document.getElementById("stop"), message);
  document.getElementById("fullscreen").addEventListener("click", () => {
    if (document.fullscreenElement) document.exitFullscreen();
    else document.documentElement.requestFullscreen().catch(() => {});
  });

  function resetRun(run) {
    state.run = run;
    state.trail = [];
    state.inside = 0;
    state.counted = 0;
    state.latest = null;
    repetition.textContent = run ? "0 / " + run.repetitions : "–";
    gauge.hidden = true;
    score.textContent = "–";
    ownFigure.hidden = true;
  }

  /** How much of an assisted exercise's movement was the patient's own: a plain percentage,
   * and a colour that needs no reading (green most of it, yellow part, blue a little: never
   * red, a little is still their own). */
  function showOwn(assist) {
    if (!assist || !Number.isFinite(assist.patient_work_share)) return;
    const pct = Math.round(100 * assist.patient_work_share);
    own.textContent = pct + " %";
    ownFigure.dataset.share = pct >= 60 ? "most" : pct >= 30 ? "part" : "little";
    ownFigure.hidden = false;
  }

  function onEvent(e) {
    if (e.type === "state") {
      if (e.state === "running" && e.run) {
        resetRun(e.run);
        message.textContent = "Follow the yellow target";
        Nurse.setRunning(true);
      }
    } else if (e.type === "started") {
      resetRun(e);
      message.textContent = "Get ready: the arm moves to the start";
      Nurse.setRunning(true);
    } else if (e.type === "sample") {
      record.samples += 1;
      record.latencies_ms.push(e.received_ms - e.wall_ms);
      if (record.latencies_ms.length > 5000) record.latencies_ms.shift();
      state.latest = e;
      state.seq += 1;
      state.trail.push(e.measured_mm);
      if (state.trail.length > TRAIL) state.trail.shift();
      if (e.phase === "exercise") {
        record.exercise_received_ms.push(e.received_ms);
        if (record.exercise_received_ms.length > 20000) record.exercise_received_ms.shift();
        const dx = e.measured_mm[0] - e.target_mm[0];
        const dy = e.measured_mm[1] - e.target_mm[1];
        state.counted += 1;
        if (Math.hypot(dx, dy) <= toleranceMm) state.inside += 1;
        if (message.dataset.phase !== "exercise") {
          message.textContent = "Follow the yellow target";
        }
      }
      message.dataset.phase = e.phase;
      if (state.run) {
        repetition.textContent = e.repetition + " / " + state.run.repetitions;
      }
      if (e.wrist) showWrist(e.wrist);
      if (state.counted > 0) {
        score.textContent = Math.round((100 * state.inside) / state.counted) + " %";
      }
    } else if (e.type === "stop_pressed") {
      message.textContent = "Stopping";
    } else if (e.type === "ended") {
      Nurse.setRunning(false);
      const r = e.result || {};
      message.dataset.phase = "";
      showOwn(r.assist);
      if (r.stopped === "completed") message.textContent = "Well done! Exercise complete.";
      else if (r.stopped === "estop") message.textContent = "Stopped. The arm is at rest.";
      else message.textContent = "Stopped: " + (r.reason || r.error || "see the therapist");
    }
  }

  /** The exercised wrist joint in a 5-DoF session: its angle and its target, in whole degrees. */
  function showWrist(w) {
    const i = ["pronosupination", "deviation", "flexion"].indexOf(w.joint);
    const name = w.joint.charAt(0).toUpperCase() + w.joint.slice(1);
    if (wristJoint.textContent !== name) wristJoint.textContent = name;
    wristAngle.textContent = Math.round(w.angles_deg[i]) + "°";
    wristTarget.textContent = Math.round(w.prescribed_deg) + "°";
    gauge.hidden = false;
  }

  /** The wrist's gauge beside the plane: a vertical scale of +/-45 deg, the target a yellow
   * ring, the wrist a sky-blue disc with a white rim (shape as well as colour, as on the plane). */
  function drawGauge(w) {
    const ctx = Nurse.fit(gaugeCanvas);
    const W = gaugeCanvas.width;
    const H = gaugeCanvas.height;
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, W, H);
    const span = 45;
    const top = 30;
    const bottom = H - 30;
    const y = (deg) => bottom - ((bottom - top) * (Math.max(-span, Math.min(span, deg)) + span)) / (2 * span);
    const x = W / 2;
    ctx.strokeStyle = "#555";
    ctx.lineWidth = 14;
    ctx.lineCap = "round";
    ctx.beginPath();
    ctx.moveTo(x, y(-span));
    ctx.lineTo(x, y(span));
    ctx.stroke();
    ctx.fillStyle = "#ccc";
    ctx.font = "bold " + Math.max(14, Math.round(W / 9)) + "px sans-serif";
    ctx.textAlign = "right";
    const r = Math.max(16, Math.min(W / 6, 30));
    for (let d = -span; d <= span; d += 15) {
      ctx.fillRect(x - 22, y(d) - 1.5, 44, 3);
      ctx.fillText(d + "°", x - r - 16, y(d) + 6);
    }
    const i = ["pronosupination", "deviation", "flexion"].indexOf(w.joint);
    ctx.lineWidth = 8;
    ctx.strokeStyle = Nurse.colours.target;
    ctx.beginPath();
    ctx.arc(x, y(w.prescribed_deg), r + 6, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.fillStyle = Nurse.colours.hand;
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 4;
    ctx.beginPath();
    ctx.arc(x, y(w.angles_deg[i]), r - 4, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
  }

  Nurse.live(onEvent, (up) => {
    document.body.classList.toggle("offline", !up);
    if (!up) message.textContent = "Connection lost: reconnecting";
  });

  // What the canvas shows, to redraw only when it changes.
  let shown = "";

  function draw() {
    requestAnimationFrame(draw);
    const rect = canvas.getBoundingClientRect();
    const key = [state.seq, state.run && state.run.session, Math.round(rect.width), Math.round(rect.height)].join();
    if (key === shown) return;
    shown = key;
    const ctx = Nurse.fit(canvas);
    const w = canvas.width;
    const h = canvas.height;
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, w, h);
    const run = state.run;
    if (run && run.path_mm.length > 1) {
      const v = Nurse.view(Nurse.bounds(run.path_mm, 40), w, h, 30, true);
      record.view = { sx: v.sx, sy: v.sy, cx: v.cx, cy: v.cy, width: w, height: h };
      ctx.lineWidth = 6;
      ctx.lineJoin = "round";
      ctx.strokeStyle = "#555";
      Nurse.polyline(ctx, v, run.path_mm);
      const s = state.latest;
      if (s) {
        // The trail: fading dots of the hand's last positions.
        state.trail.forEach((p, i) => {
          const [x, y] = v.toPx(p);
          ctx.globalAlpha = (i + 1) / state.trail.length * 0.6;
          ctx.fillStyle = Nurse.colours.hand;
          ctx.beginPath();
          ctx.arc(x, y, 8, 0, 2 * Math.PI);
          ctx.fill();
        });
        ctx.globalAlpha = 1;
        // The target: a thick ring the hand should sit in (shape as well as colour).
        const [tx, ty] = v.toPx(s.target_mm);
        const ring = Math.max(18, toleranceMm * v.scale_px_per_mm);
        ctx.lineWidth = 8;
        ctx.strokeStyle = Nurse.colours.target;
        ctx.beginPath();
        ctx.arc(tx, ty, ring, 0, 2 * Math.PI);
        ctx.stroke();
        // The hand: a filled disc with a white rim.
        const [hx, hy] = v.toPx(s.measured_mm);
        ctx.fillStyle = Nurse.colours.hand;
        ctx.strokeStyle = "#fff";
        ctx.lineWidth = 4;
        ctx.beginPath();
        ctx.arc(hx, hy, 14, 0, 2 * Math.PI);
        ctx.fill();
        ctx.stroke();
        if (s.wrist && !gauge.hidden) drawGauge(s.wrist);
        if (state.drawnSeq !== state.seq) {
          state.drawnSeq = state.seq;
          record.frames.push({ t_s: s.t_s, phase: s.phase, hand_px: [hx, hy], drawn_ms: Date.now() });
          if (record.frames.length > 20000) record.frames.shift();
        }
      }
    }
  }
  requestAnimationFrame(draw);
  document.addEventListener("keydown", (e) => {
    if (e.key === "f" || e.key === "F") document.getElementById("fullscreen").click();
  });
})();
