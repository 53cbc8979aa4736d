//! Real headless Chromium (Debian `chromium` + `chromium-driver`) driven over WebDriver (fantoccini):
//! a participant goes through consent and all four letters (with a reload and a Back press on the
//! way), and the stored rows, durations and sequence are right; the page loads nothing from outside;
//! an admin route without the token is refused and the sign-in works.
//!
//! When chromium or chromedriver is missing the test fails and says what to install. Set
//! `FLS_STUDY_SCREENSHOT=path.png` to also save a 1280×800 screenshot of the letter screen.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{start_server, TOKEN};
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{json, Value};

struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn find_tool(names: &[&str]) -> Option<String> {
    names.iter().find_map(|n| {
        Command::new("sh").arg("-c").arg(format!("command -v {n}")).output().ok().and_then(|o| {
            let p = String::from_utf8_lossy(&o.stdout).trim().to_string();
            (o.status.success() && !p.is_empty()).then_some(p)
        })
    })
}

fn start_chromedriver() -> (Driver, u16) {
    let driver = find_tool(&["chromedriver"]).unwrap_or_else(|| {
        panic!("chromedriver not found: install Debian's chromium and chromium-driver (scripts/test does)")
    });
    let port = free_port();
    let child = Command::new(driver)
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromedriver");
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(20), "chromedriver did not listen on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
    (Driver(child), port)
}

async fn browser(port: u16, profile: &std::path::Path) -> Client {
    let chromium = find_tool(&["chromium", "chromium-browser"])
        .unwrap_or_else(|| panic!("chromium not found: install Debian's chromium (scripts/test does)"));
    let args = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1280,800",
        "--hide-scrollbars",
        &format!("--user-data-dir={}", profile.display()),
    ];
    let caps = json!({ "goog:chromeOptions": { "binary": chromium, "args": args } });
    let Value::Object(caps) = caps else { unreachable!() };
    let c = ClientBuilder::rustls()
        .unwrap()
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{port}"))
        .await
        .expect("WebDriver session with chromium");
    // Make the *viewport* 1280×800 (the window size includes the browser's own frame).
    let (w, h) = c.get_window_size().await.unwrap();
    let inner = c.execute("return [window.innerWidth, window.innerHeight];", vec![]).await.unwrap();
    let iw = inner[0].as_u64().unwrap() as u32;
    let ih = inner[1].as_u64().unwrap() as u32;
    c.set_window_size(
        1280 + w.saturating_sub(u64::from(iw)) as u32,
        800 + h.saturating_sub(u64::from(ih)) as u32,
    )
    .await
    .unwrap();
    c
}

async fn visible(c: &Client, id: &str) -> bool {
    match c.find(Locator::Id(id)).await {
        Ok(e) => e.is_displayed().await.unwrap_or(false),
        Err(_) => false,
    }
}

