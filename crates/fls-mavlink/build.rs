//! Generates the Rust types of `definitions/ardupilot.xml` (module `ardupilot`, by mavlink-bindgen)
//! and the table of `definitions/crc_extra.txt` (every message's CRC_EXTRA) into `OUT_DIR`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(out_dir) = std::env::var_os("OUT_DIR").map(PathBuf::from) else {
        eprintln!("OUT_DIR is not set: run this build script through cargo");
        return ExitCode::FAILURE;
    };
    let definitions = Path::new("definitions/ardupilot.xml");
    match mavlink_bindgen::generate(mavlink_bindgen::XmlDefinitions::Files(vec![definitions]), &out_dir) {
        Ok(generated) => mavlink_bindgen::emit_cargo_build_messages(&generated),
        Err(e) => {
            eprintln!("{}: {e}", definitions.display());
            return ExitCode::FAILURE;
        }
    }
    // The generator's own `mod.rs` puts each dialect behind a `dialect-<name>` feature; the one
    // dialect here is always there.
    if let Err(e) = std::fs::write(out_dir.join("dialect.rs"), "pub mod ardupilot;\n") {
        eprintln!("writing dialect.rs: {e}");
        return ExitCode::FAILURE;
    }
    // The generated code has optional derives behind features this crate does not offer.
    println!("cargo::rustc-check-cfg=cfg(feature, values(\"serde\", \"arbitrary\", \"ts-rs\"))");

    let table = Path::new("definitions/crc_extra.txt");
    println!("cargo::rerun-if-changed={}", table.display());
    match crc_table(table) {
        Ok(code) => match std::fs::write(out_dir.join("crc_extra.rs"), code) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("writing crc_extra.rs: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("{}: {e}", table.display());
            ExitCode::FAILURE
        }
    }
}

/// `CRC_EXTRA: &[(id, crc_extra)]`, sorted by id, from the lines "ID CRC_EXTRA NAME".
fn crc_table(path: &Path) -> Result<String, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.starts_with('#') && !l.trim().is_empty()) {
        let mut words = line.split_whitespace();
        let id = words.next().and_then(|w| w.parse::<u32>().ok());
        let crc = words.next().and_then(|w| w.parse::<u8>().ok());
        match (id, crc, words.next()) {
            (Some(id), Some(crc), Some(_name)) => rows.push((id, crc)),
            _ => return Err(format!("line {}: {line:?} is not \"ID CRC_EXTRA NAME\"", n + 1)),
        }
    }
    rows.sort_unstable();
    if let Some(w) = rows.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(format!("message id {} is listed twice", w[0].0));
    }
    let mut code = String::from("/// Every message of the dialect: (id, CRC_EXTRA), sorted by id.\n");
    code.push_str("pub(crate) const CRC_EXTRA: &[(u32, u8)] = &[\n");
    for (id, crc) in rows {
        let _ = writeln!(code, "    ({id}, {crc}),");
    }
    code.push_str("];\n");
    Ok(code)
}
