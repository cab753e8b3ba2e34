//! `gid scenarios` and `gid run`: the scenario runner (DESIGN.md section 5).
//!
//! # Structure
//! * [`scenario`]: built-in scenario files (embedded with `include_str!`, so they work from any
//!   directory), loading a TOML file, laying it over its kind's defaults, `--set` by dotted path.
//! * [`KINDS`]: the registry of scenario kinds. A scenario's `kind = "..."` picks one; a kind is
//!   a module with a `defaults()` table (every key a scenario of it may have) and a
//!   `run(&Table, &Context) -> Outcome`. To add one (e.g. `interaction`), write its module,
//!   add an entry to [`KINDS`], and add its TOML to [`scenario::BUILTINS`].
//! * [`output`]: `log.csv` ([`output::Log`]), checks ([`output::Check`]), metrics and
//!   `summary.json` ([`output::Summary`]).
//! * [`plot`]: PNG line plots with the font in `assets/fonts/`.
//! * [`progress`]: the terminal progress bar with the real-time factor.
//! * [`iju`], [`iju_step`]: the IJU experiments of Fig. 5 (`iju-angle`, `iju-torque-step`).
//!
//! A run resolves the scenario (defaults ⊕ file ⊕ `--set` ⊕ `--duration`), writes the resolved
//! table to `DIR/scenario.toml`, runs the kind (timing it), then writes `DIR/log.csv`, the plots
//! and `DIR/summary.json`. Exit status: 0 when every check passes, 1 when one fails, 2 on bad
//! input (unknown scenario, bad `--set`, unreadable file, invalid parameter, unwritable output).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use toml::{Table, Value};

pub mod closed_loop;
pub mod error;
pub mod iju;
pub mod iju_step;
pub mod output;
pub mod plot;
pub mod progress;
pub mod scenario;

use error::RunError;
use output::{Check, Log, Metrics, Summary};
use plot::Plot;

/// Arguments of `gid run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A built-in scenario name (see `gid scenarios`) or a path to a scenario TOML file.
    pub scenario: String,
    /// Output directory for summary.json, log.csv, scenario.toml and the plots.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override the scenario's duration, in seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Override any scenario value by dotted path, as key=value (repeatable), e.g.
    /// `--set plant.friction_scale=1.5`; an array of named tables is entered by name, e.g.
    /// `--set controller.task.head.stiffness=[...]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also check that the run is at least this many times faster than real time (the
    /// real-time factor is otherwise a metric only: exit codes measure physics, not the
    /// machine).
    #[arg(long = "min-rtf", value_name = "X", allow_negative_numbers = true)]
    pub min_rtf: Option<f64>,
    /// Run only this event of a closed-loop scenario: the other events go, with the checks and
    /// metrics that name them; the timing is unchanged.
    #[arg(long, value_name = "EVENT")]
    pub only: Option<String>,
}

/// What a kind's run gets besides its table.
pub struct Context {
    /// The scenario's name (for the progress bar).
    pub name: String,
    /// The directory its relative paths are read from (the file's, or the repository's
    /// `scenarios/` for a built-in).
    pub dir: PathBuf,
    /// The output directory (made before the run).
    pub out: PathBuf,
}

impl Context {
    /// Whether the user asked the run to stop (SIGINT/SIGTERM since the run began).
    pub fn interrupted(&self) -> bool {
        STOP.load(Ordering::Relaxed)
    }
}

/// Set by SIGINT/SIGTERM: the run stops at its next watch point and writes what it ran.
static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_stop_signal(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::Relaxed);
}

