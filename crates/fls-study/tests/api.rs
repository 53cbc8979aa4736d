//! The JSON API of the study server, in process: round-robin design, bad input refused with 4xx and a
//! message and nothing stored, admin routes need the token, studies with generated designs, videos.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{client, start_server, TOKEN};
use serde_json::{json, Value};

fn post(base: &str, path: &str, body: Value) -> (u16, Value) {
    let r = client().post(format!("{base}{path}")).json(&body).send().unwrap();
    let status = r.status().as_u16();
    (status, r.json().unwrap_or(Value::Null))
}

fn get(base: &str, path: &str) -> (u16, Value) {
    let r = client().get(format!("{base}{path}")).send().unwrap();
    let status = r.status().as_u16();
    (status, r.json().unwrap_or(Value::Null))
}

fn csv(base: &str) -> String {
    let r = client().get(format!("{base}/api/admin/responses.csv")).bearer_auth(TOKEN).send().unwrap();
    assert_eq!(r.status().as_u16(), 200);
    r.text().unwrap()
}

fn answer(letter: char, position: usize) -> Value {
    json!({"letter": letter.to_string(), "position": position, "answer": letter.to_string(), "confidence": 3, "duration_ms": 1500})
}

#[test]
fn participants_get_the_papers_sequences_round_robin() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    let mut seqs = Vec::new();
    for _ in 0..8 {
        let (s, p) = post(&base, "/api/participants", json!({}));
        assert_eq!(s, 201);
        assert_eq!(p["position"], 0);
        assert_eq!(p["id"].as_str().unwrap().len(), 32);
        seqs.push(p["sequence"].as_str().unwrap().to_string());
    }
    assert_eq!(seqs, ["NOSE", "OSEN", "SENO", "ENOS", "NOSE", "OSEN", "SENO", "ENOS"]);
    let (s, page) = {
        let r = client().get(format!("{base}/")).send().unwrap();
        (r.status().as_u16(), r.text().unwrap())
    };
    assert_eq!(s, 200);
    assert!(page.contains("/static/study.js"));
}

#[test]
fn bad_input_is_refused_with_a_message_and_nothing_is_stored() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    let (_, p) = post(&base, "/api/participants", json!({}));
    let id = p["id"].as_str().unwrap().to_string();
    let path = format!("/api/participants/{id}/responses");
    let (s, _) = post(&base, &path, answer('N', 0));
    assert_eq!(s, 201);
    let long = "x".repeat(201);
    let cases = [
        (
            json!({"letter": "O", "position": 1, "answer": long, "confidence": 3, "duration_ms": 5}),
            "over-long answer",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "x".repeat(100_000), "confidence": 3, "duration_ms": 5}),
            "huge answer",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "O", "confidence": 0, "duration_ms": 5}),
            "confidence 0",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "O", "confidence": 6, "duration_ms": 5}),
            "confidence 6",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "O", "confidence": 3, "duration_ms": -1}),
            "negative duration",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "O", "confidence": 3, "duration_ms": 1_000_000_000_000i64}),
            "absurd duration",
            422,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "   ", "confidence": 3, "duration_ms": 5}),
            "blank answer",
            422,
        ),
        (
            json!({"letter": "S", "position": 1, "answer": "S", "confidence": 3, "duration_ms": 5}),
            "wrong letter",
            422,
        ),
        (
            json!({"letter": "S", "position": 2, "answer": "S", "confidence": 3, "duration_ms": 5}),
            "skipped position",
            409,
        ),
        (
            json!({"letter": "N", "position": 0, "answer": "N", "confidence": 3, "duration_ms": 5}),
            "second answer",
            409,
        ),
        (
            json!({"letter": "O", "position": 1, "answer": "O", "confidence": "high", "duration_ms": 5}),
            "confidence not a number",
            400,
        ),
        (json!({"letter": "O", "position": 1}), "missing fields", 400),
        (
            json!({"letter": "O", "position": 1, "answer": "O'); DROP TABLE responses; --", "confidence": 9, "duration_ms": 5}),
            "SQL in a bad answer",
            422,
        ),
    ];
    for (body, what, want) in cases {
        let (s, b) = post(&base, &path, body);
        assert_eq!(s, want, "{what}: {b}");
        assert!(b["error"].as_str().is_some_and(|m| !m.is_empty()), "{what}: no message in {b}");
    }
    let (s, b) = post(&base, "/api/participants/no-such-id/responses", answer('N', 0));
    assert_eq!(s, 404, "{b}");
    assert!(b["error"].as_str().unwrap().contains("no-such-id"));
    let r = client().post(format!("{base}{path}")).body("not json").send().unwrap();
    assert_eq!(r.status().as_u16(), 400);
    // Only the one good answer is stored, and the participant is at position 1.
    let text = csv(&base);
    assert_eq!(text.lines().count(), 2, "{text}");
    let (s, st) = get(&base, &format!("/api/participants/{id}"));
    assert_eq!((s, st["position"].as_u64(), st["done"].as_bool()), (200, Some(1), Some(false)));
    // A quote in an answer is stored as text (parameterised SQL).
    let (s, _) = post(
        &base,
        &path,
        json!({"letter": "O", "position": 1, "answer": "O'); DROP TABLE responses; --", "confidence": 2, "duration_ms": 5}),
    );
    assert_eq!(s, 201);
    assert!(csv(&base).contains("DROP TABLE"));
}

