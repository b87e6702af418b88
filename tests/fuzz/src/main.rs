//! `bentaxis-fuzz`: structured mutation fuzzing of every bentaxis input on the
//! stable toolchain, run by `cargo xtask fuzz`.
//!
//! The supervisor starts one worker process per core and waits. A worker takes the
//! targets in turn; input `k` of target `T` under seed `S` is the same text on every
//! machine (one to four mutations of a seed, drawn from `S`, `T` and `k`), so
//! `--replay T:S:k` reproduces it. A worker catches panics and records them with
//! their input; before each input it writes the input's key to its marker file, so
//! that a crash the process cannot catch (a stack overflow, an abort) or an input
//! that hangs is named by the supervisor, which reads the marker when the worker dies
//! or stops moving.

mod mutate;
mod seeds;
mod targets;

use clap::Parser;
use codegen::probe::Rng;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use targets::{Outcome, Target};

#[derive(Parser)]
#[command(about = "Structured mutation fuzzing of the model, parameter, scenario and drive inputs")]
struct Cli {
    /// How long to fuzz, in seconds.
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Stop after this many inputs in all (the budget ends first if it does).
    #[arg(long)]
    inputs: Option<u64>,
    /// The seed every input is drawn from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker processes [default: one per core].
    #[arg(long)]
    workers: Option<usize>,
    /// Where findings and markers go [default: target/fuzz].
    #[arg(long)]
    dir: Option<PathBuf>,
    /// Reruns one input, `TARGET:SEED:INDEX`, in this process and prints it.
    #[arg(long)]
    replay: Option<String>,
    /// Internal: run as worker K of the supervisor.
    #[arg(long, hide = true)]
    worker: Option<usize>,
}

/// One in this many inputs a cheap stage accepts goes through the expensive last
/// stage (generating a model, a short run of a scenario).
const DEEP_EVERY: u64 = 40;
/// The longest mutant: a little past the 4 MiB that bentaxis reads of any text.
const MAX_INPUT: usize = 5 << 20;
/// A worker whose marker has not moved for this long is taken to hang.
const HANG: Duration = Duration::from_secs(120);

/// Input `index` of `target` under `seed`: a seed file and one to four mutations.
fn input(target: Target, seed: u64, index: u64, seeds: &[String]) -> String {
    let salt = target as u64 + 1;
    let mut rng = Rng::new(seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index.rotate_left(17));
    let base = &seeds[mutate::below(&mut rng, seeds.len())];
    let other = &seeds[mutate::below(&mut rng, seeds.len())];
    let mut toks = mutate::tokens(base);
    for _ in 0..1 + mutate::below(&mut rng, 4) {
        // Past the size any parser refuses at once, a mutant tests nothing more.
        let room = MAX_INPUT.saturating_sub(toks.iter().map(|t| t.text.len()).sum());
        mutate::mutate(&mut rng, &mut toks, other, room);
    }
    mutate::text(&toks)
}

/// What a worker counted.
#[derive(Default)]
struct Tally {
    /// `(target, outcome) → inputs`.
    outcomes: BTreeMap<(String, String), u64>,
    /// Panics and broken invariants: `(key, message)`.
    findings: Vec<(String, String)>,
    /// Seconds spent on each target, mutating included.
    seconds: BTreeMap<String, f64>,
    /// The slowest input of each target: `(seconds, key)`.
    slowest: BTreeMap<String, (f64, String)>,
}

fn outcome_name(o: &Result<Outcome, String>) -> &'static str {
    match o {
        Ok(Outcome::Refused) => "refused",
        Ok(Outcome::Accepted) => "accepted",
        Ok(Outcome::Deep) => "deep",
        Err(_) => "invariant",
    }
}

/// The message of a caught panic.
fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Runs one input, panics caught.
fn attempt(
    target: Target,
    text: &str,
    deep: bool,
    scratch: &Path,
) -> Result<Result<Outcome, String>, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        targets::run(target, text, deep, scratch)
    }))
    .map_err(|e| panic_message(e.as_ref()))
}

