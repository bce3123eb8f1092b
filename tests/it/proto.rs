//! The standard part of `proto/bathyplan.xml` against pymavlink's common dialect, read by
//! pymavlink's own XML parser: CRC extras, field names, types, units, enums and wire order of
//! every message, and the names and values of every enum entry (which no CRC covers).

use bathyplan::link::dialect::MavMessage;
use mavlink_core::Message;

use crate::common::run_python;

/// Prints `msg ID CRC_FROM_OUR_XML CRC_OF_COMMON` per standard message, `enum NAME ENTRIES`
/// per standard enum, and a `mismatch ...` line for every difference from common.
const PY_COMPARE: &str = r#"
import os, sys
os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as theirs
from pymavlink.generator import mavparse
ours = mavparse.MAVXML(sys.argv[1], "2.0")
for msg in ours.message:
    if msg.name.startswith("BATHYPLAN_"):
        continue
    cls = theirs.mavlink_map.get(msg.id)
    if cls is None or cls.msgname != msg.name:
        print("mismatch", msg.id, msg.name, "is not in common under that id")
        continue
    print("msg", msg.id, msg.crc_extra, cls.crc_extra)
    mine = [(f.name, f.type, f.array_length, f.units.strip("[]"), f.enum) for f in msg.fields]
    common = [(n, t.split("[")[0], a, cls.fieldunits_by_name.get(n, ""), cls.fieldenums_by_name.get(n, ""))
              for n, t, a in zip(cls.fieldnames, cls.fieldtypes, cls.array_lengths)]
    if mine != common:
        print("mismatch", msg.name, "fields", mine, "common:", common)
    if list(msg.ordered_fieldnames) != list(cls.ordered_fieldnames):
        print("mismatch", msg.name, "wire order")
for enum in ours.enum:
    if enum.name.startswith("BATHYPLAN_"):
        continue
    if enum.name not in theirs.enums:
        print("mismatch enum", enum.name, "is not in common")
        continue
    mine = {e.name: e.value for e in enum.entry if not e.end_marker}
    common = {e.name: v for v, e in theirs.enums[enum.name].items() if not e.name.endswith("_ENUM_END")}
    wrong = {k: v for k, v in mine.items() if common.get(k) != v}
    if wrong:
        print("mismatch enum", enum.name, "entries unlike common:", wrong)
    # MAV_CMD is cut to the survey commands on purpose; every other enum is whole.
    if enum.name != "MAV_CMD" and set(common) - set(mine):
        print("mismatch enum", enum.name, "lacks", sorted(set(common) - set(mine)))
    print("enum", enum.name, len(mine))
"#;

/// The comparison's output for the dialect file at `xml`.
fn compare(xml: &std::path::Path) -> String {
    run_python(PY_COMPARE, &[xml.to_str().unwrap()])
}

const XML: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/proto/bathyplan.xml");

#[test]
fn standard_part_of_our_xml_matches_pymavlink_common() {
    let out = compare(XML.as_ref());
    let mismatches: Vec<&str> = out.lines().filter(|l| l.starts_with("mismatch")).collect();
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
    let mut messages = 0;
    for line in out.lines().filter(|l| l.starts_with("msg ")) {
        let v: Vec<u32> = line[4..].split(' ').map(|x| x.parse().unwrap()).collect();
        let (id, ours, common) = (v[0], v[1], v[2]);
        assert_eq!(
            ours, common,
            "id {id}: CRC extra of our XML (pymavlink) vs common"
        );
        // A third computation: the one mavlink-bindgen compiled into our codec.
        assert_eq!(
            ours,
            MavMessage::extra_crc(id) as u32,
            "id {id}: bindgen vs pymavlink"
        );
        messages += 1;
    }
    assert_eq!(messages, 18, "{out}");
    let enums = out.lines().filter(|l| l.starts_with("enum ")).count();
    assert_eq!(enums, 14, "{out}");
}

/// The comparison does catch what it is there for: an enum value, a field type, a lost
/// extension marker.
#[test]
fn the_comparison_sees_a_changed_wire_fact() {
    let xml = std::fs::read_to_string(XML).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            r#"value="3" name="GPS_FIX_TYPE_3D_FIX""#,
            r#"value="9" name="GPS_FIX_TYPE_3D_FIX""#,
            "mismatch enum GPS_FIX_TYPE",
        ),
        (
            r#"<field type="uint16_t" name="hdg""#,
            r#"<field type="int16_t" name="hdg""#,
            "mismatch GLOBAL_POSITION_INT fields",
        ),
        (
            "<field type=\"uint8_t\" name=\"severity\"",
            "<field type=\"uint8_t\" name=\"level\"",
            "mismatch STATUSTEXT fields",
        ),
    ];
    for (from, to, want) in cases {
        assert_eq!(xml.matches(from).count(), 1, "{from}");
        let path = dir.path().join("mutant.xml");
        std::fs::write(&path, xml.replace(from, to)).unwrap();
        let out = compare(&path);
        assert!(out.contains(want), "{from} → {to}:\n{out}");
    }
    // Dropping COMMAND_ACK's extension marker makes its extensions part of the CRC.
    let ack = xml.find(r#"name="COMMAND_ACK""#).unwrap();
    let marker = ack + xml[ack..].find("<extensions />").unwrap();
    let cut = format!(
        "{}{}",
        &xml[..marker],
        &xml[marker + "<extensions />".len()..]
    );
    let path = dir.path().join("mutant.xml");
    std::fs::write(&path, cut).unwrap();
    let out = compare(&path);
    let line = out.lines().find(|l| l.starts_with("msg 77 ")).unwrap();
    let v: Vec<&str> = line.split(' ').collect();
    assert_ne!(v[2], v[3], "{line}");
}