#[test]
fn a_participant_finishes_and_cannot_answer_again() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    let (_, p) = post(&base, "/api/participants", json!({}));
    let id = p["id"].as_str().unwrap().to_string();
    let seq: Vec<char> = p["sequence"].as_str().unwrap().chars().collect();
    for (pos, &l) in seq.iter().enumerate() {
        let (s, st) = post(&base, &format!("/api/participants/{id}/presentations"), json!({"position": pos}));
        assert_eq!(s, 200, "{st}");
        assert_eq!(st["letter"], l.to_string());
        assert_eq!(st["stimulus"]["kind"], "path");
        assert_eq!((st["position"].as_u64(), st["total"].as_u64()), (Some(pos as u64), Some(4)), "{st}");
        assert!(st["question"].as_str().is_some_and(|q| !q.is_empty()) && st["trail_s"].is_number(), "{st}");
        let (s, st) = post(
            &base,
            &format!("/api/participants/{id}/responses"),
            json!({"letter": l.to_string(), "position": pos, "answer": "x", "confidence": 5, "duration_ms": 0}),
        );
        assert_eq!(s, 201, "{st}");
        assert_eq!(st["position"], pos + 1);
    }
    let (_, st) = get(&base, &format!("/api/participants/{id}"));
    assert_eq!(st["done"], true);
    let (s, _) = post(&base, &format!("/api/participants/{id}/responses"), answer('N', 4));
    assert_eq!(s, 409);
    // A duration longer than the server saw since showing the letter is refused.
    let (_, q) = post(&base, "/api/participants", json!({}));
    let qid = q["id"].as_str().unwrap();
    let l = q["sequence"].as_str().unwrap().chars().next().unwrap();
    post(&base, &format!("/api/participants/{qid}/presentations"), json!({"position": 0}));
    let (s, b) = post(
        &base,
        &format!("/api/participants/{qid}/responses"),
        json!({"letter": l.to_string(), "position": 0, "answer": "N", "confidence": 3, "duration_ms": 600_000}),
    );
    assert_eq!(s, 422, "{b}");
}

#[test]
fn admin_routes_need_the_token() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    for path in [
        "/api/admin/responses.csv",
        "/api/admin/responses.json",
        "/api/admin/participants.csv",
        "/api/admin/progress",
        "/api/admin/analysis.json",
        "/api/admin/boxplot.svg",
        "/api/admin/studies",
        "/admin",
        "/admin/analysis",
    ] {
        let r = client().get(format!("{base}{path}")).send().unwrap();
        assert_eq!(r.status().as_u16(), 401, "{path} without token");
        let r = client().get(format!("{base}{path}")).bearer_auth("wrong").send().unwrap();
        assert_eq!(r.status().as_u16(), 401, "{path} with a wrong token");
        let r = client().get(format!("{base}{path}")).bearer_auth(TOKEN).send().unwrap();
        assert_eq!(r.status().as_u16(), 200, "{path} with the token");
    }
    let r = client().post(format!("{base}/api/admin/studies")).json(&json!({})).send().unwrap();
    assert_eq!(r.status().as_u16(), 401);
    let r = client()
        .post(format!("{base}/api/admin/assets"))
        .header("content-type", "video/mp4")
        .body(vec![0u8; 10])
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 401);
    let text = csv(&base);
    assert_eq!(text.trim(), "participant_id,sequence,position,letter,answer,confidence,duration_ms");
    // Sign-in with the cookie.
    let c = reqwest::blocking::Client::builder().redirect(reqwest::redirect::Policy::none()).build().unwrap();
    let r = c.post(format!("{base}/admin/login")).form(&[("token", "wrong")]).send().unwrap();
    assert_eq!(r.status().as_u16(), 401);
    let r = c.post(format!("{base}/admin/login")).form(&[("token", TOKEN)]).send().unwrap();
    assert_eq!(r.status().as_u16(), 303);
    let cookie = r.headers()["set-cookie"].to_str().unwrap().split(';').next().unwrap().to_string();
    let r = c.get(format!("{base}/api/admin/progress")).header("cookie", cookie).send().unwrap();
    assert_eq!(r.status().as_u16(), 200);
}

