// The participant page of `fls study serve`: consent → one screen per letter → thank you.
// All state lives on the server; the participant id is kept in localStorage so a reload resumes.
"use strict";
(function () {
  const KEY = "fls-study-participant";
  const $ = (id) => document.getElementById(id);
  const screens = ["loading", "consent", "trial", "thanks"];
  let participant = null;   // {id, sequence, position, done}
  let current = null;       // the presentation being shown
  let stopAnimation = () => {};
  let busy = false;

  function show(name) {
    for (const s of screens) $(s).hidden = s !== name;
  }

  async function api(method, path, body) {
    const res = await fetch(path, {
      method,
      headers: body === undefined ? {} : { "Content-Type": "application/json" },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    let data = null;
    try { data = await res.json(); } catch (e) { data = null; }
    return { status: res.status, data };
  }

  // The header shows a progress bar (the item count is beside the question).
  function setProgress() {
    const bar = $("progress");
    if (!participant) { bar.style.setProperty("--done", "0"); bar.hidden = true; return; }
    const n = participant.sequence.length;
    bar.hidden = false;
    bar.style.setProperty("--done", String(Math.min(participant.position, n) / n));
    bar.setAttribute("aria-label", `${Math.min(participant.position, n)} of ${n} items answered`);
  }

  function startKey() { return `${KEY}-start-${participant.id}-${participant.position}`; }

  async function showTrial() {
    if (participant.done) { finish(); return; }
    setProgress();
    $("error").textContent = "";
    $("answer").value = "";
    for (const r of document.querySelectorAll("input[name=confidence]")) r.checked = false;
    updateNext();
    const { status, data } = await api("POST", `/api/participants/${participant.id}/presentations`, { position: participant.position });
    if (status !== 200) { await resync(data); return; }
    current = data;
    $("question").textContent = data.question;
    $("item-count").textContent = `Item ${data.position + 1} of ${data.total}`;
    show("trial");
    stopAnimation();
    stopAnimation = startStimulus(data.stimulus, data.trail_s);
    $("answer").focus();
  }

  // The time of the first frame of this letter's animation, kept across reloads.
  function markStart() {
    const k = startKey();
    if (!localStorage.getItem(k)) localStorage.setItem(k, String(Date.now()));
  }

  function startStimulus(stim, trailS) {
    const canvas = $("canvas"), video = $("video");
    if (stim.kind === "video") {
      canvas.hidden = true; video.hidden = false;
      video.src = stim.url;
      video.addEventListener("playing", markStart, { once: true });
      video.play().catch(() => {});
      return () => { video.pause(); video.removeAttribute("src"); video.load(); };
    }
    video.hidden = true; canvas.hidden = false;
    return animatePaths(canvas, stim.kind === "paths" ? stim.paths : [stim], trailS);
  }

  // Draws the lights' paths in real time on a dark canvas (one path per FLS, all on one clock):
  // samples at their true times, a fading trail of `trailS` seconds (the whole pass when null),
  // looping every `duration_s` of the longest.
  function animatePaths(canvas, paths, trailS) {
    const ctx = canvas.getContext("2d");
    const dpr = window.devicePixelRatio || 1;
    const rect = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(rect.width * dpr));
    canvas.height = Math.max(1, Math.round(rect.height * dpr));
    let minX = Infinity, maxX = -Infinity, minZ = Infinity, maxZ = -Infinity, duration = 0;
    for (const p of paths) {
      for (let i = 0; i < p.t_s.length; i++) {
        minX = Math.min(minX, p.x_m[i]); maxX = Math.max(maxX, p.x_m[i]);
        minZ = Math.min(minZ, p.z_m[i]); maxZ = Math.max(maxZ, p.z_m[i]);
      }
      duration = Math.max(duration, p.duration_s);
    }
    const w = canvas.width, h = canvas.height, margin = 0.14;
    const scale = Math.min(w * (1 - 2 * margin) / Math.max(maxX - minX, 1e-6), h * (1 - 2 * margin) / Math.max(maxZ - minZ, 1e-6));
    const cx = w / 2 - scale * (minX + maxX) / 2, cz = h / 2 + scale * (minZ + maxZ) / 2;
    const lineW = Math.max(2, 4 * dpr);
    let raf = 0, t0 = null;
    function indexAt(p, t) {        // last sample with t_s <= t
      let lo = 0, hi = p.t_s.length - 1;
      while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (p.t_s[mid] <= t) lo = mid; else hi = mid - 1; }
      return lo;
    }
    function drawPath(p, t) {
      const X = (i) => cx + scale * p.x_m[i], Y = (i) => cz - scale * p.z_m[i];
      const k = indexAt(p, t);
      const from = trailS == null ? 0 : indexAt(p, Math.max(0, t - trailS));
      ctx.shadowColor = "rgba(255, 236, 200, 0.9)"; ctx.shadowBlur = 10 * dpr;
      for (let i = Math.max(from, 1); i <= k; i++) {
        if (!p.lit[i] || !p.lit[i - 1]) continue;
        const age = t - p.t_s[i];
        const a = trailS == null ? 0.85 : Math.max(0, 1 - age / trailS) * 0.9;
        ctx.strokeStyle = `rgba(255, 244, 220, ${a.toFixed(3)})`;
        ctx.beginPath(); ctx.moveTo(X(i - 1), Y(i - 1)); ctx.lineTo(X(i), Y(i)); ctx.stroke();
      }
      // A light that has ended its path is dark until the loop starts again.
      if (p.lit[k] && t <= p.duration_s) {
        ctx.shadowBlur = 24 * dpr; ctx.fillStyle = "#fffaf0";
        ctx.beginPath(); ctx.arc(X(k), Y(k), lineW * 1.4, 0, 2 * Math.PI); ctx.fill();
      }
      ctx.shadowBlur = 0;
    }
    function frame(now) {
      if (t0 === null) { t0 = now; markStart(); }
      const t = ((now - t0) / 1000) % duration;
      ctx.fillStyle = "#05070a"; ctx.fillRect(0, 0, w, h);
      ctx.lineCap = "round"; ctx.lineJoin = "round"; ctx.lineWidth = lineW;
      for (const p of paths) drawPath(p, t);
      raf = requestAnimationFrame(frame);
    }
    raf = requestAnimationFrame(frame);
    return () => cancelAnimationFrame(raf);
  }

  function confidence() {
    const r = document.querySelector("input[name=confidence]:checked");
    return r ? Number(r.value) : null;
  }

  function updateNext() {
    $("next").disabled = busy || $("answer").value.trim() === "" || confidence() === null;
  }

  async function submit() {
    if (busy || !current) return;
    busy = true; updateNext();
    const started = Number(localStorage.getItem(startKey()) || Date.now());
    const body = {
      letter: current.letter, position: current.position, answer: $("answer").value,
      confidence: confidence(), duration_ms: Math.max(0, Date.now() - started),
    };
    const { status, data } = await api("POST", `/api/participants/${participant.id}/responses`, body);
    busy = false;
    if (status === 201) {
      localStorage.removeItem(startKey());
      participant = data;
      stopAnimation();
      await showTrial();
    } else if (status === 409 || status === 404) {
      await resync(data);
    } else {
      $("error").textContent = (data && data.error) || `The answer could not be saved (HTTP ${status}). Please try again.`;
      updateNext();
    }
  }

  // The server knows best: reload the participant's state and continue from there.
  async function resync(data) {
    const { status, data: p } = await api("GET", `/api/participants/${participant.id}`);
    if (status === 200) { participant = p; await showTrial(); return; }
    localStorage.removeItem(KEY);
    participant = null;
    $("error").textContent = (data && data.error) || "";
    show("consent");
  }

  function finish() {
    stopAnimation();
    setProgress();
    show("thanks");
  }

  async function begin() {
    $("start").disabled = true;
    const { status, data } = await api("POST", "/api/participants", {});
    if (status !== 201) { $("start").disabled = false; alert("The study could not be started. Please ask the experimenter."); return; }
    participant = { ...data, done: false };
    localStorage.setItem(KEY, participant.id);
    await showTrial();
  }

  async function init() {
    // Stay on this page: the browser's Back button does not leave or rewind the study.
    history.pushState(null, "", location.href);
    window.addEventListener("popstate", () => history.pushState(null, "", location.href));
    $("consent-check").addEventListener("change", (e) => { $("start").disabled = !e.target.checked; });
    $("start").addEventListener("click", begin);
    $("answer").addEventListener("input", updateNext);
    for (const r of document.querySelectorAll("input[name=confidence]")) r.addEventListener("change", updateNext);
    $("next").addEventListener("click", submit);
    $("answer").addEventListener("keydown", (e) => { if (e.key === "Enter") { e.preventDefault(); if (!$("next").disabled) submit(); } });
    const info = await api("GET", "/api/study");
    if (info.status === 200) {
      $("consent-text").textContent = info.data.consent_text;
      document.title = "Perception study";
    }
    const id = localStorage.getItem(KEY);
    if (id) {
      const { status, data } = await api("GET", `/api/participants/${id}`);
      if (status === 200) { participant = data; if (data.done) finish(); else await showTrial(); return; }
      localStorage.removeItem(KEY);
    }
    show("consent");
  }

  init();
})();