/// Whether SIGINT/SIGTERM arrived since [`catch_stop_signals`].
pub fn stop_requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Routes SIGINT and SIGTERM to [`STOP`] for the rest of the process.
pub fn catch_stop_signals() {
    let handler = on_stop_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// What a kind's run returns; the runner writes it out.
pub struct Outcome {
    /// Figures for `summary.json`'s `metrics`.
    pub metrics: Metrics,
    /// Checks for `summary.json`'s `checks`.
    pub checks: Vec<Check>,
    /// The time series for `log.csv`.
    pub log: Log,
    /// PNG plots.
    pub plots: Vec<Plot>,
    /// Simulated seconds of all the runs made (for the real-time factor).
    pub simulated_s: f64,
    /// The simulated time the run reached: its duration, or where SIGINT/SIGTERM stopped it
    /// (a kind that makes several runs side by side counts one).
    pub time_reached_s: f64,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
}

/// A scenario kind: its name, its complete default table and its runner.
pub struct Kind {
    /// The `kind` string of scenario files.
    pub name: &'static str,
    /// Every key a scenario of this kind may have, with its default value.
    pub defaults: fn() -> Table,
    /// Runs a resolved scenario.
    pub run: fn(&Table, &Context) -> Result<Outcome, RunError>,
}

/// The scenario kinds.
pub const KINDS: &[Kind] = &[
    Kind {
        name: "iju-angle",
        defaults: iju::angle_defaults,
        run: iju::run_angle,
    },
    Kind {
        name: "iju-torque-step",
        defaults: iju_step::step_defaults,
        run: iju_step::run_step,
    },
    Kind {
        name: closed_loop::KIND,
        defaults: Table::new,
        run: closed_loop::run,
    },
];

/// `gid scenarios`: one built-in a line, with its description.
pub fn list_scenarios() -> ExitCode {
    for b in scenario::BUILTINS {
        let description = scenario::parse(b.name, b.text)
            .map(|t| scenario::description(&t).to_string())
            .unwrap_or_default();
        println!("{:<18} {}", b.name, description);
    }
    ExitCode::SUCCESS
}

/// `gid run`.
pub fn main(args: RunArgs) -> ExitCode {
    match run(&args) {
        // Stopped by SIGINT/SIGTERM: summary.json says `"interrupted": true`.
        Ok(_) if STOP.load(Ordering::Relaxed) => ExitCode::from(130),
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("gid run: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// A resolved scenario: its name, kind, table, and the directory of its relative paths.
pub struct Resolved {
    /// Built-in name or the file's stem.
    pub name: String,
    /// Its kind.
    pub kind: &'static Kind,
    /// Defaults ⊕ file ⊕ `--set` ⊕ `--duration`.
    pub table: Table,
    /// Where its relative paths start.
    pub dir: PathBuf,
}

/// The scenario's table after defaults, file, `--set` and `--duration`, with its kind. A file
/// with no `kind` is a closed-loop scenario (data: robot file, task set, events, checks).
pub fn resolve(args: &RunArgs) -> Result<Resolved, RunError> {
    let source = scenario::load(&args.scenario)?;
    let kind_name = scenario::kind(&source.table)
        .unwrap_or(closed_loop::KIND)
        .to_string();
    let kind = KINDS
        .iter()
        .find(|k| k.name == kind_name)
        .ok_or_else(|| RunError::UnknownKind {
            scenario: source.name.clone(),
            kind: Some(kind_name.clone()),
            known: KINDS.iter().map(|k| k.name).collect(),
        })?;
    let mut table = if kind.name == closed_loop::KIND {
        closed_loop::with_defaults(source.table.clone())
    } else {
        let mut table = (kind.defaults)();
        scenario::overlay(
            &mut table,
            &source.table,
            "",
            &format!("scenario `{}`", args.scenario),
        )?;
        table
    };
    for s in &args.set {
        scenario::apply_set(&mut table, s)?;
    }
    if let Some(event) = &args.only {
        if kind.name != closed_loop::KIND {
            return Err(RunError::invalid(
                "--only",
                format!(
                    "`{}` is a `{}` scenario: only closed-loop scenarios have events",
                    source.name, kind.name
                ),
            ));
        }
        gid_loop::scenario::keep_only_event(&mut table, event)
            .map_err(|e| RunError::invalid("--only", e))?;
    }
    if let Some(d) = args.duration {
        table.insert("duration".into(), Value::Float(d));
    }
    match table.get("duration") {
        Some(Value::Float(d)) if d.is_finite() && *d > 0.0 => {}
        Some(Value::Float(d)) => {
            return Err(RunError::invalid(
                "duration",
                format!("{d} s: must be a number of seconds > 0"),
            ))
        }
        other => {
            return Err(RunError::invalid(
                "duration",
                format!(
                    "must be a number of seconds > 0, found {}",
                    other.map_or("nothing".to_string(), |v| v.to_string())
                ),
            ))
        }
    }
    if let Some((key, v)) = scenario::first_non_finite(&table) {
        return Err(RunError::invalid(
            key,
            format!("is {v}: every number of a scenario must be finite"),
        ));
    }
    if let Some(x) = args.min_rtf {
        if !(x.is_finite() && x >= 0.0) {
            return Err(RunError::invalid(
                "--min-rtf",
                format!("{x} must be finite and >= 0"),
            ));
        }
    }
    Ok(Resolved {
        name: source.name,
        kind,
        table,
        dir: source.dir,
    })
}

/// Runs and writes everything; `Ok(all checks passed)`.
fn run(args: &RunArgs) -> Result<bool, RunError> {
    let Resolved {
        name,
        kind,
        table,
        dir: scenario_dir,
    } = resolve(args)?;
    let duration = table
        .get("duration")
        .and_then(Value::as_float)
        .unwrap_or(f64::NAN);
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
        path: dir.clone(),
        source,
    })?;
    output::write_file(&dir.join("scenario.toml"), table.to_string().as_bytes())?;

    // Every kind watches for a stop at each step and returns what it ran.
    catch_stop_signals();
    let ctx = Context {
        name: name.clone(),
        dir: scenario_dir,
        out: dir.clone(),
    };
    let start = Instant::now();
    let outcome = (kind.run)(&table, &ctx)?;
    let wall = start.elapsed().as_secs_f64();

    outcome.log.write_csv(&dir.join("log.csv"))?;
    for p in &outcome.plots {
        plot::render(dir, p)?;
    }
    let rtf = if wall > 0.0 {
        outcome.simulated_s / wall
    } else {
        0.0
    };
    let mut checks = outcome.checks;
    if let Some(x) = args.min_rtf {
        checks.push(Check::at_least("real_time_factor", rtf, x));
    }
    let (metrics, unmeasured) = outcome.metrics.into_parts();
    let summary = Summary {
        scenario: name.clone(),
        duration_s: duration,
        wall_time_s: wall,
        real_time_factor: rtf,
        interrupted: outcome.interrupted.then_some(true),
        time_reached_s: outcome.interrupted.then_some(outcome.time_reached_s),
        metrics,
        unmeasured,
        checks,
    };
    summary.write(&dir.join("summary.json"))?;

    let all_pass = summary.checks.iter().all(|c| c.pass);
    println!(
        "{name}: {:.3} s simulated in {:.3} s ({:.0}x real time)",
        outcome.simulated_s, wall, summary.real_time_factor
    );
    if summary.interrupted == Some(true) {
        println!("  interrupted (SIGINT/SIGTERM): the files hold what ran");
    }
    for c in &summary.checks {
        let verdict = if c.pass { "PASS" } else { "FAIL" };
        match (&c.note, c.value) {
            (None, Some(value)) => println!(
                "  {verdict} {:<44} {value:>12.6} (threshold {})",
                c.name, c.threshold
            ),
            (note, _) => println!(
                "  {verdict} {:<44} {}",
                c.name,
                note.as_deref().unwrap_or("no value")
            ),
        }
    }
    let mut files = vec!["summary.json", "log.csv", "scenario.toml"];
    if dir.join("replay.html").exists() && kind.name == closed_loop::KIND {
        files.extend(["replay.json", "replay.html"]);
    }
    files.extend(outcome.plots.iter().map(|p| p.file.as_str()));
    println!("  wrote {} in {}", files.join(", "), dir.display());
    Ok(all_pass)
}