#[test]
fn formula_answers_are_quoted_in_the_csv_and_raw_in_the_json_export() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    // One participant answers their four letters with what a spreadsheet would run.
    let answers = ["=HYPERLINK(\"http://x\",\"y\")", "+1", "-2+3", "@SUM(A1)"];
    let (_, p) = post(&base, "/api/participants", json!({}));
    let id = p["id"].as_str().unwrap().to_string();
    for (pos, (l, a)) in p["sequence"].as_str().unwrap().chars().zip(answers).enumerate() {
        let body =
            json!({"letter": l.to_string(), "position": pos, "answer": a, "confidence": 3, "duration_ms": 0});
        assert_eq!(post(&base, &format!("/api/participants/{id}/responses"), body).0, 201, "{a}");
    }
    let text = csv(&base);
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let cells: Vec<String> =
        rdr.records().flat_map(|r| r.unwrap().iter().map(str::to_string).collect::<Vec<_>>()).collect();
    assert_eq!(cells.len(), 4 * 7);
    let formulas: Vec<&String> =
        cells.iter().filter(|c| c.starts_with(['=', '+', '-', '@', '\t', '\r'])).collect();
    assert!(formulas.is_empty(), "CSV cells that start a formula: {formulas:?}");
    for a in answers {
        assert!(cells.contains(&format!("'{a}")), "{a} quoted in {text}");
    }
    // The CSV reads back to the answers as given (fls study analyze --csv).
    let rows = fls_study::analysis::read_csv(text.as_bytes(), "export").unwrap();
    assert_eq!(rows.iter().map(|r| r.answer.as_str()).collect::<Vec<_>>(), answers);
    // The JSON export keeps them raw.
    let r = client().get(format!("{base}/api/admin/responses.json")).bearer_auth(TOKEN).send().unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let j: Value = r.json().unwrap();
    assert_eq!((j["format"].as_str(), j["version"].as_u64()), (Some("fls-study-responses"), Some(1)));
    let got: Vec<(&str, u64, &str)> = j["responses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["participant_id"].as_str().unwrap(),
                x["position"].as_u64().unwrap(),
                x["answer"].as_str().unwrap(),
            )
        })
        .collect();
    let want: Vec<(&str, u64, &str)> =
        answers.iter().enumerate().map(|(i, a)| (id.as_str(), i as u64, *a)).collect();
    assert_eq!(got, want);
}

