#!/usr/bin/env python3
"""Write the MAVLink definitions of the messages fls speaks, and the CRC_EXTRA of every message.

Usage: tools/subset.py DEFINITIONS_DIR DIALECT.xml OUT_DIR MESSAGE...

DEFINITIONS_DIR is a folder of MAVLink XML definitions (`message_definitions/v1.0` of the MAVLink
project, as the `mavlink` crate or pymavlink ship it); DIALECT.xml the dialect to start from, with
its includes followed. Writes two files into OUT_DIR:

- `ardupilot.xml`: what the wire format and the Rust code generator need of the named messages and
  nothing else: each with its id and its fields in order (type, name, enum, display, and the
  extensions marker), and every enum those fields name, whole (all its entries, merged over the
  included files, so a value the autopilot may send still parses). Descriptions are dropped.
- `crc_extra.txt`: "ID CRC_EXTRA NAME" for every message of the dialect, so a reader can check (and
  keep whole, e.g. in a .tlog) a frame of a message it does not decode.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

SIZES = {"int64_t": 8, "uint64_t": 8, "double": 8, "int32_t": 4, "uint32_t": 4, "float": 4,
         "int16_t": 2, "uint16_t": 2, "int8_t": 1, "uint8_t": 1, "char": 1,
         "uint8_t_mavlink_version": 1}


def load(folder, name, seen, files):
    if name in seen:
        return
    seen.add(name)
    root = ET.parse(folder / name).getroot()
    for inc in root.findall("include"):
        load(folder, inc.text.strip(), seen, files)
    files.append((name, root))


def x25(data, crc=0xFFFF):
    """The CRC-16/MCRF4XX MAVLink frames use, over `data`."""
    for byte in data:
        tmp = byte ^ (crc & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def crc_extra(message):
    """A message's CRC_EXTRA: its name and its base fields in wire order (largest type first)."""
    fields = []
    for child in message:
        if child.tag == "extensions":
            break
        if child.tag == "field":
            fields.append(child)
    base = lambda f: f.get("type").split("[")[0]
    fields.sort(key=lambda f: -SIZES[base(f)])  # stable: equal sizes keep their order
    crc = x25((message.get("name") + " ").encode())
    for f in fields:
        crc = x25((base(f).replace("_mavlink_version", "") + " ").encode(), crc)
        crc = x25((f.get("name") + " ").encode(), crc)
        if "[" in f.get("type"):
            crc = x25(bytes([int(f.get("type").split("[")[1].rstrip("]"))]), crc)
    return (crc & 0xFF) ^ (crc >> 8)


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    folder, dialect, out_dir, wanted = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]), sys.argv[4:]
    files = []
    load(folder, dialect, set(), files)

    messages = {}
    enums = {}
    for _, root in files:
        for m in root.iter("message"):
            messages[m.get("name")] = m
        for e in root.iter("enum"):
            entry = enums.setdefault(e.get("name"), {"bitmask": False, "entries": {}})
            entry["bitmask"] |= e.get("bitmask") == "true"
            for x in e.findall("entry"):
                entry["entries"].setdefault(x.get("name"), x.get("value"))

    missing = [w for w in wanted if w not in messages]
    if missing:
        sys.exit(f"no such message in {dialect} and its includes: {', '.join(missing)}")

    out = ET.Element("mavlink")
    ET.SubElement(out, "version").text = "3"
    enums_out = ET.SubElement(out, "enums")
    msgs_out = ET.SubElement(out, "messages")
    used = []
    for name in sorted(wanted, key=lambda n: int(messages[n].get("id"))):
        m = messages[name]
        mo = ET.SubElement(msgs_out, "message", id=m.get("id"), name=name)
        for child in m:
            if child.tag == "extensions":
                ET.SubElement(mo, "extensions")
            elif child.tag == "field":
                attrs = {k: child.get(k) for k in ("type", "name", "enum", "display") if child.get(k)}
                ET.SubElement(mo, "field", attrs)
                if child.get("enum") and child.get("enum") not in used:
                    used.append(child.get("enum"))
    for name in sorted(used):
        e = enums[name]
        eo = ET.SubElement(enums_out, "enum", name=name, **({"bitmask": "true"} if e["bitmask"] else {}))
        for entry, value in e["entries"].items():
            ET.SubElement(eo, "entry", value=value, name=entry)
    ET.indent(out)

    command = ["tools/subset.py DEFINITIONS_DIR", dialect, "OUT_DIR"]
    lines, line = [], "   "
    for word in command + sorted(wanted):
        if len(line) + len(word) > 92:
            lines.append(line + " \\")
            line = "     "
        line += " " + word
    lines.append(line)
    rerun = "\n".join(lines)
    (out_dir / "ardupilot.xml").write_text(
        '<?xml version="1.0"?>\n<!--\n'
        f"  The MAVLink messages fls sends and reads, and every enum their fields name: a subset of\n"
        f"  ArduPilot's dialect ({dialect} with its includes; pymavlink agrees on every id, field,\n"
        f"  CRC_EXTRA and enum value: tests/against_pymavlink.rs). Written by tools/subset.py:\n\n"
        f"{rerun}\n\n"
        "  Names, ids, field types and order are the protocol's (they give each message its CRC_EXTRA);\n"
        "  descriptions are left out. To speak another message, add its name to that command and rerun it.\n"
        "-->\n" + ET.tostring(out, encoding="unicode") + "\n")

    crcs = sorted((int(m.get("id")), crc_extra(m), name) for name, m in messages.items())
    (out_dir / "crc_extra.txt").write_text(
        f"# Every message of {dialect} with its includes: id, CRC_EXTRA, name (tools/subset.py).\n"
        + "".join(f"{i} {c} {n}\n" for i, c, n in crcs))


main()
