//! A crowd of participants on a study server, over loopback HTTP: the load test
//! (`examples/03_crowd.rs`, on the real `fls` binary) and its small version in CI (`tests/crowd.rs`).
//!
//! Each participant is its own HTTP client (one connection, as one browser) and goes through the
//! whole flow: create, then per letter think, ask for the letter (`presentations`), look at it,
//! answer. One answer of every fourth participant is a spreadsheet formula. When the plan says so,
//! the server process is SIGKILLed once half the answers are acknowledged and started again on the
//! same database and port; participants whose request failed retry (bounded) and resynchronise from
//! `GET /api/participants/ID`, as the participant page does. A researcher may fetch the admin
//! progress, CSV, raw JSON and analysis at a fixed interval meanwhile. [`verify`] then checks that
//! every acknowledged answer is stored as sent, that nothing stored was altered, and that no CSV
//! cell starts a formula.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::Child;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

/// The admin token the crowd's server is started with.
pub const TOKEN: &str = "crowd-admin-token";

/// Answers a spreadsheet would run (OWASP "CSV injection"); every fourth participant types one.
pub const FORMULAS: [&str; 8] =
    ["=HYPERLINK(\"http://x\",\"y\")", "+1", "-2+3", "@SUM(A1)", "=1+1", "=cmd|' /C calc'!A0", "-", "\t=1"];

/// The admin routes a researcher watching the study fetches at each refresh.
pub const ADMIN_ROUTES: [&str; 4] = [
    "/api/admin/progress",
    "/api/admin/responses.csv",
    "/api/admin/responses.json",
    "/api/admin/analysis.json",
];

/// How many participants, how fast, and what happens around them.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Participants, all started at once.
    pub participants: usize,
    /// Think time before asking for the next letter, ms (uniform in the range).
    pub think_ms: (u64, u64),
    /// Time between the letter arriving and the answer being sent, ms (uniform in the range).
    pub look_ms: (u64, u64),
    /// The admin routes ([`ADMIN_ROUTES`]) fetched at this interval while the crowd runs; `None`
    /// for none.
    pub admin_every: Option<Duration>,
    /// SIGKILL the server once half the answers are acknowledged, and start it again.
    pub kill_at_half: bool,
    /// Everything (kill and restart included) must be over by then; participants stop at it.
    pub deadline: Duration,
    /// Seeds the participants' answers and timing.
    pub seed: u64,
}

/// The study server as a child process on a fixed loopback port (so that a restart is where the
/// participants left it).
pub struct Server {
    launch: Box<dyn Fn(u16) -> Child + Send>,
    /// The loopback port.
    pub port: u16,
    child: Option<Child>,
}

/// A loopback port free at the time of asking.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

impl Server {
    /// Starts the server with `launch(port)` and waits until it accepts connections.
    pub fn start(launch: impl Fn(u16) -> Child + Send + 'static) -> Self {
        let mut s = Server { launch: Box::new(launch), port: free_port(), child: None };
        s.spawn_ready(Duration::from_secs(30));
        s
    }

    /// `http://127.0.0.1:PORT`.
    pub fn base(&self) -> String {
        format!("http://127.0.0.1:{}", self.port)
    }

