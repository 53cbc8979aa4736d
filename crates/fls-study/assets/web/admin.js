// The admin page: progress, new studies, video uploads. Authenticated by the cookie set at sign-in.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  async function refresh() {
    const res = await fetch("/api/admin/progress");
    if (res.status === 401) { location.href = "/admin"; return; }
    const { progress: p, config } = await res.json();
    $("study-name").textContent = `· study ${p.study_id}: ${p.name}`;
    $("summary").textContent = `${p.participants} participants, ${p.completed} completed, ${p.responses} responses stored.`;
    const body = $("by-seq"); body.textContent = "";
    for (const [seq, n, done] of p.by_sequence) {
      const tr = document.createElement("tr");
      for (const v of [seq, n, done]) { const td = document.createElement("td"); td.textContent = String(v); tr.appendChild(td); }
      body.appendChild(tr);
    }
    if (!$("config").dataset.touched) {
      $("config").value = JSON.stringify(config, null, 2);
    }
  }
  $("config").addEventListener("input", () => { $("config").dataset.touched = "1"; });
  $("create").addEventListener("click", async () => {
    $("create-error").textContent = "";
    let body;
    try { body = JSON.parse($("config").value); } catch (e) { $("create-error").textContent = `Not valid JSON: ${e.message}`; return; }
    if ($("design").value) body.design = $("design").value;
    const res = await fetch("/api/admin/studies", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const data = await res.json().catch(() => ({}));
    if (res.status === 201) { delete $("config").dataset.touched; $("create-error").textContent = ""; await refresh(); alert(`Study ${data.id} created; new participants take it.`); }
    else $("create-error").textContent = data.error || `HTTP ${res.status}`;
  });
  $("upload").addEventListener("click", async () => {
    const f = $("video-file").files[0];
    if (!f) return;
    const res = await fetch(`/api/admin/assets?name=${encodeURIComponent(f.name)}`, { method: "POST", headers: { "Content-Type": f.type }, body: f });
    const data = await res.json().catch(() => ({}));
    $("upload-result").textContent = res.status === 201 ? `Uploaded as asset ${data.id}: use ${JSON.stringify(data.stimulus)} in "stimuli".` : (data.error || `HTTP ${res.status}`);
  });
  refresh();
  setInterval(refresh, 5000);
})();