fn worker(k: usize, cli: &Cli, dir: &Path) -> Tally {
    // Panics are findings, reported once at the end; the default hook's message
    // for each would bury the report.
    std::panic::set_hook(Box::new(|_| {}));
    let seeds: Vec<(Target, Vec<String>)> = Target::ALL
        .into_iter()
        .map(|t| (t, seeds::seeds(t)))
        .collect();
    let workers = cli.workers.unwrap_or(1) as u64;
    let scratch = dir.join(format!("scratch-{k}"));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).expect("a scratch directory");
    let mut marker = std::fs::File::create(marker_path(dir, k)).expect("a marker file");
    #[cfg(unix)]
    let parent = std::os::unix::process::parent_id();
    let deadline = Instant::now() + Duration::from_secs_f64(cli.seconds.max(0.0));
    // `--inputs` counts inputs of every target together.
    let limit = cli
        .inputs
        .map_or(u64::MAX, |n| n.div_ceil(Target::ALL.len() as u64));
    let mut tally = Tally::default();
    let mut accepted = [0u64; 4];
    // Worker k takes inputs k, k + workers, k + 2 workers, …: together the
    // workers cover 0, 1, 2, … of every target.
    let mut index = k as u64;
    while index < limit && Instant::now() < deadline {
        // A worker whose supervisor is gone stops: nobody would read its tally.
        #[cfg(unix)]
        if std::os::unix::process::parent_id() != parent {
            break;
        }
        for (t, seeds) in &seeds {
            let key = format!("{}:{}:{index}", t.name(), cli.seed);
            let _ = marker
                .set_len(0)
                .and_then(|()| std::io::Seek::rewind(&mut marker))
                .and_then(|()| marker.write_all(key.as_bytes()));
            let began = Instant::now();
            let text = input(*t, cli.seed, index, seeds);
            let slot = Target::ALL.iter().position(|x| x == t).unwrap_or(0);
            let deep = accepted[slot] % DEEP_EVERY == 0;
            let result = attempt(*t, &text, deep, &scratch);
            let name = match &result {
                Ok(o) => outcome_name(o),
                Err(_) => "panic",
            };
            if matches!(result, Ok(Ok(Outcome::Accepted | Outcome::Deep))) {
                accepted[slot] += 1;
            }
            *tally
                .outcomes
                .entry((t.name().to_string(), name.to_string()))
                .or_default() += 1;
            let finding = match result {
                Err(panic) => Some(format!("panicked: {panic}")),
                Ok(Err(broken)) => Some(broken),
                Ok(Ok(_)) => None,
            };
            if let Some(message) = finding {
                let file = dir.join(format!("finding-{}.txt", key.replace(':', "-")));
                let _ = std::fs::write(&file, &text);
                tally.findings.push((key.clone(), message));
            }
            let took = began.elapsed().as_secs_f64();
            *tally.seconds.entry(t.name().to_string()).or_default() += took;
            let slowest = tally.slowest.entry(t.name().to_string()).or_default();
            if took > slowest.0 {
                *slowest = (took, key);
            }
        }
        index += workers;
    }
    let _ = std::fs::remove_dir_all(&scratch);
    tally
}

/// The tally as lines the supervisor reads: `count TARGET OUTCOME` and
/// `finding KEY MESSAGE`.
fn print_tally(t: &Tally) {
    let mut out = std::io::stdout().lock();
    for ((target, outcome), n) in &t.outcomes {
        let _ = writeln!(out, "count {target} {outcome} {n}");
    }
    for (target, secs) in &t.seconds {
        let _ = writeln!(out, "seconds {target} {secs}");
    }
    for (target, (secs, key)) in &t.slowest {
        let _ = writeln!(out, "slowest {target} {secs} {key}");
    }
    // A hundred are enough to act on; the pipe to the supervisor stays small.
    for (key, message) in t.findings.iter().take(100) {
        let message: String = message.replace('\n', " ⏎ ").chars().take(500).collect();
        let _ = writeln!(out, "finding {key} {message}");
    }
    if t.findings.len() > 100 {
        let _ = writeln!(out, "finding more {} not listed", t.findings.len() - 100);
    }
}

