//! Writing a study back as the scenario file that repeats it.

use super::*;

impl Study {
    /// The study as a scenario file: given to `bentaxis COMMAND --scenario`, it
    /// repeats this study. Paths are absolute; overrides are in SI.
    pub fn to_toml(&self, command: &str) -> String {
        use toml::{Table, Value};
        let setting = |g: &Given| match &g.setting {
            Setting::Number(v) => Value::Float(*v),
            Setting::Expr(s) => Value::String(s.clone()),
            Setting::List(v) => Value::Array(v.iter().map(|x| Value::Float(*x)).collect()),
        };
        let table = |entries: Vec<(&str, Value)>| {
            Value::Table(
                entries
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect::<Table>(),
            )
        };
        let o = &self.options;
        let mut doc = Table::new();
        if let Some(d) = &self.description {
            doc.insert("description".into(), Value::String(d.clone()));
        }
        let mut drive = vec![
            ("speed_rpm", setting(&self.speed_rpm)),
            ("yoke_deg", setting(&self.yoke_deg)),
        ];
        if let Some(torque) = &self.torque_nm {
            drive.push(("torque_nm", setting(torque)));
            drive.push(("inertia", Value::Float(self.drive_inertia)));
        }
        doc.insert("drive".into(), table(drive));
        if let Some(c) = &self.control {
            doc.insert(
                "control".into(),
                table(
                    vec![
                        ("kp", Value::Float(c.kp)),
                        ("ki", Value::Float(c.ki)),
                        ("kd", Value::Float(c.kd)),
                        ("lag", Value::Float(c.lag)),
                    ]
                    .into_iter()
                    .chain(c.p_max.map(|x| ("p_max", Value::Float(x))))
                    .collect(),
                ),
            );
        }
        let boundary: Vec<_> = [
            ("discharge_pa", self.boundary.discharge_pa),
            ("suction_pa", self.boundary.suction_pa),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, Value::Float(v))))
        .collect();
        if !boundary.is_empty() {
            doc.insert("boundary".into(), table(boundary));
        }
        doc.insert(
            "sampling".into(),
            table(vec![
                ("duration", Value::Float(self.duration)),
                ("rate", Value::Float(self.rate)),
            ]),
        );
        doc.insert(
            "solver".into(),
            table(
                vec![
                    ("method", value_name(&o.method)),
                    ("rtol", Value::Float(o.rtol)),
                    ("start", value_name(&o.start)),
                    ("friction", Value::Boolean(o.friction)),
                    ("max_steps", Value::Integer(o.max_steps as i64)),
                ]
                .into_iter()
                .chain(
                    o.max_wall
                        .map(|d| ("max_wall_time", Value::Float(d.as_secs_f64()))),
                )
                .collect(),
            ),
        );
        doc.insert(
            "analysis".into(),
            table(vec![
                ("window", value_name(&self.analysis.window)),
                (
                    "skip_revolutions",
                    Value::Integer(self.analysis.skip as i64),
                ),
            ]),
        );
        doc.insert(
            "outputs".into(),
            table(vec![
                ("contributions", Value::Boolean(o.contributions)),
                ("plots", Value::Boolean(self.plots)),
                ("report", Value::Boolean(self.report)),
                ("format", value_name(&self.format)),
            ]),
        );
        let mut pump = Table::new();
        if let Some(p) = &self.params {
            let p = std::path::absolute(p).unwrap_or_else(|_| p.clone());
            pump.insert("params".into(), Value::String(p.display().to_string()));
        }
        if let Some(l) = &self.leakage {
            pump.insert("leakage".into(), value_name(l));
        }
        let mut overrides: Table = self
            .overrides
            .values
            .iter()
            .map(|&(i, v)| (generated::PARAMS[i].name.to_string(), Value::Float(v)))
            .collect();
        let mut members = Table::new();
        for &(member, k, v) in &self.overrides.members {
            let own = members
                .entry(member.to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            if let Value::Table(own) = own {
                own.insert(generated::PARAMS[k].name.to_string(), Value::Float(v));
            }
        }
        if !members.is_empty() {
            overrides.insert(
                model_dsl::params::MEMBER_TABLE.into(),
                Value::Table(members),
            );
        }
        if !overrides.is_empty() {
            pump.insert("overrides".into(), Value::Table(overrides));
        }
        if !pump.is_empty() {
            doc.insert("pump".into(), Value::Table(pump));
        }
        if let Some(t) = &self.tolerances {
            doc.insert("tolerances".into(), Value::Table(t.to_toml()));
        }
        let mut montecarlo = Table::new();
        if let Some(n) = self.samples {
            montecarlo.insert("samples".into(), Value::Integer(n as i64));
        }
        if let Some(seed) = self.seed {
            montecarlo.insert("seed".into(), Value::Integer(seed as i64));
        }
        if !montecarlo.is_empty() {
            doc.insert("montecarlo".into(), Value::Table(montecarlo));
        }
        if let Some(shard) = self.shard {
            let mut sweep = Table::new();
            sweep.insert("shard".into(), Value::String(shard.to_string()));
            doc.insert("sweep".into(), Value::Table(sweep));
        }
        format!(
            "# The study as run, flags and scenario file merged; overrides are in SI.\n\
             # `bentaxis {command} --scenario THIS_FILE --out DIR` repeats it.\n\n{}",
            toml::to_string(&doc).expect("a table of plain values serializes")
        )
    }
}

/// The command-line name of a choice, which is also its name in a scenario file.
fn value_name<T: ValueEnum>(v: &T) -> toml::Value {
    toml::Value::String(
        v.to_possible_value()
            .map(|p| p.get_name().to_string())
            .unwrap_or_default(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scenario's names for choices are the flags', and the summary's.
    #[test]
    fn choice_names_are_the_names_the_summary_writes() {
        let name = |v: toml::Value| v.as_str().unwrap().to_string();
        for m in Method::value_variants() {
            assert_eq!(name(value_name(m)), m.name());
        }
        for w in Window::value_variants() {
            assert_eq!(name(value_name(w)), w.name());
        }
    }
}
