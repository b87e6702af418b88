//! The kinematics study's files: every body's motion and every output at every
//! sample, as one JSON document or one CSV table with SI unit suffixes.

use crate::physics::kinematics::Record;
use generated::{COORDS, FAMILIES, OUTPUTS, OutputValue};
use std::io::Write;

/// A number as JSON: shortest round-trip form.
fn num(out: &mut dyn Write, v: f64) -> std::io::Result<()> {
    write!(out, "{v:?}")
}

fn vec3(out: &mut dyn Write, v: &[f64; 3]) -> std::io::Result<()> {
    write!(out, "[")?;
    num(out, v[0])?;
    write!(out, ",")?;
    num(out, v[1])?;
    write!(out, ",")?;
    num(out, v[2])?;
    write!(out, "]")
}

fn value(out: &mut dyn Write, v: &OutputValue) -> std::io::Result<()> {
    match v {
        OutputValue::Scalar(x) => num(out, *x),
        OutputValue::Vector(x) => vec3(out, x),
        OutputValue::Matrix(m) => {
            write!(out, "[")?;
            for (k, row) in m.iter().enumerate() {
                if k > 0 {
                    write!(out, ",")?;
                }
                vec3(out, row)?;
            }
            write!(out, "]")
        }
    }
}

/// The key a family's outputs are grouped under: `pistons` for the model's one
/// family, `family_<index>` when there are several.
fn family_key(f: usize) -> String {
    if FAMILIES.len() == 1 {
        "pistons".to_string()
    } else {
        format!("family_{}", FAMILIES[f].index)
    }
}

/// Reads one vector of a body's motion.
type Field = fn(&generated::BodyMotion) -> &[f64; 3];

/// `{"time": [...], "coords": {...}, "bodies": {...}, "pistons": {...}, "outputs": {...}}`
pub fn write_json(rec: &Record, out: &mut dyn Write) -> std::io::Result<()> {
    write!(out, "{{\"time\":[")?;
    for (k, t) in rec.time.iter().enumerate() {
        if k > 0 {
            write!(out, ",")?;
        }
        num(out, *t)?;
    }
    write!(out, "],\"coords\":{{")?;
    for (c, info) in COORDS.iter().enumerate() {
        if c > 0 {
            write!(out, ",")?;
        }
        write!(out, "\"{}\":[", info.name)?;
        for (k, q) in rec.coords.iter().enumerate() {
            if k > 0 {
                write!(out, ",")?;
            }
            vec3(out, &q.values()[c])?;
        }
        write!(out, "]")?;
    }
    write!(out, "}},\"bodies\":{{")?;
    for (b, inst) in rec.bodies.iter().enumerate() {
        if b > 0 {
            write!(out, ",")?;
        }
        write!(out, "\"{}\":{{", inst.name)?;
        let fields: [(&str, Field); 4] = [
            ("omega", |m| &m.omega),
            ("alpha", |m| &m.alpha),
            ("v_cg", |m| &m.v_cg),
            ("a_cg", |m| &m.a_cg),
        ];
        for (k, (name, get)) in fields.iter().enumerate() {
            if k > 0 {
                write!(out, ",")?;
            }
            write!(out, "\"{name}\":[")?;
            for (s, row) in rec.motion.iter().enumerate() {
                if s > 0 {
                    write!(out, ",")?;
                }
                vec3(out, get(&row[b]))?;
            }
            write!(out, "]")?;
        }
        write!(out, "}}")?;
    }
    write!(out, "}}")?;
    // Family outputs: one row per sample, one entry per member.
    for f in 0..FAMILIES.len() {
        write!(out, ",\"{}\":{{", family_key(f))?;
        let mut first = true;
        for (e, info) in OUTPUTS
            .iter()
            .enumerate()
            .filter(|(_, o)| o.family == Some(f) && !o.dynamic)
        {
            if !first {
                write!(out, ",")?;
            }
            first = false;
            let cols: Vec<usize> = (0..rec.outputs.len())
                .filter(|&c| rec.outputs[c].entity == e)
                .collect();
            write!(out, "\"{}\":[", info.name)?;
            for (s, row) in rec.values.iter().enumerate() {
                if s > 0 {
                    write!(out, ",")?;
                }
                write!(out, "[")?;
                for (k, c) in cols.iter().enumerate() {
                    if k > 0 {
                        write!(out, ",")?;
                    }
                    value(out, &row[*c])?;
                }
                write!(out, "]")?;
            }
            write!(out, "]")?;
        }
        write!(out, "}}")?;
    }
    write!(out, ",\"outputs\":{{")?;
    let mut first = true;
    for (c, inst) in rec
        .outputs
        .iter()
        .enumerate()
        .filter(|(_, i)| i.family.is_none())
    {
        if !first {
            write!(out, ",")?;
        }
        first = false;
        write!(out, "\"{}\":[", inst.name)?;
        for (s, row) in rec.values.iter().enumerate() {
            if s > 0 {
                write!(out, ",")?;
            }
            value(out, &row[c])?;
        }
        write!(out, "]")?;
    }
    writeln!(out, "}}}}")
}

