// What both pages share: the API (its session cookie), the live channel, the emergency stop on
// screen and on the keyboard, and the colours (Okabe-Ito: told apart with every common
// colour-vision deficiency).
"use strict";

const Nurse = (() => {
  // The page holds no token: the address `nurse-ctl ui` printed carried a one-time code, which
  // the server exchanged for an HttpOnly session cookie (no script reads it) before it sent the
  // browser here. Every request and the live channel carry that cookie by themselves.

  const colours = {
    target: "#F0E442", // yellow
    hand: "#56B4E9", // sky blue
    path: "#999999",
    good: "#009E73", // bluish green
    warn: "#E69F00", // orange
    stop: "#D55E00", // vermillion
    blue: "#0072B2",
  };

  /** A request to the API; resolves to the parsed JSON, rejects with the one-line reason. */
  async function api(method, path, body) {
    const headers = {};
    if (body !== undefined) headers["Content-Type"] = "application/json";
    const response = await fetch("/api" + path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await response.text();
    let doc = null;
    try {
      doc = text ? JSON.parse(text) : null;
    } catch (_) {
      doc = { error: text };
    }
    if (!response.ok) {
      if (response.status === 401 && path !== "/login") signIn();
      const error = new Error((doc && doc.error) || response.statusText);
      error.status = response.status;
      error.limit = doc && doc.limit;
      throw error;
    }
    return doc;
  }

  /** Asks for the token once this browser's session has ended (or it never had one). */
  function signIn() {
    if (document.getElementById("sign-in")) return;
    const form = document.createElement("form");
    form.id = "sign-in";
    form.className = "sign-in";
    const label = document.createElement("label");
    label.textContent = "Signed out. Open an address nurse-ctl ui printed, or paste its token: ";
    const input = document.createElement("input");
    input.type = "password";
    input.autocomplete = "off";
    label.appendChild(input);
    const button = document.createElement("button");
    button.type = "submit";
    button.textContent = "Sign in";
    form.append(label, button);
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      try {
        await api("POST", "/login", { token: input.value.trim() });
        location.reload();
      } catch (err) {
        label.firstChild.textContent = err.message + " ";
      }
    });
    document.body.prepend(form);
  }

  /** A link to another page of the interface (the session cookie goes with it). */
  function link(page) {
    return page;
  }

  // The live channel the page holds: the emergency stop goes over it too (no new connection).
  let liveSocket = null;
  // Who waits for the server's answer to a stop sent over it.
  let stopAnswered = [];

  /**
   * The live channel: calls onEvent(event) for each JSON event and onConnection(bool) when it
   * opens or closes; reconnects by itself.
   */
  function live(onEvent, onConnection) {
    let socket = null;
    function open() {
      const scheme = location.protocol === "https:" ? "wss:" : "ws:";
      socket = new WebSocket(scheme + "//" + location.host + "/api/live");
      liveSocket = socket;
      socket.onopen = () => onConnection(true);
      let answered_ms = 0;
      socket.onmessage = (m) => {
        const received_ms = Date.now();
        // Answer a few times a second: a run stops when no page has answered for 2 s.
        if (received_ms - answered_ms >= ALIVE_EVERY_MS && socket.readyState === WebSocket.OPEN) {
          answered_ms = received_ms;
          socket.send('{"type":"alive"}');
        }
        let event;
        try {
          event = JSON.parse(m.data);
        } catch (_) {
          return;
        }
        event.received_ms = received_ms;
        if (event.type === "stop_answer") {
          const waiting = stopAnswered;
          stopAnswered = [];
          for (const done of waiting) done(event);
          return;
        }
        onEvent(event);
      };
      socket.onclose = () => {
        onConnection(false);
        setTimeout(open, 500);
      };
    }
    open();
    return { close: () => socket && socket.close() };
  }

  let running = false;
  // How often a page tells the server it is alive while samples come, ms.
  const ALIVE_EVERY_MS = 250;

  // How long a stop may go unconfirmed before the page says so loudly, ms.
  const STOP_CONFIRM_MS = 1000;

  /** The banner that says the stop was not confirmed (`text`), or none (null). */
  function stopAlarm(text) {
    let alarm = document.getElementById("stop-alarm");
    if (text === null) {
      if (alarm) alarm.remove();
      return;
    }
    if (!alarm) {
      // When the page raised it (the browser test measures the bound from the press).
      window.nurseStopAlarm = Date.now();
      alarm = document.createElement("div");
      alarm.id = "stop-alarm";
      alarm.className = "stop-alarm";
      alarm.setAttribute("role", "alert");
      document.body.appendChild(alarm);
    }
    alarm.textContent = text;
  }

  /**
   * Presses the emergency stop over both ways to the server at once: the live channel the page
   * holds (no new connection to wait for) and a request of its own. Says in `status` (an
   * element) when the server confirmed it, and loudly when neither did within STOP_CONFIRM_MS.
   */
  async function emergencyStop(status) {
    // When it was pressed (the browser test measures the stop from here).
    window.nurseStopPressed = Date.now();
    let confirmed = false;
    const failures = [];
    const confirm = () => {
      if (confirmed) return;
      confirmed = true;
      window.nurseStopAnswered = Date.now();
      stopAlarm(null);
      if (status) status.textContent = "Emergency stop pressed: the arm stops smoothly, motors off.";
    };
    const failed = (why) => {
      failures.push(why);
      if (!confirmed && status) status.textContent = "EMERGENCY STOP FAILED: " + why + " Use the hardware stop.";
    };
    if (liveSocket && liveSocket.readyState === WebSocket.OPEN) {
      stopAnswered.push((e) => (e.answer ? confirm() : failed(e.error)));
      liveSocket.send('{"type":"stop"}');
    }
    const timer = setTimeout(() => {
      if (confirmed) return;
      const why = failures.length ? failures.join("; ") : "no answer from the server";
      stopAlarm("EMERGENCY STOP NOT CONFIRMED within " + STOP_CONFIRM_MS / 1000 + " s (" + why + "): USE THE HARDWARE EMERGENCY STOP");
    }, STOP_CONFIRM_MS);
    try {
      await api("POST", "/stop");
      confirm();
    } catch (e) {
      failed(e.message);
    }
    if (confirmed) clearTimeout(timer);
  }

  /**
   * Wires `button` and the keyboard to the emergency stop: Escape always; Space too, except
   * while typing in a field when no run is under way.
   */
  function wireStop(button, status) {
    button.addEventListener("click", () => emergencyStop(status));
    document.addEventListener("keydown", (e) => {
      const typing = ["INPUT", "TEXTAREA", "SELECT"].includes(document.activeElement && document.activeElement.tagName);
      if (e.key === "Escape" || (e.key === " " && (running || !typing))) {
        e.preventDefault();
        emergencyStop(status);
      }
    });
  }

  /** Tells the keyboard handler whether a run is under way. */
  function setRunning(value) {
    running = value;
  }

  /**
   * A mapping from table millimetres to canvas pixels that fits `box` (x_min, x_max, y_min,
   * y_max in mm) into a canvas of `width` x `height` px with `margin` px, keeping the scale
   * equal in both directions. `patientSide`: as the patient sees the table (the patient's right
   * is -x, away from the patient is up); otherwise as the drawings of the docs (x right, y up).
   */
  function view(box, width, height, margin, patientSide) {
    const mmWide = box.x_max - box.x_min;
    const mmHigh = box.y_max - box.y_min;
    const scale = Math.min((width - 2 * margin) / mmWide, (height - 2 * margin) / mmHigh);
    const cx = (box.x_min + box.x_max) / 2;
    const cy = (box.y_min + box.y_max) / 2;
    const sx = patientSide ? -scale : scale;
    const sy = patientSide ? scale : -scale;
    return {
      scale_px_per_mm: scale,
      // px = width/2 + sx (x - cx), py = height/2 + sy (y - cy)
      sx,
      sy,
      cx,
      cy,
      width,
      height,
      toPx: (p) => [width / 2 + sx * (p[0] - cx), height / 2 + sy * (p[1] - cy)],
    };
  }

  /** The bounding box of points [[x, y], ...], grown by `pad` mm. */
  function bounds(points, pad) {
    const box = { x_min: Infinity, x_max: -Infinity, y_min: Infinity, y_max: -Infinity };
    for (const [x, y] of points) {
      box.x_min = Math.min(box.x_min, x);
      box.x_max = Math.max(box.x_max, x);
      box.y_min = Math.min(box.y_min, y);
      box.y_max = Math.max(box.y_max, y);
    }
    box.x_min -= pad;
    box.x_max += pad;
    box.y_min -= pad;
    box.y_max += pad;
    return box;
  }

  /** Sizes a canvas's drawing buffer to its size on screen; returns the 2D context. */
  function fit(canvas) {
    const rect = canvas.getBoundingClientRect();
    const w = Math.max(1, Math.round(rect.width));
    const h = Math.max(1, Math.round(rect.height));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    return canvas.getContext("2d");
  }

  /** Strokes the polyline through `points` (mm) in `v`. */
  function polyline(ctx, v, points) {
    ctx.beginPath();
    points.forEach((p, i) => {
      const [x, y] = v.toPx(p);
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    ctx.stroke();
  }

  // ---- the therapist pages' helpers ----
  /** Says `text` in the page's notice line (`kind`: good or bad). */
  function notice(text, kind) {
    const n = document.getElementById("notice");
    n.textContent = text;
    n.className = "notice " + (kind || "");
  }
  function cell(row, text) {
    const td = document.createElement("td");
    td.textContent = text;
    row.appendChild(td);
    return td;
  }
  function fixed(v, digits) {
    return v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(digits);
  }
  function facts(dl, pairs) {
    dl.replaceChildren();
    for (const [key, value, id] of pairs) {
      const dt = document.createElement("dt");
      dt.textContent = key;
      const dd = document.createElement("dd");
      dd.textContent = value;
      if (id) dd.id = id;
      dl.append(dt, dd);
    }
  }
  function numberOrNull(input) {
    return input.value.trim() === "" ? null : Number(input.value);
  }

  /**
   * A progress chart on `canvas`: each of `series` ({values, colour, square or triangle}) over the
   * sessions, `labels` the first and last sessions' names.
   */
  function chart(canvas, series, labels) {
    const ctx = Nurse.fit(canvas);
    const w = canvas.width;
    const h = canvas.height;
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, w, h);
    const all = series.flatMap((s) => s.values.filter((v) => v !== null && Number.isFinite(v)));
    ctx.fillStyle = "#333";
    ctx.font = "12px sans-serif";
    if (all.length === 0) {
      ctx.fillText("no completed sessions yet", 10, h / 2);
      return;
    }
    let lo = Math.min(...all);
    let hi = Math.max(...all);
    if (hi - lo < Math.max(1e-9, 0.02 * Math.abs(hi))) {
      // One value (or all alike): a band around it, so that the point sits in the middle.
      const mid = (hi + lo) / 2;
      const pad = Math.max(0.1 * Math.abs(mid), 0.5);
      lo = mid - pad;
      hi = mid + pad;
    }
    const left = 44;
    const n = Math.max(...series.map((s) => s.values.length));
    const x = (i) => left + ((w - left - 10) * (n === 1 ? 0.5 : i / (n - 1)));
    const y = (v) => h - 20 - ((h - 30) * (v - lo)) / (hi - lo);
    ctx.strokeStyle = "#ccc";
    ctx.beginPath();
    ctx.moveTo(left, 10);
    ctx.lineTo(left, h - 20);
    ctx.lineTo(w - 10, h - 20);
    ctx.stroke();
    ctx.fillText(hi.toPrecision(3), 2, 14);
    ctx.fillText(lo.toPrecision(3), 2, h - 20);
    ctx.fillText(labels[0] || "", left, h - 4);
    ctx.fillText(labels[labels.length - 1] || "", w - 60, h - 4);
    for (const s of series) {
      ctx.strokeStyle = s.colour;
      ctx.fillStyle = s.colour;
      ctx.lineWidth = 2;
      ctx.beginPath();
      s.values.forEach((v, i) => {
        if (v === null) return;
        if (i === 0) ctx.moveTo(x(i), y(v));
        else ctx.lineTo(x(i), y(v));
      });
      ctx.stroke();
      s.values.forEach((v, i) => {
        if (v === null) return;
        // Squares, triangles and circles: the series differ in shape as well as colour.
        if (s.square) ctx.fillRect(x(i) - 4, y(v) - 4, 8, 8);
        else if (s.triangle) {
          ctx.beginPath();
          ctx.moveTo(x(i), y(v) - 5);
          ctx.lineTo(x(i) + 5, y(v) + 4);
          ctx.lineTo(x(i) - 5, y(v) + 4);
          ctx.closePath();
          ctx.fill();
        } else {
          ctx.beginPath();
          ctx.arc(x(i), y(v), 4, 0, 2 * Math.PI);
          ctx.fill();
        }
      });
    }
  }

  return {
    api, link, live, wireStop, setRunning, emergencyStop, view, bounds, fit, polyline, colours,
    notice, cell, fixed, facts, numberOrNull, chart,
  };
})();