/// Starts the workers, waits for them, and reports; the exit code is 1 if anything
/// was found.
fn supervise(cli: &Cli, dir: &Path) -> i32 {
    let workers = cli
        .workers
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let exe = std::env::current_exe().expect("the fuzzer's own path");
    let per = cli.inputs.map(|n| n.to_string());
    let mut children: Vec<(usize, std::process::Child)> = (0..workers)
        .map(|k| {
            let mut cmd = std::process::Command::new(&exe);
            cmd.args([
                "--worker",
                &k.to_string(),
                "--workers",
                &workers.to_string(),
            ])
            .args([
                "--seconds",
                &cli.seconds.to_string(),
                "--seed",
                &cli.seed.to_string(),
            ])
            .arg("--dir")
            .arg(dir)
            .stdout(std::process::Stdio::piped());
            if let Some(n) = &per {
                cmd.args(["--inputs", n]);
            }
            (k, cmd.spawn().expect("a worker"))
        })
        .collect();
    let started = Instant::now();
    let mut counts: BTreeMap<(String, String), u64> = BTreeMap::new();
    let mut seconds: BTreeMap<String, f64> = BTreeMap::new();
    let mut slowest: BTreeMap<String, (f64, String)> = BTreeMap::new();
    let mut findings: Vec<String> = Vec::new();
    let mut last_seen: Vec<(String, Instant)> = vec![(String::new(), Instant::now()); workers];
    while !children.is_empty() {
        std::thread::sleep(Duration::from_millis(200));
        let mut still = Vec::new();
        for (k, mut child) in children {
            let marker = std::fs::read_to_string(marker_path(dir, k)).unwrap_or_default();
            if marker != last_seen[k].0 {
                last_seen[k] = (marker.clone(), Instant::now());
            }
            match child.try_wait() {
                Ok(Some(status)) => {
                    let mut text = String::new();
                    if let Some(mut out) = child.stdout.take() {
                        let _ = std::io::Read::read_to_string(&mut out, &mut text);
                    }
                    for line in text.lines() {
                        let parts: Vec<&str> = line.splitn(4, ' ').collect();
                        match parts.as_slice() {
                            ["count", target, outcome, n] => {
                                *counts
                                    .entry((target.to_string(), outcome.to_string()))
                                    .or_default() += n.parse::<u64>().unwrap_or(0);
                            }
                            ["slowest", target, secs, key] => {
                                let secs = secs.parse::<f64>().unwrap_or(0.0);
                                let e = slowest.entry(target.to_string()).or_default();
                                if secs > e.0 {
                                    *e = (secs, key.to_string());
                                }
                            }
                            ["seconds", target, secs] => {
                                *seconds.entry(target.to_string()).or_default() +=
                                    secs.parse::<f64>().unwrap_or(0.0);
                            }
                            ["finding", key, rest @ ..] => {
                                findings.push(format!("{key}: {}", rest.join(" ")))
                            }
                            _ => {}
                        }
                    }
                    if !status.success() {
                        findings.push(format!(
                            "{marker}: the worker died ({status}) on this input: a crash no panic handler sees"
                        ));
                        save(dir, &marker);
                    }
                }
                Ok(None) if last_seen[k].1.elapsed() > HANG => {
                    let _ = child.kill();
                    let _ = child.wait();
                    findings.push(format!(
                        "{marker}: no progress for {} s on this input",
                        HANG.as_secs()
                    ));
                    save(dir, &marker);
                }
                _ => still.push((k, child)),
            }
        }
        children = still;
    }
    for k in 0..workers {
        let _ = std::fs::remove_file(marker_path(dir, k));
    }
    let total: u64 = counts.values().sum();
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{total} inputs in {secs:.1} s ({:.0} per second), {workers} workers, seed {}",
        total as f64 / secs.max(1e-9),
        cli.seed
    );
    let mut by_target: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for ((target, outcome), n) in &counts {
        by_target
            .entry(target)
            .or_default()
            .push(format!("{outcome} {n}"));
    }
    for (target, parts) in by_target {
        let secs = seconds.get(target).copied().unwrap_or(0.0);
        let (worst, key) = slowest.get(target).cloned().unwrap_or_default();
        println!(
            "  {target}: {} ({secs:.1} s of the workers' time; slowest {worst:.3} s, {key})",
            parts.join(", ")
        );
    }
    if findings.is_empty() {
        println!("no findings");
        0
    } else {
        println!(
            "{} finding(s), inputs saved in {}:",
            findings.len(),
            dir.display()
        );
        for f in &findings {
            println!("  {f}");
        }
        1
    }
}

/// Where worker `k` of this supervisor writes the key of the input it is on: named
/// for the supervisor, so that two campaigns in one directory keep apart.
fn marker_path(dir: &Path, k: usize) -> PathBuf {
    #[cfg(unix)]
    let supervisor = if std::env::args().any(|a| a == "--worker") {
        std::os::unix::process::parent_id()
    } else {
        std::process::id()
    };
    #[cfg(not(unix))]
    let supervisor = 0;
    dir.join(format!("worker-{supervisor}-{k}.current"))
}

/// Writes the input of `key` (`TARGET:SEED:INDEX`) beside the findings.
fn save(dir: &Path, key: &str) {
    if let Some(text) = regenerate(key) {
        let _ = std::fs::write(
            dir.join(format!("finding-{}.txt", key.replace(':', "-"))),
            text,
        );
    }
}

/// The input a key names.
fn regenerate(key: &str) -> Option<String> {
    let mut parts = key.split(':');
    let target = Target::named(parts.next()?)?;
    let seed = parts.next()?.parse().ok()?;
    let index = parts.next()?.parse().ok()?;
    Some(input(target, seed, index, &seeds::seeds(target)))
}

fn main() {
    let cli = Cli::parse();
    let dir = cli
        .dir
        .clone()
        .unwrap_or_else(|| seeds::root().join("target/fuzz"));
    std::fs::create_dir_all(&dir).expect("the fuzz directory");
    if let Some(key) = &cli.replay {
        let began = Instant::now();
        let Some(text) = regenerate(key) else {
            eprintln!(
                "error: a replay is TARGET:SEED:INDEX, with TARGET one of model, params, scenario, drive"
            );
            std::process::exit(2);
        };
        let made = began.elapsed().as_secs_f64();
        println!(
            "--- input {key} ({} bytes, made in {made:.3} s) ---\n{text}\n---",
            text.len()
        );
        let began = Instant::now();
        let target = Target::named(key.split(':').next().unwrap_or("")).expect("checked above");
        let scratch = dir.join("scratch-replay");
        let _ = std::fs::create_dir_all(&scratch);
        let result = targets::run(target, &text, true, &scratch);
        println!("{result:?} in {:.3} s", began.elapsed().as_secs_f64());
        return;
    }
    match cli.worker {
        Some(k) => print_tally(&worker(k, &cli, &dir)),
        None => std::process::exit(supervise(&cli, &dir)),
    }
}
