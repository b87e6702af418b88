//! `bentaxis params`: the parameter set in SI, as JSON or as a TOML parameter file
//! that loads back.

use generated::{PARAMS, Params};
use std::io::Write;

/// `{"R": {"value": 0.039, "unit": "m", "derived": false, "doc": "..."}, ...}`
pub fn params_json(p: &Params, out: &mut dyn Write) -> std::io::Result<()> {
    let mut map = serde_json::Map::new();
    for (info, v) in PARAMS.iter().zip(p.values()) {
        let mut entry = serde_json::Map::new();
        entry.insert("value".into(), serde_json::json!(v));
        entry.insert("unit".into(), serde_json::json!(info.unit));
        entry.insert("derived".into(), serde_json::json!(info.derived));
        entry.insert("doc".into(), serde_json::json!(info.doc));
        map.insert(info.name.to_string(), serde_json::Value::Object(entry));
    }
    serde_json::to_writer_pretty(&mut *out, &serde_json::Value::Object(map))?;
    writeln!(out)
}

/// A parameter file in SI. Derived parameters are listed as comments: they are
/// computed, never set.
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
    Ok(())
}
