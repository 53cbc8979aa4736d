//! The MAVLink messages fls speaks: what `fls fly` sends to ArduPilot (or to `fls sim serve`) and
//! reads back, and what the stand-in answers.
//!
//! [`ardupilot`] is generated at build time by `mavlink-bindgen` from `definitions/ardupilot.xml`:
//! the 26 messages the code uses, out of ArduPilot's dialect (`ardupilotmega.xml` and its
//! includes), with every enum their fields name complete. The wire format is the dialect's: the
//! same ids, fields and CRC_EXTRA (checked against pymavlink in `tests/against_pymavlink.rs`), so
//! any ArduPilot or MAVLink peer understands these messages.
//!
//! [`Ardupilot`] reads a link as the whole dialect: it knows the CRC_EXTRA of all its messages
//! (`definitions/crc_extra.txt`), so every frame ArduPilot sends is checked and can be kept whole
//! (a `.tlog`), and decodes the subset; a frame of another message decodes to
//! [`error::ParserError::UnknownMessage`], which readers skip.
//!
//! Why not the `mavlink` crate's generated dialect: it compiles all 325 messages of ArduPilot's
//! dialect and cannot leave any out (and with `mav2-message-extensions` it builds the code
//! generator a second time, as a normal dependency): a cold release build of `fls` took ≈ 13 s
//! longer on 2 cores (docs/benchmarks.md). The framing, readers, writers and traits are the
//! `mavlink-core` crate's, re-exported here: `fls_mavlink::MavHeader`, `fls_mavlink::write_v2_msg`
//! and so on are the items `mavlink::` names.

use std::convert::Infallible;

pub use mavlink_core::*;

/// The generated code: no documentation (the definitions carry no descriptions) and the code
/// generator's style (the protocol's names: `MAV_CMD_...`, `HEARTBEAT_DATA`).
#[allow(
    missing_docs,
    non_camel_case_types,
    non_snake_case,
    clippy::all,
    clippy::unwrap_used,
    clippy::expect_used,
    unused_qualifications
)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/dialect.rs"));
    include!(concat!(env!("OUT_DIR"), "/crc_extra.rs"));
}

pub use generated::ardupilot;

pub mod serial;

/// The CRC_EXTRA of any message of ArduPilot's dialect (`None` for an id it does not have).
pub fn crc_extra(message_id: u32) -> Option<u8> {
    let table = generated::CRC_EXTRA;
    table.binary_search_by_key(&message_id, |&(id, _)| id).ok().map(|i| table[i].1)
}

/// ArduPilot's dialect for reading: every message's frame is checked ([`crc_extra`]); the
/// subset's messages decode to [`ardupilot::MavMessage`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Ardupilot;

impl Dialect for Ardupilot {
    type Message = ardupilot::MavMessage;
    type EncodeError = Infallible;

    fn message_id(&self, message: &Self::Message) -> u32 {
        message.message_id()
    }

    fn extra_crc(&self, message_id: u32) -> Option<u8> {
        crc_extra(message_id)
    }

    fn decode(
        &self,
        version: MavlinkVersion,
        message_id: u32,
        payload: &[u8],
    ) -> Result<Self::Message, error::ParserError> {
        <ardupilot::MavMessage as Message>::parse(version, message_id, payload)
    }

    fn encode(
        &self,
        version: MavlinkVersion,
        message: &Self::Message,
        payload: &mut [u8],
    ) -> Result<usize, Self::EncodeError> {
        Ok(message.ser(version, payload))
    }
}

/// The bytes of a frame as it came off the link (header, payload, checksum and any signature).
pub fn raw_bytes(frame: &MAVLinkMessageRaw) -> &[u8] {
    match frame {
        MAVLinkMessageRaw::V1(f) => f.raw_bytes(),
        MAVLinkMessageRaw::V2(f) => f.raw_bytes(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardupilot::MavMessage;

    #[test]
    fn the_subset_and_the_table_agree_and_the_table_covers_more() {
        for id in MavMessage::all_ids() {
            assert_eq!(crc_extra(*id), Some(MavMessage::extra_crc(*id)), "message {id}");
        }
        assert!(generated::CRC_EXTRA.len() > 300, "{}", generated::CRC_EXTRA.len());
        // RAW_IMU (27) and VFR_HUD (74), which ArduPilot streams and fls does not decode.
        assert_eq!(crc_extra(27), Some(144));
        assert_eq!(crc_extra(74), Some(20));
        assert_eq!(crc_extra(9_999_999), None);
    }
}
