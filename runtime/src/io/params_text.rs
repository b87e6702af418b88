//! `bentaxis params`: the parameter set in SI, as JSON or as a TOML parameter file
//! that loads back.

use generated::{PARAMS, Params};
use std::io::Write;

/// `{"R": {"value": 0.039, "unit": "m", "derived": false, "doc": "..."}, ...}`; a
/// family's parameter that some member has its own value of adds
/// `"members": {"3": 0.252}`.
pub fn params_json(p: &Params, out: &mut dyn Write) -> std::io::Result<()> {
    let own = p.member_values();
    let mut map = serde_json::Map::new();
    for (info, v) in PARAMS.iter().zip(p.values()) {
        let mut entry = serde_json::Map::new();
        entry.insert("value".into(), serde_json::json!(v));
        entry.insert("unit".into(), serde_json::json!(info.unit));
        entry.insert("derived".into(), serde_json::json!(info.derived));
        entry.insert("doc".into(), serde_json::json!(info.doc));
        let members: serde_json::Map<String, serde_json::Value> = own
            .iter()
            .filter(|(name, _, _)| *name == info.name)
            .map(|(_, member, v)| (member.to_string(), serde_json::json!(v)))
            .collect();
        if !members.is_empty() {
            entry.insert("members".into(), serde_json::Value::Object(members));
        }
        map.insert(info.name.to_string(), serde_json::Value::Object(entry));
    }
    serde_json::to_writer_pretty(&mut *out, &serde_json::Value::Object(map))?;
    writeln!(out)
}

/// A parameter file in SI. Derived parameters are listed as comments: they are
/// computed, never set. The members' own values follow, a `[member.K]` table each.
pub fn params_toml(p: &Params, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        out,
        "# bentaxis parameter set, in SI units. Derived parameters are comments."
    )?;
    for (info, v) in PARAMS.iter().zip(p.values()) {
        let doc = info.doc.replace('\n', " ");
        if info.derived {
            writeln!(
                out,
                "# {} = {v:?}  # [{}] derived: {doc}",
                info.name, info.unit
            )?;
        } else {
            writeln!(out, "{} = {v:?}  # [{}] {doc}", info.name, info.unit)?;
        }
    }
    let mut own = p.member_values();
    own.sort_by_key(|&(_, member, _)| member);
    let mut last = None;
    for (name, member, v) in own {
        if last != Some(member) {
            writeln!(out, "\n[member.{member}]")?;
            last = Some(member);
        }
        let unit = PARAMS
            .iter()
            .find(|i| i.name == name)
            .map_or("", |i| i.unit);
        writeln!(out, "{name} = {v:?}  # [{unit}]")?;
    }
    Ok(())
}