#[test]
fn admin_creates_a_williams_study_with_a_video_and_the_analysis_follows() {
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    let r = client()
        .post(format!("{base}/api/admin/assets?name=clip.webm"))
        .bearer_auth(TOKEN)
        .header("content-type", "video/webm")
        .body(vec![1u8, 2, 3, 4])
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    let asset: Value = r.json().unwrap();
    let body = json!({
        "name": "Williams NOSE", "letters": ["N", "O", "S", "E"], "design": "williams",
        "assignment": {"kind": "seeded_random", "seed": 7},
        "acceptance": {"synonyms": {"O": ["circular"]}, "eight_as_s": true},
        "stimuli": {"E": asset["stimulus"]},
    });
    let r = client().post(format!("{base}/api/admin/studies")).bearer_auth(TOKEN).json(&body).send().unwrap();
    assert_eq!(r.status().as_u16(), 201);
    let created: Value = r.json().unwrap();
    assert_eq!(created["config"]["sequences"], json!(["NOES", "OSNE", "SEON", "ENSO"]));
    // Seeded random permuted blocks: the first four participants get the four sequences.
    let mut seqs: Vec<String> = (0..4)
        .map(|_| post(&base, "/api/participants", json!({})).1["sequence"].as_str().unwrap().to_string())
        .collect();
    seqs.sort();
    assert_eq!(seqs, ["ENSO", "NOES", "OSNE", "SEON"]);
    // How each sequence was chosen is recorded.
    let r = client().get(format!("{base}/api/admin/participants.csv")).bearer_auth(TOKEN).send().unwrap();
    let text = r.text().unwrap();
    assert!(text.starts_with("participant_id,study_id,arrival,sequence,assignment"), "{text}");
    assert!(text.contains("seeded-random (seed 7, block 0)"), "{text}");
    // The video is served to participants.
    let (_, p) = post(&base, "/api/participants", json!({}));
    let id = p["id"].as_str().unwrap();
    let seq: Vec<char> = p["sequence"].as_str().unwrap().chars().collect();
    for (pos, &l) in seq.iter().enumerate() {
        let (_, st) = post(&base, &format!("/api/participants/{id}/presentations"), json!({"position": pos}));
        if l == 'E' {
            assert_eq!(st["stimulus"]["kind"], "video");
            let url = st["stimulus"]["url"].as_str().unwrap();
            let bytes = client().get(format!("{base}{url}")).send().unwrap().bytes().unwrap();
            assert_eq!(&bytes[..], &[1, 2, 3, 4]);
        }
        let ans = match l {
            'O' => "circular",
            'S' => "8",
            _ => "?",
        };
        let (s, _) = post(
            &base,
            &format!("/api/participants/{id}/responses"),
            json!({"letter": l.to_string(), "position": pos, "answer": ans, "confidence": 4, "duration_ms": 1000}),
        );
        assert_eq!(s, 201);
    }
    // The analysis uses the study's acceptance rules: O and S count, N and E do not.
    let r = client().get(format!("{base}/api/admin/analysis.json")).bearer_auth(TOKEN).send().unwrap();
    let rep: Value = r.json().unwrap();
    assert_eq!(rep["letters"]["O"]["detected"], 1);
    assert_eq!(rep["letters"]["S"]["detected"], 1);
    assert_eq!(rep["letters"]["N"]["detected"], 0);
    // A study the store does not have, or no id at all, is the request's mistake (422), not the
    // server's.
    for (query, message) in [("99", "no study 99"), ("last", "is not a study id")] {
        let r = client()
            .get(format!("{base}/api/admin/analysis.json?study={query}"))
            .bearer_auth(TOKEN)
            .send()
            .unwrap();
        assert_eq!(r.status().as_u16(), 422, "?study={query}");
        let body = r.text().unwrap();
        assert!(body.contains(message), "?study={query}: {body}");
    }
    // Beside people's rates: the machine's reading of each letter's stimulus (issue 15); E is a
    // video here, which has no light path to read.
    assert!(rep["legibility"]["E"].is_null(), "{}", rep["legibility"]);
    for l in ["N", "O", "S"] {
        let m = &rep["legibility"][l];
        assert_eq!(m["read"], l, "{l}: {m}");
        assert_eq!(m["rank"], 1, "{l}: {m}");
        let p = m["score"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0, "{l}: {m}");
    }
    let r = client().get(format!("{base}/admin/analysis")).bearer_auth(TOKEN).send().unwrap();
    let html = r.text().unwrap();
    assert!(html.contains("Per letter") && html.contains("<svg"), "{html}");
    assert!(html.contains("Machine reading") && html.contains("<td class=\"machine\">N ("), "{html}");
    // A bad study is refused with a message naming the field.
    let r = client()
        .post(format!("{base}/api/admin/studies"))
        .bearer_auth(TOKEN)
        .json(&json!({"letters": ["N", "O"], "sequences": ["NX"]}))
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 422);
    let e: Value = r.json().unwrap();
    assert!(e["error"].as_str().unwrap().contains("sequences"), "{e}");
}