    /// Spawns the server until one accepts connections on the port (a process that exits, e.g.
    /// because the port is not free yet, is spawned again); returns how long it took.
    fn spawn_ready(&mut self, timeout: Duration) -> Duration {
        let t0 = Instant::now();
        let addr = SocketAddr::from(([127, 0, 0, 1], self.port));
        while t0.elapsed() < timeout {
            let mut child = (self.launch)(self.port);
            while t0.elapsed() < timeout && child.try_wait().unwrap().is_none() {
                if TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_ok() {
                    self.child = Some(child);
                    return t0.elapsed();
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = child.kill();
            let _ = child.wait();
            std::thread::sleep(Duration::from_millis(200));
        }
        panic!("the study server did not start on port {} in {timeout:?}", self.port);
    }

    /// SIGKILLs the server (the process this started) and starts it again on the same port;
    /// returns how long it was away.
    pub fn kill_and_restart(&mut self) -> Duration {
        let t0 = Instant::now();
        if let Some(mut c) = self.child.take() {
            c.kill().unwrap(); // SIGKILL on Unix
            c.wait().unwrap();
        }
        self.spawn_ready(Duration::from_secs(30));
        t0.elapsed()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// What a crowd did.
#[derive(Debug, Default)]
pub struct Outcome {
    /// The participants created: id → sequence.
    pub participants: BTreeMap<String, String>,
    /// Every answer sent, acknowledged or not: (participant, position) → answer.
    pub sent: BTreeMap<(String, usize), String>,
    /// Answers acknowledged with 201.
    pub acked: BTreeMap<(String, usize), String>,
    /// Latency of each answer request that got an HTTP answer, ms.
    pub answer_ms: Vec<f64>,
    /// When each of those was sent and answered, s since the crowd started (as `answer_ms`).
    pub answer_spans: Vec<(f64, f64)>,
    /// When each admin analysis (`analysis.json`) was asked for and answered, s since the start.
    pub analysis_spans: Vec<(f64, f64)>,
    /// Participants who answered every letter.
    pub finished: usize,
    /// Requests sent again after a connection error.
    pub retries: usize,
    /// Anything unexpected (a status the flow does not expect).
    pub problems: Vec<String>,
    /// Acknowledged answers when the server was killed, and how long it was away.
    pub kill: Option<(usize, Duration)>,
    /// When the restarted server was back, s since the start.
    pub back_at_s: Option<f64>,
    /// Per admin route, the latency of each fetch that got an HTTP answer, ms.
    pub admin_ms: BTreeMap<&'static str, Vec<f64>>,
    /// The whole crowd, kill and restart included.
    pub wall: Duration,
}

/// The `q` quantile (0…1) of `xs`, the nearest rank at or above it.
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let i = ((q * v.len() as f64) as usize).min(v.len() - 1);
    v[i]
}

fn uniform_ms(rng: &mut ChaCha8Rng, (lo, hi): (u64, u64)) -> Duration {
    Duration::from_millis(if hi > lo { rng.gen_range(lo..=hi) } else { lo })
}

/// One HTTP request; `Err` when no HTTP answer came (connection refused or cut: the server died).
async fn request(
    c: &reqwest::Client,
    method: reqwest::Method,
    url: &str,
    body: Option<&Value>,
) -> Result<(u16, Value, Duration), reqwest::Error> {
    let t0 = Instant::now();
    let mut rb = c.request(method, url);
    if let Some(b) = body {
        rb = rb.json(b);
    }
    let r = rb.send().await?;
    let status = r.status().as_u16();
    let bytes = r.bytes().await?;
    let dt = t0.elapsed();
    Ok((status, serde_json::from_slice(&bytes).unwrap_or(Value::Null), dt))
}

/// Shared by the participants of one crowd.
struct Shared {
    out: Mutex<Outcome>,
    start: Instant,
    deadline: Instant,
}

impl Shared {
    /// The span from `t0` to now, s since the crowd started.
    fn span(&self, t0: Instant) -> (f64, f64) {
        let s = |t: Instant| t.duration_since(self.start).as_secs_f64();
        (s(t0), s(Instant::now()))
    }

    fn with<T>(&self, f: impl FnOnce(&mut Outcome) -> T) -> T {
        f(&mut self.out.lock().unwrap())
    }

    /// Retries on connection errors (every 100–200 ms, at most 400 times, not past the deadline).
    async fn retrying(
        &self,
        c: &reqwest::Client,
        method: reqwest::Method,
        url: &str,
        body: Option<&Value>,
    ) -> Option<(u16, Value)> {
        for _ in 0..400 {
            if Instant::now() >= self.deadline {
                return None;
            }
            match request(c, method.clone(), url, body).await {
                Ok((s, v, _)) => return Some((s, v)),
                Err(_) => {
                    self.with(|o| o.retries += 1);
                    tokio::time::sleep(Duration::from_millis(100 + fastrand_ms())).await;
                }
            }
        }
        None
    }

    /// The participant's position as the server has it (`usize::MAX` when it cannot be had).
    async fn resync(&self, c: &reqwest::Client, base: &str, id: &str) -> usize {
        match self.retrying(c, reqwest::Method::GET, &format!("{base}/api/participants/{id}"), None).await {
            Some((200, v)) => v["position"].as_u64().map_or(usize::MAX, |p| p as usize),
            _ => usize::MAX,
        }
    }
}

/// 0–99 ms of jitter for retries, from the clock (the retry timing need not be reproducible).
fn fastrand_ms() -> u64 {
    u64::from(
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default().subsec_nanos(),
    ) % 100
}

async fn participant(i: usize, base: String, plan: Plan, shared: Arc<Shared>) {
    let mut rng = ChaCha8Rng::seed_from_u64(plan.seed.wrapping_mul(1_000_003).wrapping_add(i as u64));
    let c = reqwest::Client::builder().timeout(Duration::from_secs(15)).build().unwrap();
    let created = shared
        .retrying(&c, reqwest::Method::POST, &format!("{base}/api/participants"), Some(&json!({})))
        .await;
    let Some((201, p)) = created else {
        shared.with(|o| o.problems.push(format!("participant {i}: create -> {:?}", created.map(|c| c.0))));
        return;
    };
    let id = p["id"].as_str().unwrap_or_default().to_string();
    let seq: Vec<char> = p["sequence"].as_str().unwrap_or_default().chars().collect();
    shared.with(|o| o.participants.insert(id.clone(), seq.iter().collect()));
    let mut pos = p["position"].as_u64().unwrap_or(0) as usize;
    let formula_at = i.is_multiple_of(4).then(|| rng.gen_range(0..seq.len().max(1)));
    let formula = FORMULAS[(i / 4) % FORMULAS.len()];
    while pos < seq.len() && Instant::now() < shared.deadline {
        tokio::time::sleep(uniform_ms(&mut rng, plan.think_ms)).await;
        let url = format!("{base}/api/participants/{id}/presentations");
        match shared.retrying(&c, reqwest::Method::POST, &url, Some(&json!({ "position": pos }))).await {
            None => break,
            Some((200, _)) => {}
            Some((s, v)) => {
                shared.with(|o| o.problems.push(format!("presentation {pos} -> {s} {v}")));
                pos = shared.resync(&c, &base, &id).await;
                continue;
            }
        }
        let shown = Instant::now();
        tokio::time::sleep(uniform_ms(&mut rng, plan.look_ms)).await;
        let letter = seq[pos].to_string();
        let answer = if formula_at == Some(pos) {
            formula.to_string()
        } else {
            let plain = [
                letter.clone(),
                letter.clone(),
                letter.to_lowercase(),
                "8".into(),
                "circle".into(),
                format!("{letter} "),
            ];
            plain[rng.gen_range(0..plain.len())].clone()
        };
        let body = json!({
            "letter": letter, "position": pos, "answer": answer, "confidence": rng.gen_range(1..=5),
            "duration_ms": shown.elapsed().as_millis() as u64,
        });
        shared.with(|o| o.sent.insert((id.clone(), pos), answer.clone()));
        let url = format!("{base}/api/participants/{id}/responses");
        let sent_at = Instant::now();
        match request(&c, reqwest::Method::POST, &url, Some(&body)).await {
            Err(_) => {
                // No answer: stored or not, the server says which after the restart.
                shared.with(|o| o.retries += 1);
                tokio::time::sleep(Duration::from_millis(100)).await;
                pos = shared.resync(&c, &base, &id).await;
            }
            Ok((status, v, dt)) => {
                let span = shared.span(sent_at);
                shared.with(|o| {
                    o.answer_ms.push(dt.as_secs_f64() * 1000.0);
                    o.answer_spans.push(span);
                    if status == 201 {
                        o.acked.insert((id.clone(), pos), answer.clone());
                    }
                });
                match status {
                    201 => pos += 1,
                    409 => pos = shared.resync(&c, &base, &id).await,
                    _ => {
                        shared.with(|o| o.problems.push(format!("answer {answer:?} -> {status} {v}")));
                        break;
                    }
                }
            }
        }
    }
    if pos >= seq.len() && pos != usize::MAX {
        shared.with(|o| o.finished += 1);
    }
}

/// A researcher fetching [`ADMIN_ROUTES`] every `every` until `stop`.
async fn researcher(base: String, every: Duration, stop: Arc<AtomicBool>, shared: Arc<Shared>) {
    let c = reqwest::Client::builder().timeout(Duration::from_secs(30)).build().unwrap();
    while !stop.load(Ordering::SeqCst) {
        tokio::time::sleep(every).await;
        for route in ADMIN_ROUTES {
            let t0 = Instant::now();
            // No answer at all: the server is being restarted.
            if let Ok(r) = c.get(format!("{base}{route}")).bearer_auth(TOKEN).send().await {
                let status = r.status().as_u16();
                let ok = r.bytes().await.is_ok();
                let ms = t0.elapsed().as_secs_f64() * 1000.0;
                let span = shared.span(t0);
                shared.with(|o| {
                    o.admin_ms.entry(route).or_default().push(ms);
                    if route.ends_with("analysis.json") {
                        o.analysis_spans.push(span);
                    }
                    if status != 200 || !ok {
                        o.problems.push(format!("admin {route} -> {status}"));
                    }
                });
            }
        }
    }
}

/// Runs the crowd of `plan` on `server` (killing and restarting it when the plan says so).
pub async fn run(server: Arc<Mutex<Server>>, plan: &Plan) -> Outcome {
    let base = server.lock().unwrap().base();
    let t0 = Instant::now();
    let shared = Arc::new(Shared { out: Mutex::default(), start: t0, deadline: t0 + plan.deadline });
    let stop = Arc::new(AtomicBool::new(false));
    let admin = plan
        .admin_every
        .map(|every| tokio::spawn(researcher(base.clone(), every, Arc::clone(&stop), Arc::clone(&shared))));
    let crowd: Vec<_> = (0..plan.participants)
        .map(|i| tokio::spawn(participant(i, base.clone(), plan.clone(), Arc::clone(&shared))))
        .collect();
    if plan.kill_at_half {
        let letters = 4; // the paper's study: NOSE
        let half = plan.participants * letters / 2;
        loop {
            let acked = shared.with(|o| o.acked.len());
            if acked >= half {
                let srv = Arc::clone(&server);
                let outage = tokio::task::spawn_blocking(move || srv.lock().unwrap().kill_and_restart())
                    .await
                    .unwrap();
                let back = t0.elapsed().as_secs_f64();
                shared.with(|o| {
                    o.kill = Some((acked, outage));
                    o.back_at_s = Some(back);
                });
                break;
            }
            if Instant::now() >= shared.deadline || crowd.iter().all(|h| h.is_finished()) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
    }
    for h in crowd {
        h.await.unwrap();
    }
    stop.store(true, Ordering::SeqCst);
    if let Some(a) = admin {
        a.await.unwrap();
    }
    let mut out = std::mem::take(&mut *shared.out.lock().unwrap());
    out.wall = t0.elapsed();
    out
}

/// What [`verify`] found.
#[derive(Debug, Default)]
pub struct Verdict {
    /// Acknowledged answers missing from the raw JSON export.
    pub lost: usize,
    /// Stored answers that differ from what was sent (raw JSON), or were never sent.
    pub altered: usize,
    /// Answers stored whose acknowledgement the kill cut off.
    pub stored_unacked: usize,
    /// CSV cells that start a formula (= + - @ tab CR).
    pub formula_cells: usize,
    /// Rows whose CSV answer, read back, is not the raw answer.
    pub csv_mismatch: usize,
    /// The crowd's answers that are formulas, acknowledged.
    pub formulas_acked: usize,
    /// What went wrong, in words (empty: all good).
    pub problems: Vec<String>,
}

/// Checks the store after the crowd: the raw JSON export against what was sent and acknowledged,
/// the CSV export against the raw answers and for formula cells.
pub async fn verify(base: &str, plan: &Plan, out: &Outcome) -> Verdict {
    let c = reqwest::Client::builder().timeout(Duration::from_secs(30)).build().unwrap();
    let get = |route: &str| c.get(format!("{base}{route}")).bearer_auth(TOKEN).send();
    let json: Value = get("/api/admin/responses.json").await.unwrap().json().await.unwrap();
    let ours: BTreeSet<&str> = out.participants.keys().map(String::as_str).collect();
    let stored: BTreeMap<(String, usize), String> = json["responses"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or_default()
        .iter()
        .filter(|r| ours.contains(r["participant_id"].as_str().unwrap_or_default()))
        .map(|r| {
            let key =
                (r["participant_id"].as_str().unwrap().to_string(), r["position"].as_u64().unwrap() as usize);
            (key, r["answer"].as_str().unwrap().to_string())
        })
        .collect();
    let mut v = Verdict {
        lost: out.acked.keys().filter(|k| !stored.contains_key(*k)).count(),
        altered: stored.iter().filter(|(k, a)| out.sent.get(*k) != Some(*a)).count(),
        stored_unacked: stored.keys().filter(|k| !out.acked.contains_key(*k)).count(),
        formulas_acked: out
            .acked
            .values()
            .filter(|a| a.starts_with(fls_study::analysis::FORMULA_STARTS))
            .count(),
        ..Verdict::default()
    };
    let text = get("/api/admin/responses.csv").await.unwrap().text().await.unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    v.formula_cells = rdr
        .records()
        .map(|r| r.unwrap().iter().filter(|c| c.starts_with(fls_study::analysis::FORMULA_STARTS)).count())
        .sum();
    let rows = fls_study::analysis::read_csv(text.as_bytes(), "responses.csv").unwrap();
    v.csv_mismatch = rows
        .iter()
        .filter_map(|r| {
            let key = (r.participant_id.clone(), r.position as usize);
            stored.get(&key).map(|a| a != &r.answer)
        })
        .filter(|&differs| differs)
        .count();
    let mut p = Vec::new();
    if v.lost > 0 {
        p.push(format!("{} acknowledged answers lost", v.lost));
    }
    if v.altered > 0 {
        p.push(format!("{} stored answers differ from what was sent", v.altered));
    }
    if v.formula_cells > 0 {
        p.push(format!("{} CSV cells start a formula", v.formula_cells));
    }
    if v.csv_mismatch > 0 {
        p.push(format!("{} CSV answers do not read back to the raw answer", v.csv_mismatch));
    }
    if out.finished < plan.participants {
        p.push(format!("{} of {} participants finished", out.finished, plan.participants));
    }
    if plan.kill_at_half && out.kill.is_none() {
        p.push("the crowd never reached half its answers: no SIGKILL".into());
    }
    p.extend(out.problems.iter().take(3).cloned());
    if out.problems.len() > 3 {
        p.push(format!("… {} unexpected answers in all", out.problems.len()));
    }
    v.problems = p;
    v
}

/// One line on a crowd and its verdict.
pub fn summary(label: &str, plan: &Plan, out: &Outcome, v: &Verdict) -> String {
    let ms = &out.answer_ms;
    let kill = out.kill.map_or("no kill".to_string(), |(n, d)| {
        format!("SIGKILL after {n} acks, back in {:.2} s", d.as_secs_f64())
    });
    let admin = if out.admin_ms.is_empty() {
        "admin: none".to_string()
    } else {
        let per: Vec<String> = out
            .admin_ms
            .iter()
            .map(|(r, xs)| {
                let name = r.rsplit('/').next().unwrap_or(r);
                format!("{name} p50 {:.0} / max {:.0} ms", quantile(xs, 0.5), quantile(xs, 1.0))
            })
            .collect();
        format!(
            "admin every {} ms ({} fetches): {}",
            plan.admin_every.unwrap_or_default().as_millis(),
            out.admin_ms.values().map(Vec::len).sum::<usize>(),
            per.join(", ")
        )
    };
    let during: Vec<f64> = ms
        .iter()
        .zip(&out.answer_spans)
        .filter(|(_, (a0, a1))| out.analysis_spans.iter().any(|(b0, b1)| a0 < b1 && b0 < a1))
        .map(|(m, _)| *m)
        .collect();
    let after_restart = out.back_at_s.map_or(String::new(), |back| {
        // The answers sent in the second after the server came back (the participants who waited
        // for it, all at once) and the others.
        let mut near = Vec::new();
        let mut far = Vec::new();
        for (m, (a0, _)) in ms.iter().zip(&out.answer_spans) {
            if (back..back + 1.0).contains(a0) { near.push(*m) } else { far.push(*m) }
        }
        format!(
            "; p99 of the {} answers sent in the second after the restart {:.1} ms, of the {} others {:.1} ms",
            near.len(),
            quantile(&near, 0.99),
            far.len(),
            quantile(&far, 0.99)
        )
    });
    let overlap = if out.analysis_spans.is_empty() {
        String::new()
    } else {
        format!(
            "; the {} answers sent while an analysis was being computed: p50 {:.1} ms / p99 {:.1} ms",
            during.len(),
            quantile(&during, 0.5),
            quantile(&during, 0.99)
        )
    };
    format!(
        "{label}: {} participants, {}/{} answers acknowledged ({} formulas, {} more stored whose ack the kill cut off), \
         answer p50 {:.1} ms / p99 {:.1} ms / max {:.1} ms over {} answers{after_restart}; {kill}, {} retries; {} lost, {} altered, \
         {} formula cells in the CSV; {admin}{overlap}; {:.1} s{}",
        out.participants.len(),
        out.acked.len(),
        plan.participants * 4,
        v.formulas_acked,
        v.stored_unacked,
        quantile(ms, 0.5),
        quantile(ms, 0.99),
        quantile(ms, 1.0),
        ms.len(),
        out.retries,
        v.lost,
        v.altered,
        v.formula_cells,
        out.wall.as_secs_f64(),
        if v.problems.is_empty() { String::new() } else { format!(" | {}", v.problems.join("; ")) },
    )
}
