//! The MAVLink frame reader fed arbitrary bytes (what a flight controller, a radio or a stranger
//! on the UDP port sends): fls-offboard's `link::FrameReader` over fls-mavlink's ArduPilot dialect,
//! read to the end of the bytes, every frame decoded and re-encoded.
//!
//! Random bytes almost never carry a valid CRC, so the payload decoders would be reached only by
//! the seeds. An input whose first byte is odd is therefore a list of frames to build — message
//! (one of the dialect's), flags, length, payload, each framed with the right CRC — interleaved
//! with raw bytes; an even first byte feeds the rest to the reader as it is.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

/// Every message id of ArduPilot's dialect (the ones whose CRC_EXTRA fls-mavlink knows).
fn dialect_ids() -> &'static [u32] {
    static IDS: OnceLock<Vec<u32>> = OnceLock::new();
    IDS.get_or_init(|| (0..=u16::MAX as u32).filter(|&id| fls_mavlink::crc_extra(id).is_some()).collect())
}

/// The bytes to feed: `data` as it is, or frames built from it (see the module comment).
fn stream(data: &[u8]) -> Vec<u8> {
    let Some((&mode, mut rest)) = data.split_first() else { return Vec::new() };
    if mode % 2 == 0 {
        return rest.to_vec();
    }
    let ids = dialect_ids();
    let mut out = Vec::new();
    let mut seq = 0u8;
    while let [select, flags, len, tail @ ..] = rest {
        let n = (*len as usize).min(tail.len());
        let (payload, tail) = tail.split_at(n);
        rest = tail;
        if *select == 0xFF {
            // Raw bytes between frames: noise on the wire, a frame cut short, another dialect.
            out.extend_from_slice(payload);
            continue;
        }
        let id = ids[*select as usize % ids.len()];
        let start = out.len();
        out.push(0xFD);
        out.push(payload.len() as u8);
        out.push(*flags);
        out.push(0);
        out.push(seq);
        out.extend_from_slice(&[1, 1]);
        out.extend_from_slice(&id.to_le_bytes()[..3]);
        out.extend_from_slice(payload);
        let extra = fls_mavlink::crc_extra(id).unwrap_or(0);
        let crc = fls_mavlink::calculate_crc(&out[start + 1..], extra);
        out.extend_from_slice(&crc.to_le_bytes());
        if flags & 0x01 != 0 {
            // A signed frame: 13 bytes of signature follow (link id, timestamp, signature).
            let n = 13.min(rest.len());
            out.extend_from_slice(&rest[..n]);
            rest = &rest[n..];
        }
        seq = seq.wrapping_add(1);
    }
    out
}

fuzz_target!(|data: &[u8]| {
    let bytes = stream(data);
    let mut reader = fls_offboard::link::FrameReader::new(bytes.as_slice());
    // Each frame takes at least 12 bytes, so a reader returning more frames than there are bytes
    // would be looping without consuming its input.
    for _ in 0..=bytes.len() {
        match reader.next_any(|raw| assert!(!raw.is_empty(), "an empty raw frame")) {
            Ok(Some((header, message))) => {
                let _ = fls_offboard::link::encode(header, &message);
            }
            Ok(None) => {}
            Err(_) => return,
        }
    }
    panic!("the reader returned more frames than there are bytes");
});
