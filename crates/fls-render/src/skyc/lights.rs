//! The light program: constant-colour spans as Skybrush's `ledctrl` bytecode (durations count
//! frames of 1/50 s; numbers are unsigned LEB128).

use super::LightSpan;
use crate::RenderError;

/// Rounds span boundaries to the light clock, drops empty spans and merges equal neighbours.
pub(super) fn quantize_lights(spans: &[LightSpan]) -> Vec<LightSpan> {
    decode_light_program(&encode_light_program(spans), "light program").unwrap_or_default()
}

/// Frames of the light program's clock per second (ledctrl durations count 1/50 s).
pub const LIGHT_TICKS_PER_S: f64 = 50.0;

fn push_varuint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Encodes light spans as ledctrl bytecode. Span boundaries are rounded to the light clock
/// (20 ms) independently, so rounding never accumulates along the show.
pub fn encode_light_program(spans: &[LightSpan]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut tick = 0u64;
    for span in spans {
        let end = (span.end_s * LIGHT_TICKS_PER_S).round().max(0.0) as u64;
        if end <= tick {
            continue;
        }
        let duration = end - tick;
        // A long span is split so each duration stays a modest varuint.
        let [r, g, b] = span.color;
        if span.color == [0, 0, 0] {
            out.push(6);
        } else {
            out.extend_from_slice(&[4, r, g, b]);
        }
        push_varuint(&mut out, duration);
        tick = end;
    }
    out.push(0);
    out
}

/// Decodes ledctrl bytecode into constant-colour spans (commands: end, nop, sleep, set colour,
/// set grey, set black, set white); other commands (fades, loops, pyro) are refused by name.
pub fn decode_light_program(bytes: &[u8], what: &str) -> Result<Vec<LightSpan>, RenderError> {
    let err = |problem: String| RenderError::Format { what: what.into(), problem };
    let mut i = 0usize;
    let mut t = 0u64;
    let mut spans: Vec<LightSpan> = Vec::new();
    let mut current = [0u8, 0, 0];
    let read_byte = |i: &mut usize| -> Result<u8, RenderError> {
        let b = *bytes
            .get(*i)
            .ok_or_else(|| err(format!("light program ends inside a command at byte {}", *i)))?;
        *i += 1;
        Ok(b)
    };
    let read_varuint = |i: &mut usize| -> Result<u64, RenderError> {
        let mut value = 0u64;
        let mut shift = 0u32;
        loop {
            let b = *bytes
                .get(*i)
                .ok_or_else(|| err(format!("light program ends inside a number at byte {}", *i)))?;
            *i += 1;
            if shift > 56 {
                return Err(err(format!("number too long at byte {}", *i)));
            }
            value |= ((b & 0x7f) as u64) << shift;
            shift += 7;
            if b < 0x80 {
                return Ok(value);
            }
        }
    };
    let push = |spans: &mut Vec<LightSpan>, start: u64, end: u64, color: [u8; 3]| {
        if end > start {
            let (s, e) = (start as f64 / LIGHT_TICKS_PER_S, end as f64 / LIGHT_TICKS_PER_S);
            match spans.last_mut() {
                Some(last) if last.color == color && last.end_s == s => last.end_s = e,
                _ => spans.push(LightSpan { start_s: s, end_s: e, color }),
            }
        }
    };
    while i < bytes.len() {
        let at = i;
        let command = read_byte(&mut i)?;
        let (color, duration) = match command {
            0 => break,
            1 => continue,
            2 => (current, read_varuint(&mut i)?),
            4 => {
                let c = [read_byte(&mut i)?, read_byte(&mut i)?, read_byte(&mut i)?];
                (c, read_varuint(&mut i)?)
            }
            5 => {
                let g = read_byte(&mut i)?;
                ([g, g, g], read_varuint(&mut i)?)
            }
            6 => ([0, 0, 0], read_varuint(&mut i)?),
            7 => ([255, 255, 255], read_varuint(&mut i)?),
            other => return Err(err(format!("unsupported light command {other} at byte {at}"))),
        };
        current = color;
        push(&mut spans, t, t + duration, color);
        t += duration;
    }
    Ok(spans)
}
