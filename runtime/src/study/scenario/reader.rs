//! Reading a scenario file: every section and key checked, every error collected
//! with its span.

use super::*;
use toml::de::DeValue;

const SECTIONS: &[&str] = &[
    "description",
    "drive",
    "control",
    "boundary",
    "sampling",
    "solver",
    "analysis",
    "outputs",
    "pump",
    "tolerances",
    "montecarlo",
    "sweep",
];

/// What an expression-valued key takes.
#[derive(Clone, Copy)]
enum Takes {
    /// A drive expression in t, in a unit `scale` converts to SI, or a sweep's list.
    Drive(f64),
    /// As `Drive`, for the yoke, whose controller's command may read the shaft speed w.
    Command(f64),
    /// A drive law in t and w.
    Law,
}

/// Walks a scenario document, collecting every error instead of stopping at the first.
pub(super) struct Reader<'s> {
    pub(super) source: &'s Source,
    pub(super) diags: Vec<Diagnostic>,
}

type Entry<'t, 'i> = (
    &'t toml::Spanned<std::borrow::Cow<'i, str>>,
    &'t toml::Spanned<DeValue<'i>>,
);

fn span_of<T>(s: &toml::Spanned<T>) -> Span {
    Span::new(s.span().start, s.span().end)
}

impl Reader<'_> {
    pub(super) fn settings(&mut self, doc: &DeTable<'_>, dir: &Path) -> Settings {
        let mut s = Settings::default();
        self.known(doc, "", SECTIONS);
        if let Some((_, v)) = self.entry(doc, "description") {
            s.description = self.string(v, "description");
        }
        let drive = ["speed_rpm", "yoke_deg", "torque_nm", "inertia"];
        let mut yoke_reads_speed = None;
        if let Some(t) = self.section(doc, "drive", &drive) {
            yoke_reads_speed = self
                .entry(t, "yoke_deg")
                .and_then(|(_, v)| match v.get_ref() {
                    DeValue::String(text) => Drive::checked_command(text, DEG)
                        .is_ok_and(|d| d.reads_speed())
                        .then(|| span_of(v)),
                    _ => None,
                });
            s.speed_rpm = self.setting(t, "drive", "speed_rpm", Takes::Drive(RPM));
            s.yoke_deg = self.setting(t, "drive", "yoke_deg", Takes::Command(DEG));
            s.torque_nm = self.setting(t, "drive", "torque_nm", Takes::Law);
            let inertia = Dim::MASS * Dim::LENGTH.powi(2);
            s.drive_inertia = self.quantity(t, "drive", "inertia", inertia, 0.0, false);
            if let (Some(_), None) = (self.entry(t, "inertia"), self.entry(t, "torque_nm")) {
                let (k, _) = self.entry(t, "inertia").expect("just found");
                let d = Diagnostic::new(
                    Code::Misplaced,
                    "a drive line's inertia needs its torque: the shaft is free only under a given torque",
                )
                .primary(span_of(k), "no `torque_nm` beside it")
                .note("give `torque_nm` (an expression in t and w, the shaft speed in rad/s; 0 for a coasting drive line)");
                self.push(d);
            }
        }
        let control = ["kp", "ki", "kd", "lag", "p_max"];
        if let Some(t) = self.section(doc, "control", &control) {
            let r = Control::reference();
            let kp = self.gain(t, "kp", r.kp);
            let ki = self.gain(t, "ki", r.ki);
            let kd = self.gain(t, "kd", r.kd);
            let lag = match self.entry(t, "lag") {
                None => Some(r.lag),
                Some(_) => self.quantity(t, "control", "lag", Dim::TIME, 0.0, true),
            };
            let pressure = Dim::MASS / (Dim::LENGTH * Dim::TIME.powi(2));
            let p_max = self.quantity(t, "control", "p_max", pressure, 0.0, true);
            let given = self.entry(t, "p_max").is_some();
            if let (Some(kp), Some(ki), Some(kd), Some(lag)) = (kp, ki, kd, lag)
                && (p_max.is_some() || !given)
            {
                s.control = Some(Control {
                    kp,
                    ki,
                    kd,
                    lag,
                    p_max,
                });
            }
        }
        if let (Some(span), None) = (yoke_reads_speed, doc.get("control")) {
            let d = Diagnostic::new(
                Code::Misplaced,
                "the yoke's command reads the shaft speed `w`, which only the yoke's controller can follow",
            )
            .primary(span, "reads `w`")
            .note("add a [control] table (the yoke is then free, held by its controller), or write the angle in t alone");
            self.push(d);
        }
        if let Some(t) = self.section(doc, "boundary", &["discharge_pa", "suction_pa"]) {
            let pressure = Dim::MASS / (Dim::LENGTH * Dim::TIME.powi(2));
            s.boundary = Boundary {
                discharge_pa: self.quantity(t, "boundary", "discharge_pa", pressure, 0.0, true),
                suction_pa: self.quantity(t, "boundary", "suction_pa", pressure, 0.0, true),
            };
        }
        if let Some(t) = self.section(doc, "sampling", &["duration", "rate"]) {
            s.duration = self.quantity(t, "sampling", "duration", Dim::TIME, 0.0, false);
            s.rate = self.quantity(t, "sampling", "rate", Dim::TIME.powi(-1), 0.0, true);
        }
        let solver = [
            "method",
            "rtol",
            "start",
            "friction",
            "max_steps",
            "max_wall_time",
        ];
        if let Some(t) = self.section(doc, "solver", &solver) {
            s.method = self.choice(t, "solver", "method");
            s.rtol = self.quantity(t, "solver", "rtol", Dim::NONE, 0.0, true);
            s.max_steps = self.whole(t, "solver", "max_steps");
            s.max_wall_time = self.quantity(t, "solver", "max_wall_time", Dim::TIME, 0.0, true);
            s.start = self.choice(t, "solver", "start");
            s.friction = self.flag(t, "solver", "friction");
        }
        if let Some(t) = self.section(doc, "analysis", &["window", "skip_revolutions"]) {
            s.window = self.choice(t, "analysis", "window");
            s.skip_revolutions = self.whole(t, "analysis", "skip_revolutions");
        }
        let outputs = ["contributions", "plots", "report", "format"];
        if let Some(t) = self.section(doc, "outputs", &outputs) {
            s.contributions = self.flag(t, "outputs", "contributions");
            s.plots = self.flag(t, "outputs", "plots");
            s.report = self.flag(t, "outputs", "report");
            s.format = self.choice(t, "outputs", "format");
        }
        if let Some(t) = self.section(doc, "tolerances", &[]) {
            match Tolerances::from_table(self.source.clone(), t) {
                Ok(tolerances) => s.tolerances = Some(tolerances),
                Err(d) => self.diags.extend(d),
            }
        }
        if let Some(t) = self.section(doc, "montecarlo", &["samples", "seed"]) {
            s.samples = self.whole(t, "montecarlo", "samples");
            s.seed = self.whole(t, "montecarlo", "seed").map(|s| s as u64);
        }
        if let Some(t) = self.section(doc, "sweep", &["shard"])
            && let Some((_, v)) = self.entry(t, "shard")
            && let Some(text) = self.string(v, "sweep.shard")
        {
            match Shard::parse("`sweep.shard`", &text) {
                Ok(shard) => s.shard = Some(shard),
                Err(message) => {
                    let d = Diagnostic::new(Code::Syntax, message).primary(span_of(v), "here");
                    self.push(d);
                }
            }
        }
        if let Some(t) = self.section(doc, "pump", &["params", "leakage", "overrides"]) {
            s.leakage = self.choice(t, "pump", "leakage");
            if let Some((_, v)) = self.entry(t, "params") {
                s.params = self.string(v, "pump.params").map(|p| dir.join(p));
            }
            if let Some(o) = self.section(t, "overrides", &[]) {
                s.overrides = self.overrides(o);
            }
        }
        s
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn entry<'t, 'i>(&self, table: &'t DeTable<'i>, key: &str) -> Option<Entry<'t, 'i>> {
        table.iter().find(|(k, _)| k.get_ref() == key)
    }

    /// Reports the keys of `table` that are not in `known` (none are checked when
    /// `known` is empty: the table's keys are names from elsewhere).
    fn known(&mut self, table: &DeTable<'_>, section: &str, known: &[&str]) {
        if known.is_empty() {
            return;
        }
        for (k, _) in table.iter() {
            let key: &str = k.get_ref();
            if known.contains(&key) {
                continue;
            }
            let place = if section.is_empty() {
                "at the top of a scenario".to_string()
            } else {
                format!("in [{section}]")
            };
            let mut d = Diagnostic::new(Code::UnknownName, format!("unknown key `{key}` {place}"))
                .primary(span_of(k), "not a scenario key");
            d = match closest(key, known.iter().copied()) {
                Some(h) => d.note(format!("did you mean `{h}`?")),
                None => d.note(format!(
                    "the keys here are {}",
                    known
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            };
            self.push(d);
        }
    }

    fn section<'t, 'i>(
        &mut self,
        table: &'t DeTable<'i>,
        key: &str,
        known: &[&str],
    ) -> Option<&'t DeTable<'i>> {
        let (_, v) = self.entry(table, key)?;
        match v.get_ref() {
            DeValue::Table(t) => {
                self.known(t, key, known);
                Some(t)
            }
            other => {
                let d = Diagnostic::new(
                    Code::Type,
                    format!("`{key}` must be a table, not {}", a(other.type_str())),
                )
                .primary(span_of(v), format!("write it as [{key}] and keys under it"));
                self.push(d);
                None
            }
        }
    }

    fn wrong(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str, wanted: &str) {
        let d = Diagnostic::new(
            Code::Type,
            format!(
                "`{key}` must be {wanted}, not {}",
                a(v.get_ref().type_str())
            ),
        )
        .primary(span_of(v), "here");
        self.push(d);
    }

    fn string(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str) -> Option<String> {
        match v.get_ref() {
            DeValue::String(s) => Some(s.to_string()),
            _ => {
                self.wrong(v, key, "a string");
                None
            }
        }
    }

    fn number(&mut self, v: &toml::Spanned<DeValue<'_>>, key: &str) -> Option<f64> {
        let text = match v.get_ref() {
            DeValue::Integer(i) => i.as_str(),
            DeValue::Float(f) => f.as_str(),
            _ => {
                self.wrong(v, key, "a number");
                return None;
            }
        };
        let parsed = text.replace('_', "").parse::<f64>().ok();
        if parsed.is_none_or(|x| !x.is_finite()) {
            let d = Diagnostic::new(Code::Type, format!("`{key}` is not a finite number"))
                .primary(span_of(v), "here");
            self.push(d);
            return None;
        }
        parsed
    }

    /// A number in SI, or a string with a unit of dimension `dim`, above `lower`
    /// (or at it, unless `strict`).
    fn quantity(
        &mut self,
        t: &DeTable<'_>,
        section: &str,
        key: &str,
        dim: Dim,
        lower: f64,
        strict: bool,
    ) -> Option<f64> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let value = match v.get_ref() {
            DeValue::String(s) => match parse_quantity(s) {
                Ok((x, d)) if d == dim => Some(x),
                Ok((_, d)) => {
                    let msg = format!(
                        "dimension mismatch: `{name}` is in {dim}, but the value is in {d}"
                    );
                    self.push(
                        Diagnostic::new(Code::Dimension, msg)
                            .primary(span_of(v), format!("this is in {d}")),
                    );
                    None
                }
                Err(e) => {
                    let msg = format!("bad value for `{name}`: {e}");
                    self.push(Diagnostic::new(Code::UnknownUnit, msg).primary(span_of(v), "here"));
                    None
                }
            },
            _ => self.number(v, &name),
        }?;
        if value < lower || (strict && value == lower) {
            let op = if strict { ">" } else { ">=" };
            let msg =
                format!("non-physical value: `{name}` must be {op} {lower}, but it is {value}");
            self.push(
                Diagnostic::new(Code::Bound, msg)
                    .primary(span_of(v), format!("must be {op} {lower}")),
            );
            return None;
        }
        Some(value)
    }

    fn whole(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<usize> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        match v.get_ref() {
            DeValue::Integer(i) if i.radix() == 10 => {
                let n = i.as_str().replace('_', "").parse::<usize>().ok();
                if n.is_none() {
                    let msg = format!(
                        "`{name}` must be a whole number, 0 or more, not {}",
                        i.as_str()
                    );
                    self.push(Diagnostic::new(Code::Bound, msg).primary(span_of(v), "here"));
                }
                n
            }
            _ => {
                self.wrong(v, &name, "a whole number, 0 or more");
                None
            }
        }
    }

    fn flag(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<bool> {
        let (_, v) = self.entry(t, key)?;
        match v.get_ref() {
            DeValue::Boolean(b) => Some(*b),
            _ => {
                self.wrong(v, &format!("{section}.{key}"), "true or false");
                None
            }
        }
    }

    /// One of a flag's values, by the flag's own names.
    fn choice<T: ValueEnum>(&mut self, t: &DeTable<'_>, section: &str, key: &str) -> Option<T> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let text = self.string(v, &name)?;
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|x| x.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        if let Some(x) = T::value_variants()
            .iter()
            .find(|x| x.to_possible_value().is_some_and(|p| p.get_name() == text))
        {
            return Some(x.clone());
        }
        let mut d = Diagnostic::new(Code::UnknownName, format!("`{name}` cannot be `{text}`"))
            .primary(span_of(v), "not one of the choices");
        d = d.note(format!(
            "the choices are {}",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        if let Some(h) = closest(&text, names.iter().map(String::as_str)) {
            d = d.note(format!("did you mean `{h}`?"));
        }
        self.push(d);
        None
    }

    /// Reports an expression's error where the expression stands: a string written
    /// without escapes stands in the file as it parsed, one quote on, so the error
    /// can point into it.
    fn bad_expression(&mut self, d: Diagnostic, text: &str, span: Span, name: &str) {
        let raw = &self.source.text[span.range()];
        let inner = raw.len() == text.len() + 2 && raw[1..raw.len() - 1] == *text;
        let d = if inner {
            d.shifted(span.start + 1)
        } else {
            Diagnostic {
                labels: Vec::new(),
                ..d
            }
            .primary(span, "in this expression")
        };
        self.push(Diagnostic {
            message: format!("bad expression for `{name}`: {}", d.message),
            ..d
        });
    }

    /// A controller gain in SI, or `default` when the key is absent.
    fn gain(&mut self, t: &DeTable<'_>, key: &str, default: f64) -> Option<f64> {
        match self.entry(t, key) {
            None => Some(default),
            Some((_, v)) => self.number(v, &format!("control.{key}")),
        }
    }

    /// A setting that takes an expression: a number, an expression (checked here,
    /// its errors at their place in the file) or, for a drive, a list of numbers.
    fn setting(
        &mut self,
        t: &DeTable<'_>,
        section: &str,
        key: &str,
        takes: Takes,
    ) -> Option<Given> {
        let (_, v) = self.entry(t, key)?;
        let name = format!("{section}.{key}");
        let span = span_of(v);
        let setting = match v.get_ref() {
            DeValue::Integer(_) | DeValue::Float(_) => Setting::Number(self.number(v, &name)?),
            DeValue::String(s) => {
                let checked = match takes {
                    Takes::Drive(scale) => Drive::checked(s, scale).map(drop),
                    Takes::Command(scale) => Drive::checked_command(s, scale).map(drop),
                    Takes::Law => Law::checked(s, 1.0).map(drop),
                };
                if let Err(d) = checked {
                    self.bad_expression(d, s, span, &name);
                    return None;
                }
                Setting::Expr(s.to_string())
            }
            DeValue::Array(items) if matches!(takes, Takes::Drive(_) | Takes::Command(_)) => {
                let values: Option<Vec<f64>> =
                    items.iter().map(|x| self.number(x, &name)).collect();
                let values = values?;
                if values.is_empty() {
                    let d = Diagnostic::new(Code::Type, format!("`{name}` lists no values"))
                        .primary(span, "empty");
                    self.push(d);
                    return None;
                }
                Setting::List(values)
            }
            _ => {
                let wanted = match takes {
                    Takes::Drive(_) => "a number, an expression in t or a list of numbers",
                    Takes::Command(_) => {
                        "a number, an expression in t (and w, under [control]) or a list of numbers"
                    }
                    Takes::Law => "a number or an expression in t and w",
                };
                self.wrong(v, &name, wanted);
                return None;
            }
        };
        Some(Given {
            setting,
            at: Some(format!("`{name}` at {}", self.source.location(span))),
        })
    }

    fn overrides(&mut self, t: &DeTable<'_>) -> Overrides {
        let specs = crate::model::params::specs();
        let checked = ParamFile::from_table(self.source.clone(), t)
            .map_err(Diagnostics::from)
            .and_then(|f| {
                Ok(Overrides {
                    values: f.overrides(&specs)?,
                    members: f
                        .member_values(&specs)
                        .into_iter()
                        .map(|(member, k, v, _)| (member, k, v))
                        .collect(),
                })
            });
        match checked {
            Ok(o) => o,
            Err(d) => {
                self.diags.extend(d.diagnostics);
                Overrides::default()
            }
        }
    }
}

/// A TOML type's name with its article: "an integer", "a string".
fn a(kind: &str) -> String {
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {kind}")
}