/// A unit suffix for a column name: `m/s^2` → `m_s2`, `1/s` → `rad_s` for rates.
pub fn unit_suffix(unit: &str) -> String {
    match unit {
        "1" => "rad".to_string(),
        "1/s" => "rad_s".to_string(),
        "1/s^2" => "rad_s2".to_string(),
        u => u.replace('/', "_").replace('^', "").replace('·', "_"),
    }
}

/// One header and one row per sample; vectors are spread over `_a1 _a2 _a3`.
pub fn write_csv(rec: &Record, out: &mut dyn Write) -> std::io::Result<()> {
    let mut header = vec!["time_s".to_string()];
    for c in &COORDS {
        for (suffix, unit) in [("", "rad"), ("_rate", "rad_s"), ("_accel", "rad_s2")] {
            header.push(format!("{}{suffix}_{unit}", c.name));
        }
    }
    let body_fields = [
        ("omega", "rad_s"),
        ("alpha", "rad_s2"),
        ("v_cg", "m_s"),
        ("a_cg", "m_s2"),
    ];
    for inst in &rec.bodies {
        for (f, unit) in body_fields {
            for a in 1..=3 {
                header.push(format!("{}_{f}_a{a}_{unit}", inst.name));
            }
        }
    }
    for inst in &rec.outputs {
        let unit = unit_suffix(OUTPUTS[inst.entity].unit);
        match rec.values.first().map(|row| {
            &row[rec
                .outputs
                .iter()
                .position(|o| o.name == inst.name)
                .unwrap_or(0)]
        }) {
            Some(OutputValue::Vector(_)) => {
                for a in 1..=3 {
                    header.push(format!("{}_a{a}_{unit}", inst.name));
                }
            }
            Some(OutputValue::Matrix(_)) => {
                for r in 1..=3 {
                    for c in 1..=3 {
                        header.push(format!("{}_{r}{c}_{unit}", inst.name));
                    }
                }
            }
            _ => header.push(format!("{}_{unit}", inst.name)),
        }
    }
    writeln!(out, "{}", header.join(","))?;
    for (s, t) in rec.time.iter().enumerate() {
        num(out, *t)?;
        for c in rec.coords[s].values() {
            for v in c {
                write!(out, ",")?;
                num(out, v)?;
            }
        }
        for m in &rec.motion[s] {
            for v in [&m.omega, &m.alpha, &m.v_cg, &m.a_cg] {
                for c in v {
                    write!(out, ",")?;
                    num(out, *c)?;
                }
            }
        }
        for v in &rec.values[s] {
            let comps: Vec<f64> = match v {
                OutputValue::Scalar(x) => vec![*x],
                OutputValue::Vector(x) => x.to_vec(),
                OutputValue::Matrix(m) => m.iter().flatten().copied().collect(),
            };
            for c in comps {
                write!(out, ",")?;
                num(out, c)?;
            }
        }
        writeln!(out)?;
    }
    Ok(())
}
