//! How many answers per second the server acknowledges, each committed (WAL, synchronous = FULL)
//! before its 201, with 1 and 8 concurrent clients over localhost.
//!
//! `cargo run --release -p fls-study --example 02_commit_throughput`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::SocketAddr;
use std::time::Instant;

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("bench.db");
    let (tx, rx) = std::sync::mpsc::channel::<SocketAddr>();
    let db2 = db.clone();
    std::thread::spawn(move || {
        fls_study::server::serve(&db2, "127.0.0.1:0".parse().unwrap(), "t", move |a| tx.send(a).unwrap())
            .unwrap();
    });
    let base = format!("http://{}", rx.recv().unwrap());
    println!("database on {}", dir.path().display());
    println!("{:>8}  {:>8}  {:>12}  {:>14}", "clients", "answers", "seconds", "answers/s");
    for clients in [1usize, 8] {
        let per_client = 40; // participants per client, 4 answers each
        let t0 = Instant::now();
        let handles: Vec<_> = (0..clients)
            .map(|_| {
                let base = base.clone();
                std::thread::spawn(move || {
                    let c = reqwest::blocking::Client::new();
                    for _ in 0..per_client {
                        let p: serde_json::Value =
                            c.post(format!("{base}/api/participants")).json(&serde_json::json!({})).send().unwrap().json().unwrap();
                        let id = p["id"].as_str().unwrap();
                        for (pos, l) in p["sequence"].as_str().unwrap().chars().enumerate() {
                            let body = serde_json::json!({"letter": l.to_string(), "position": pos, "answer": "x", "confidence": 3, "duration_ms": 1000});
                            let r = c.post(format!("{base}/api/participants/{id}/responses")).json(&body).send().unwrap();
                            assert_eq!(r.status().as_u16(), 201);
                        }
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
        let s = t0.elapsed().as_secs_f64();
        let n = clients * per_client * 4;
        println!("{clients:>8}  {n:>8}  {s:>12.2}  {:>14.0}", n as f64 / s);
    }
}