#[test]
fn a_study_with_conditions_shows_each_letter_in_each_condition_equally_often() {
    // The letter drawn by one FLS or by two (issue 14): two conditions over N, O, S, E.
    let dir = tempfile::tempdir().unwrap();
    let base = start_server(&dir.path().join("s.db"));
    let mut condition_stimuli = serde_json::Map::new();
    for (letter, json) in fls_study::config::PAPER_TRAJECTORIES {
        condition_stimuli.insert(
            letter.into(),
            json!({
                "1 FLS": {"kind": "trajectory", "json": json},
                "2 FLSs": {"kind": "fleet", "trajectories": [json, json]},
            }),
        );
    }
    let body = json!({
        "name": "NOSE by 1 or 2 FLSs", "letters": ["N", "O", "S", "E"], "design": "cyclic",
        "conditions": ["1 FLS", "2 FLSs"], "condition_stimuli": condition_stimuli,
    });
    let r = client().post(format!("{base}/api/admin/studies")).bearer_auth(TOKEN).json(&body).send().unwrap();
    assert_eq!(r.status().as_u16(), 201, "{}", r.text().unwrap());
    // A letter missing in one condition is refused, naming both.
    let mut partial = body.clone();
    partial["condition_stimuli"]["E"].as_object_mut().unwrap().remove("2 FLSs");
    let r =
        client().post(format!("{base}/api/admin/studies")).bearer_auth(TOKEN).json(&partial).send().unwrap();
    assert_eq!(r.status().as_u16(), 422);
    let why: Value = r.json().unwrap();
    let why = why["error"].as_str().unwrap();
    assert!(why.contains("letter \"E\"") && why.contains("condition \"2 FLSs\""), "{why}");

    // Eight participants (four sequences × two rotations), each answering every letter.
    let mut shown: std::collections::BTreeMap<(char, &str), usize> = Default::default();
    for _ in 0..8 {
        let (_, p) = post(&base, "/api/participants", json!({}));
        let id = p["id"].as_str().unwrap().to_string();
        let seq: Vec<char> = p["sequence"].as_str().unwrap().chars().collect();
        let mut kinds = Vec::new();
        for (pos, &l) in seq.iter().enumerate() {
            let (s, st) =
                post(&base, &format!("/api/participants/{id}/presentations"), json!({"position": pos}));
            assert_eq!(s, 200);
            let kind = st["stimulus"]["kind"].as_str().unwrap().to_string();
            let condition = if kind == "paths" {
                assert_eq!(st["stimulus"]["paths"].as_array().unwrap().len(), 2);
                "2 FLSs"
            } else {
                assert_eq!(kind, "path");
                "1 FLS"
            };
            *shown.entry((l, condition)).or_default() += 1;
            kinds.push(condition);
            let (s, _) = post(&base, &format!("/api/participants/{id}/responses"), answer(l, pos));
            assert_eq!(s, 201);
        }
        assert_eq!(kinds.iter().filter(|k| **k == "1 FLS").count(), 2, "{kinds:?}: each condition twice");
    }
    assert_eq!(shown.len(), 8);
    assert!(shown.values().all(|&n| n == 4), "{shown:?}");
    // The export names each answer's condition, and the analysis has the factor.
    let text = csv(&base);
    assert!(text.lines().next().unwrap().ends_with(",condition"), "{text}");
    assert_eq!(text.lines().filter(|l| l.ends_with(",2 FLSs")).count(), 16);
    let r = client().get(format!("{base}/api/admin/analysis.json")).bearer_auth(TOKEN).send().unwrap();
    let rep: Value = r.json().unwrap();
    let c = &rep["conditions"];
    assert_eq!(c["by_condition"]["1 FLS"]["n"], 16, "{c}");
    assert_eq!(c["by_condition"]["2 FLSs"]["detected"], 16, "{c}");
    assert_eq!(c["by_letter"]["O"]["2 FLSs"]["n"], 4, "{c}");
    assert_eq!(c["chi_square"]["dof"], 1);
    assert_eq!(rep["legibility"]["N (2 FLSs)"]["read"], "N", "{}", rep["legibility"]);
    let page =
        client().get(format!("{base}/admin/analysis")).bearer_auth(TOKEN).send().unwrap().text().unwrap();
    assert!(page.contains("Per condition") && page.contains("Condition × detected"), "{page:.300}");
}
