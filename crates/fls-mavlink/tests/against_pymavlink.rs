//! The subset speaks ArduPilot's dialect byte for byte: pymavlink, an independent implementation
//! with its own copy of the definitions, must agree on every message's id, name, CRC_EXTRA and
//! fields (names, types, order, extensions), on every enum entry's value and on the CRC_EXTRA of
//! every message the reader checks, and must decode without a CRC error a stream of all the
//! messages as this crate encodes them.
//!
//! pymavlink is required (scripts/test installs it): a missing one fails the test, it never skips.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use fls_mavlink::ardupilot::MavMessage;
use fls_mavlink::{MavHeader, Message};

/// The check on pymavlink's side: reads `{"xml", "messages": [[id, name, crc]], "stream"}` (the
/// stream as a list of byte values) and prints one JSON object of what it found.
const CHECK: &str = r##"
import json, sys
import xml.etree.ElementTree as ET
from pymavlink.dialects.v20 import ardupilotmega as mav

job = json.load(sys.stdin)
problems, enum_entries, enum_unknown = [], 0, 0
for mid, name, crc in job["messages"]:
    cls = mav.mavlink_map.get(mid)
    if cls is None or cls.msgname != name:
        problems.append(f"id {mid}: {name} here, {getattr(cls, 'msgname', None)} in pymavlink")
    elif cls.crc_extra != crc:
        problems.append(f"{name}: CRC_EXTRA {crc} here, {cls.crc_extra} in pymavlink")

root = ET.parse(job["xml"]).getroot()
by_name = {c.msgname: c for c in mav.mavlink_map.values()}
for m in root.iter("message"):
    cls = by_name[m.get("name")]
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    ours = [(f.get("name"), f.get("type").replace("_mavlink_version", "")) for f in m.iter("field")]
    theirs = [(n, t + (f"[{lengths[n]}]" if lengths[n] else "")) for n, t in zip(cls.fieldnames, cls.fieldtypes)]
    if ours != theirs:
        problems.append(f"{m.get('name')}: fields {ours} here, {theirs} in pymavlink")
for e in root.iter("enum"):
    known = {v.name: k for k, v in mav.enums.get(e.get("name"), {}).items()}
    for entry in e.iter("entry"):
        enum_entries += 1
        value = int(entry.get("value"), 0)
        if entry.get("name") not in known:
            enum_unknown += 1
        elif known[entry.get("name")] != value:
            problems.append(f"{entry.get('name')} = {value} here, {known[entry.get('name')]} in pymavlink")

table_rows, table_unknown = 0, 0
for line in open(job["crc_table"]):
    if line.startswith("#"):
        continue
    mid, crc, name = line.split()
    table_rows += 1
    cls = mav.mavlink_map.get(int(mid))
    if cls is None:
        table_unknown += 1
    elif (cls.msgname, cls.crc_extra) != (name, int(crc)):
        problems.append(f"crc_extra.txt: {mid} {name} {crc} here, {cls.msgname} {cls.crc_extra} in pymavlink")

decoder = mav.MAVLink(None)
decoded = [m.get_type() for m in decoder.parse_buffer(bytes(job["stream"])) or []]
print(json.dumps({"problems": problems, "decoded": decoded,
                  "enum_entries": enum_entries, "enum_unknown": enum_unknown,
                  "table_rows": table_rows, "table_unknown": table_unknown}))
"##;

#[test]
fn pymavlink_agrees_on_every_message_and_enum_and_decodes_what_we_encode() {
    let ids = MavMessage::all_ids();
    assert_eq!(ids.len(), 26, "the subset's messages");
    let mut messages = Vec::new();
    let mut stream = Vec::new();
    let mut names = Vec::new();
    for (sequence, &id) in ids.iter().enumerate() {
        let Some(message) = MavMessage::default_message_from_id(id) else {
            panic!("no default message for id {id}");
        };
        let header = MavHeader { system_id: 1, component_id: 1, sequence: sequence as u8 };
        fls_mavlink::write_v2_msg(&mut stream, header, &message).expect("writing into a Vec");
        messages.push(serde_json::json!([id, message.message_name(), MavMessage::extra_crc(id)]));
        names.push(message.message_name().to_string());
    }
    let definitions = Path::new(env!("CARGO_MANIFEST_DIR")).join("definitions");
    let job = serde_json::json!({
        "xml": definitions.join("ardupilot.xml"),
        "crc_table": definitions.join("crc_extra.txt"),
        "messages": messages,
        "stream": stream,
    });

    let child = Command::new("python3")
        .args(["-c", CHECK])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(mut child) = child else { panic!("python3 is missing: run scripts/test") };
    child.stdin.take().expect("piped stdin").write_all(job.to_string().as_bytes()).expect("writing the job");
    let out = child.wait_with_output().expect("waiting for python3");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("No module named 'pymavlink'"),
        "pymavlink is missing: run scripts/test, or `python3 -m pip install pymavlink`"
    );
    assert!(out.status.success(), "the pymavlink check failed: {stderr}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the check's JSON");

    assert_eq!(report["problems"], serde_json::json!([]), "disagreements with pymavlink");
    assert_eq!(report["decoded"], serde_json::json!(names), "pymavlink decodes each message we encode");
    let entries = report["enum_entries"].as_u64().unwrap_or(0);
    let enum_unknown = report["enum_unknown"].as_u64().unwrap_or(u64::MAX);
    // Entries newer than pymavlink's copy of the definitions are allowed, not many: the two are
    // copies of the same project's files.
    assert!(
        entries > 400 && enum_unknown * 20 < entries,
        "{enum_unknown} of {entries} enum entries unknown to pymavlink"
    );
    let rows = report["table_rows"].as_u64().unwrap_or(0);
    let unknown = report["table_unknown"].as_u64().unwrap_or(u64::MAX);
    assert!(
        rows > 300 && unknown * 10 < rows,
        "{unknown} of {rows} messages of crc_extra.txt unknown to pymavlink"
    );
    eprintln!("pymavlink agrees: 26 messages, {entries} enum entries ({enum_unknown} newer than its copy), {rows} CRC_EXTRA ({unknown} newer)");
}
