//! The study server's JSON request bodies, decoded and checked as the handlers do before anything
//! touches the database: an answer (`POST /api/participants/{id}/responses`, `NewResponse`), a
//! presentation (`{"position": N}`) and a new study (`POST /api/admin/studies`: a `StudyConfig`
//! with an optional `design`, validated, which compiles every stimulus it carries).
//!
//! The first byte picks the body kind, so one corpus holds all three.
#![no_main]

use libfuzzer_sys::fuzz_target;
use serde::Deserialize;

/// The admin's new-study body, as `server::CreateStudy` (private to the handler) declares it.
#[derive(Deserialize)]
struct CreateStudy {
    #[serde(flatten)]
    config: fls_study::StudyConfig,
    design: Option<String>,
}

/// The presentation body, as `server::PresentBody` declares it.
#[derive(Deserialize)]
struct PresentBody {
    #[allow(dead_code)]
    position: i64,
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, body)) = data.split_first() else { return };
    match kind % 3 {
        0 => {
            let _ = serde_json::from_slice::<fls_study::store::NewResponse>(body);
        }
        1 => {
            let _ = serde_json::from_slice::<PresentBody>(body);
        }
        _ => {
            let Ok(CreateStudy { mut config, design }) = serde_json::from_slice(body) else { return };
            if let Some(design) = design {
                let letters: Vec<char> = config.letters.iter().filter_map(|l| l.chars().next()).collect();
                let sequences = match design.as_str() {
                    "cyclic" => fls_study::design::cyclic_latin_square(&letters),
                    "williams" => fls_study::design::williams_design(&letters),
                    _ => return,
                };
                match sequences {
                    Ok(s) => config.sequences = s,
                    Err(_) => return,
                }
            }
            if config.validate().is_ok() {
                let _ = serde_json::to_string(&config);
            }
        }
    }
});
