//! Nothing lost: many simulated participants answer concurrently while the server process is killed
//! with SIGKILL; after a restart on the same database every acknowledged (201) response is there,
//! nothing refused is, and every participant resumes where the server says and finishes.
//!
//! The server runs in a child process: this test binary re-executes itself running only
//! `child_server_entry_point` with `FLS_STUDY_CHILD_DB` set, which serves that database.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use common::TOKEN;
use serde_json::{json, Value};

const CHILD_ENV: &str = "FLS_STUDY_CHILD_DB";

/// Not a test of its own: the body of the child server process (does nothing in a normal run).
#[test]
fn child_server_entry_point() {
    let Ok(db) = std::env::var(CHILD_ENV) else { return };
    fls_study::server::serve(std::path::Path::new(&db), "127.0.0.1:0".parse().unwrap(), TOKEN, |addr| {
        println!("FLS_STUDY_LISTENING {addr}");
    })
    .unwrap();
}

fn spawn_server(db: &std::path::Path) -> (Child, String) {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_server_entry_point", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, db)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let addr = loop {
        let line = lines.next().expect("child printed its address").unwrap();
        // libtest prints "test child_server_entry_point ... " on the same line first.
        if let Some((_, a)) = line.split_once("FLS_STUDY_LISTENING ") {
            break a.trim().to_string();
        }
    };
    // Keep draining the child's stdout so it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (child, format!("http://{addr}"))
}

fn client() -> reqwest::blocking::Client {
    reqwest::blocking::Client::builder().timeout(std::time::Duration::from_secs(5)).build().unwrap()
}

#[test]
fn acknowledged_responses_survive_sigkill_and_participants_resume() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("study.db");
    let (mut server, base) = spawn_server(&db);

    // 60 participants, created before the kill.
    let mut parts = Vec::new();
    for _ in 0..60 {
        let r = client().post(format!("{base}/api/participants")).json(&json!({})).send().unwrap();
        assert_eq!(r.status().as_u16(), 201);
        let p: Value = r.json().unwrap();
        parts.push((p["id"].as_str().unwrap().to_string(), p["sequence"].as_str().unwrap().to_string()));
    }
    let acked: Arc<Mutex<BTreeSet<(String, usize)>>> = Arc::default();
    let acks = Arc::new(AtomicUsize::new(0));
    // Six workers answer for ten participants each, as fast as they can, until the server dies.
    let mut workers = Vec::new();
    for chunk in parts.chunks(10) {
        let chunk = chunk.to_vec();
        let (base, acked, acks) = (base.clone(), Arc::clone(&acked), Arc::clone(&acks));
        workers.push(std::thread::spawn(move || {
            let c = client();
            'outer: for pos in 0..4 {
                for (id, seq) in &chunk {
                    let l = seq.chars().nth(pos).unwrap().to_string();
                    let body = json!({"letter": l, "position": pos, "answer": l, "confidence": 1 + pos, "duration_ms": 1000 * (pos + 1)});
                    match c.post(format!("{base}/api/participants/{id}/responses")).json(&body).send() {
                        Ok(r) if r.status().as_u16() == 201 => {
                            acked.lock().unwrap().insert((id.clone(), pos));
                            acks.fetch_add(1, Ordering::SeqCst);
                        }
                        Ok(r) => panic!("unexpected {} for {id} {pos}", r.status()),
                        Err(_) => break 'outer, // the server is gone
                    }
                }
            }
        }));
    }
    // Kill in the middle of the session: after about 100 of the 240 answers.
    let t0 = std::time::Instant::now();
    while acks.load(Ordering::SeqCst) < 100 {
        assert!(
            t0.elapsed().as_secs() < 60,
            "only {} answers acknowledged in 60 s",
            acks.load(Ordering::SeqCst)
        );
        assert!(!workers.iter().all(|w| w.is_finished()), "the workers stopped early");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    server.kill().unwrap(); // SIGKILL on Unix
    server.wait().unwrap();
    for w in workers {
        w.join().unwrap();
    }
    let acked = acked.lock().unwrap().clone();
    assert!(acked.len() >= 100 && acked.len() < 240, "kill came at {} acknowledged answers", acked.len());

    // Restart on the same file.
    let (mut server, base) = spawn_server(&db);
    let c = client();
    let stored = |c: &reqwest::blocking::Client| -> BTreeMap<(String, usize), Vec<String>> {
        let text = c
            .get(format!("{base}/api/admin/responses.csv"))
            .bearer_auth(TOKEN)
            .send()
            .unwrap()
            .text()
            .unwrap();
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        rdr.records()
            .map(|r| {
                let r = r.unwrap();
                ((r[0].to_string(), r[2].parse().unwrap()), r.iter().map(str::to_string).collect())
            })
            .collect()
    };
    let after = stored(&c);
    let lost: Vec<_> = acked.iter().filter(|k| !after.contains_key(*k)).collect();
    assert!(lost.is_empty(), "{} acknowledged responses lost: {lost:?}", lost.len());
    // At most one unacknowledged commit per worker (killed between commit and reply).
    assert!(after.len() <= acked.len() + 6, "{} stored, {} acknowledged", after.len(), acked.len());
    for ((id, pos), row) in &after {
        let seq = &parts.iter().find(|(i, _)| i == id).unwrap().1;
        assert_eq!(row[1], *seq);
        assert_eq!(row[3], seq.chars().nth(*pos).unwrap().to_string());
        assert_eq!(row[5], (1 + pos).to_string());
        assert_eq!(row[6], (1000 * (pos + 1)).to_string());
    }
    // Every participant resumes at the number of answers stored and can finish.
    for (id, seq) in &parts {
        let st: Value = c.get(format!("{base}/api/participants/{id}")).send().unwrap().json().unwrap();
        let pos = st["position"].as_u64().unwrap() as usize;
        assert_eq!(pos, (0..4).filter(|p| after.contains_key(&(id.clone(), *p))).count());
        for p in pos..4 {
            let l = seq.chars().nth(p).unwrap().to_string();
            let body = json!({"letter": l, "position": p, "answer": l, "confidence": 1 + p, "duration_ms": 1000 * (p + 1)});
            let r = c.post(format!("{base}/api/participants/{id}/responses")).json(&body).send().unwrap();
            assert_eq!(r.status().as_u16(), 201);
        }
        let st: Value = c.get(format!("{base}/api/participants/{id}")).send().unwrap().json().unwrap();
        assert_eq!(st["done"], true);
    }
    assert_eq!(stored(&c).len(), 240);
    // The round-robin continues after the restart.
    let r: Value =
        c.post(format!("{base}/api/participants")).json(&json!({})).send().unwrap().json().unwrap();
    assert_eq!(r["sequence"], "NOSE"); // participant 61 → 60 mod 4 = 0
    server.kill().unwrap();
    server.wait().unwrap();
}
