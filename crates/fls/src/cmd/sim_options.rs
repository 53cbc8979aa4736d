//! Simulator options shared by `fls illuminate` and `fls sim serve`.

use std::path::Path;

use anyhow::Result;
use fls_sim::Params;

use crate::exit::bad_input;

/// Parses `--localization-blackout START_S:DURATION_S` (simulation seconds).
pub fn parse_blackout(text: &str) -> Result<(f64, f64)> {
    let bad =
        || bad_input(format!("--localization-blackout {text:?}: expected START_S:DURATION_S, e.g. 25:2"));
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let duration: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(start.is_finite() && start >= 0.0) {
        return Err(bad_input(format!("--localization-blackout: START_S must be ≥ 0, got {start}")));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(bad_input(format!("--localization-blackout: DURATION_S must be > 0, got {duration}")));
    }
    Ok((start, duration))
}

/// The autopilot parameters of `--params FILE`, or the built-in FLS v5.3 file.
pub fn load_params(path: Option<&Path>) -> Result<Params> {
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| bad_input(format!("--params {}: cannot read the file: {e}", path.display())))?;
            Params::parse(&text).map_err(|e| bad_input(format!("--params {}: {e}", path.display())))
        }
        None => Ok(Params::fls_default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackout_forms() {
        assert_eq!(parse_blackout("25:2").unwrap(), (25.0, 2.0));
        for bad in ["25", "a:2", "-1:2", "3:0", "3:inf"] {
            assert_eq!(crate::exit::code_for(&parse_blackout(bad).unwrap_err()), 2, "{bad}");
        }
    }
}