async fn wait_visible(c: &Client, id: &str) {
    let t0 = Instant::now();
    while !visible(c, id).await {
        assert!(t0.elapsed() < Duration::from_secs(20), "#{id} never became visible");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Waits (the page may still be navigating) until the body's text contains `want`.
async fn wait_body_contains(c: &Client, want: &str) {
    let t0 = Instant::now();
    loop {
        let text = match c.find(Locator::Css("body")).await {
            Ok(b) => b.text().await.unwrap_or_default(),
            Err(_) => String::new(),
        };
        if text.contains(want) {
            return;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "the page never said {want:?}; it says {text:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn item_text(c: &Client) -> String {
    c.find(Locator::Id("item-count")).await.unwrap().text().await.unwrap()
}

/// Bright pixels on the canvas right now: the light is being drawn.
async fn bright_pixels(c: &Client) -> u64 {
    let v = c
        .execute(
            "const c = document.getElementById('canvas'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
             let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] > 128 && d[i+1] > 128) n++; return n;",
            vec![],
        )
        .await
        .unwrap();
    v.as_u64().unwrap_or(0)
}

async fn get_text(url: String, bearer: Option<&'static str>) -> (u16, String) {
    tokio::task::spawn_blocking(move || {
        let mut r = common::client().get(url);
        if let Some(t) = bearer {
            r = r.bearer_auth(t);
        }
        let r = r.send().unwrap();
        (r.status().as_u16(), r.text().unwrap())
    })
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_participant_takes_the_papers_study_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("study.db"));
    let (_driver, port) = start_chromedriver();
    let c = browser(port, &dir.path().join("profile")).await;

    c.goto(&format!("{base}/")).await.unwrap();
    wait_visible(&c, "consent").await;
    let consent = c.find(Locator::Id("consent-text")).await.unwrap().text().await.unwrap();
    assert!(consent.contains("voluntary"), "{consent}");
    let start = c.find(Locator::Id("start")).await.unwrap();
    assert!(!start.is_enabled().await.unwrap(), "Start must wait for consent");
    c.find(Locator::Id("consent-check")).await.unwrap().click().await.unwrap();
    start.click().await.unwrap();

    let answers = ["n", "circle", "S", "E "];
    let confidence = [5, 2, 4, 3];
    let mut shown_at = Vec::new();
    for i in 0..4 {
        wait_visible(&c, "trial").await;
        let t_shown = Instant::now();
        assert_eq!(item_text(&c).await, format!("Item {} of 4", i + 1));
        let q = c.find(Locator::Id("question")).await.unwrap().text().await.unwrap();
        assert_eq!(q, "What did you see? If unsure, provide your best guess.");
        tokio::time::sleep(Duration::from_millis(900)).await;
        assert!(bright_pixels(&c).await > 20, "item {i}: the light is not being drawn");
        if i == 1 {
            // A reload resumes at the same letter; Back does not leave or rewind the study.
            c.refresh().await.unwrap();
            wait_visible(&c, "trial").await;
            assert_eq!(item_text(&c).await, "Item 2 of 4");
            c.back().await.unwrap();
            tokio::time::sleep(Duration::from_millis(300)).await;
            wait_visible(&c, "trial").await;
            assert_eq!(item_text(&c).await, "Item 2 of 4");
        }
        let next = c.find(Locator::Id("next")).await.unwrap();
        assert!(!next.is_enabled().await.unwrap(), "Next must wait for an answer and a rating");
        c.find(Locator::Id("answer")).await.unwrap().send_keys(answers[i]).await.unwrap();
        assert!(!next.is_enabled().await.unwrap(), "Next must wait for a rating");
        c.find(Locator::Css(&format!("input[name=confidence][value='{}']", confidence[i])))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        if i == 3 {
            if let Ok(path) = std::env::var("FLS_STUDY_SCREENSHOT") {
                std::fs::write(&path, c.screenshot().await.unwrap()).unwrap();
            }
        }
        assert!(next.is_enabled().await.unwrap());
        next.click().await.unwrap();
        shown_at.push(t_shown.elapsed());
        // Wait until the answer is stored before looking at the next screen.
        let want = if i == 3 { "thanks" } else { "trial" };
        let t0 = Instant::now();
        loop {
            if want == "thanks" && visible(&c, "thanks").await {
                break;
            }
            if want == "trial"
                && visible(&c, "trial").await
                && item_text(&c).await == format!("Item {} of 4", i + 2)
            {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(20), "item {i}: the next screen never came");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    // Nothing but this server was contacted.
    let resources = c
        .execute(
            "return performance.getEntriesByType('resource').map(e => e.name).concat([location.href]);",
            vec![],
        )
        .await
        .unwrap();
    for r in resources.as_array().unwrap() {
        assert!(r.as_str().unwrap().starts_with(&base), "external resource {r}");
    }
    // A finished participant who reloads sees the thank-you page again.
    c.refresh().await.unwrap();
    wait_visible(&c, "thanks").await;

    // The stored rows.
    let (s, csv) = get_text(format!("{base}/api/admin/responses.csv"), Some(TOKEN)).await;
    assert_eq!(s, 200);
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(&r[1], "NOSE", "the first participant gets the first sequence");
        assert_eq!(r[2].parse::<usize>().unwrap(), i);
        assert_eq!(&r[3], &"NOSE"[i..=i]);
        assert_eq!(&r[4], answers[i]);
        assert_eq!(r[5].parse::<u32>().unwrap(), confidence[i]);
        let d = r[6].parse::<u64>().unwrap();
        // The browser's duration: at least the time we waited, at most what the test saw (+ slack
        // for the first frame and the request); item 2 includes the reload.
        let seen = shown_at[i].as_millis() as u64;
        assert!(d >= 900, "item {i}: duration {d} ms shorter than the 900 ms waited");
        assert!(d <= seen + 1500, "item {i}: duration {d} ms longer than the {seen} ms the test saw");
    }
    let id = rows[0][0].to_string();
    let (_, st) = get_text(format!("{base}/api/participants/{id}"), None).await;
    let st: Value = serde_json::from_str(&st).unwrap();
    assert_eq!((st["position"].as_u64(), st["done"].as_bool()), (Some(4), Some(true)));
    c.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn admin_pages_refuse_the_browser_without_the_token() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("study.db"));
    // Eight participants answer, so the analysis page has something to show.
    let seed_base = base.clone();
    tokio::task::spawn_blocking(move || {
        let c = common::client();
        for i in 0..8 {
            let p: Value = c.post(format!("{seed_base}/api/participants")).json(&json!({})).send().unwrap().json().unwrap();
            let id = p["id"].as_str().unwrap();
            for (pos, l) in p["sequence"].as_str().unwrap().chars().enumerate() {
                let answer = if (i + pos) % 3 == 0 { "?".to_string() } else { l.to_string() };
                let body = json!({"letter": l.to_string(), "position": pos, "answer": answer, "confidence": 1 + (i + pos) % 5, "duration_ms": 30_000 + 9_000 * i + 4_000 * pos});
                c.post(format!("{seed_base}/api/participants/{id}/responses")).json(&body).send().unwrap();
            }
        }
    })
    .await
    .unwrap();
    let (_driver, port) = start_chromedriver();
    let c = browser(port, &dir.path().join("profile")).await;

    c.goto(&format!("{base}/api/admin/responses.csv")).await.unwrap();
    let body = c.find(Locator::Css("body")).await.unwrap().text().await.unwrap();
    assert!(body.contains("admin token required"), "{body}");
    assert!(!body.contains("participant_id"), "{body}");
    c.goto(&format!("{base}/admin/analysis")).await.unwrap();
    assert!(visible(&c, "token").await, "the analysis page must ask for the token");
    // A wrong token is refused, the right one opens the dashboard.
    c.goto(&format!("{base}/admin")).await.unwrap();
    c.find(Locator::Id("token")).await.unwrap().send_keys("wrong").await.unwrap();
    c.find(Locator::Css("button[type=submit]")).await.unwrap().click().await.unwrap();
    wait_body_contains(&c, "not right").await;
    c.find(Locator::Id("token")).await.unwrap().send_keys(TOKEN).await.unwrap();
    c.find(Locator::Css("button[type=submit]")).await.unwrap().click().await.unwrap();
    let t0 = Instant::now();
    loop {
        let s = c.find(Locator::Id("summary")).await.ok();
        if let Some(s) = s {
            if s.text().await.unwrap_or_default().contains("8 participants") {
                break;
            }
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "the dashboard did not load");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    if let Ok(path) = std::env::var("FLS_STUDY_DASHBOARD_SCREENSHOT") {
        std::fs::write(&path, c.screenshot().await.unwrap()).unwrap();
    }
    c.goto(&format!("{base}/admin/analysis")).await.unwrap();
    let h1 = c.find(Locator::Css("h1")).await.unwrap().text().await.unwrap();
    assert_eq!(h1, "Analysis");
    if let Ok(path) = std::env::var("FLS_STUDY_ADMIN_SCREENSHOT") {
        std::fs::write(&path, c.screenshot().await.unwrap()).unwrap();
    }
    c.close().await.unwrap();
}

/// Bright pixels on the canvas's left and right halves.
async fn bright_halves(c: &Client) -> (u64, u64) {
    let v = c
        .execute(
            "const c = document.getElementById('canvas'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
             let l = 0, r = 0; for (let i = 0; i < d.length; i += 4) if (d[i] > 128 && d[i+1] > 128) { if ((i / 4) % c.width < c.width / 2) l++; else r++; } return [l, r];",
            vec![],
        )
        .await
        .unwrap();
    let a = v.as_array().unwrap();
    (a[0].as_u64().unwrap_or(0), a[1].as_u64().unwrap_or(0))
}

/// A trajectory JSON moved `dx` metres to the right.
fn shifted(json: &str, dx: f64) -> String {
    let mut t: Value = serde_json::from_str(json).unwrap();
    let shift = |p: &mut Value| p[0] = json!(p[0].as_f64().unwrap() + dx);
    shift(&mut t["start_position"]);
    for seg in t["segments"].as_array_mut().unwrap() {
        for p in seg["position"].as_array_mut().unwrap() {
            shift(p);
        }
    }
    t.to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn several_flss_are_drawn_together_in_chromium() {
    // A study whose every letter is drawn by two FLSs a metre apart (issue 14's conditions): the
    // page draws both lights on one clock, one in each half of the canvas.
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("study.db"));
    let mut condition_stimuli = serde_json::Map::new();
    for (letter, json) in fls_study::config::PAPER_TRAJECTORIES {
        condition_stimuli.insert(
            letter.into(),
            json!({"2 FLSs": {"kind": "fleet", "trajectories": [json, shifted(json, 1.0)]}}),
        );
    }
    let body = json!({"name": "two FLSs", "letters": ["N", "O", "S", "E"], "design": "cyclic",
                      "conditions": ["2 FLSs"], "condition_stimuli": condition_stimuli});
    let admin = base.clone();
    let status = tokio::task::spawn_blocking(move || {
        let r = common::client()
            .post(format!("{admin}/api/admin/studies"))
            .bearer_auth(TOKEN)
            .json(&body)
            .send()
            .unwrap();
        r.status().as_u16()
    })
    .await
    .unwrap();
    assert_eq!(status, 201);
    let (_driver, port) = start_chromedriver();
    let c = browser(port, &dir.path().join("profile")).await;
    c.goto(&format!("{base}/")).await.unwrap();
    wait_visible(&c, "consent").await;
    c.find(Locator::Id("consent-check")).await.unwrap().click().await.unwrap();
    c.find(Locator::Id("start")).await.unwrap().click().await.unwrap();
    for i in 0..4 {
        wait_visible(&c, "trial").await;
        let t0 = Instant::now();
        while item_text(&c).await != format!("Item {} of 4", i + 1) {
            assert!(t0.elapsed() < Duration::from_secs(20), "item {i} never came");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        tokio::time::sleep(Duration::from_millis(900)).await;
        let (left, right) = bright_halves(&c).await;
        assert!(
            left > 10 && right > 10,
            "item {i}: bright pixels left {left}, right {right}: both FLSs drawn?"
        );
        c.find(Locator::Id("answer")).await.unwrap().send_keys("x").await.unwrap();
        c.find(Locator::Css("input[name=confidence][value='3']")).await.unwrap().click().await.unwrap();
        c.find(Locator::Id("next")).await.unwrap().click().await.unwrap();
    }
    wait_visible(&c, "thanks").await;
    c.close().await.unwrap();
}
