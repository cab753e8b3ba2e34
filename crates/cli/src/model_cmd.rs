//! `gid model info|eval|bench`: inspect any URDF with the dynamics library, evaluate its
//! rigid-body terms for given states (to cross-check against any other tool), and time the
//! algorithms on it.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use gid_rbd::{
    aba, aba_checked, center_of_mass, check_configuration, check_vector, compute_joint_jacobians,
    crba, frame_jacobian, gravity, random_configuration, read_urdf_file_with, rnea,
    update_frame_placements, BaseKind, Data, InertiaPolicy, MimicPolicy, Model, ReferenceFrame,
    Rng, UrdfChecks, UrdfModel, UrdfOptions,
};
use nalgebra::Matrix6xX;
use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::{json, Value};

/// Subcommands of `gid model`.
#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Joints in order, links with mass, total mass, nq and nv of a URDF.
    Info {
        /// The URDF file.
        urdf: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Rigid-body terms (RNEA, mass matrix, gravity, ABA, centre of mass, every link's placement
    /// and world-aligned Jacobian) for each state of a JSON file, streamed: each result is
    /// written as it is computed.
    Eval {
        /// The URDF file.
        urdf: PathBuf,
        /// `{"states": [{"q": [..], "v": [..], "a": [..], "tau": [..]}]}` in this model's order;
        /// every entry finite with magnitude at most 1e8, free-joint quaternions of unit norm.
        #[arg(long)]
        states: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
    },
    /// Median nanoseconds per call of rnea, crba, aba, jacobians and com over seeded random states.
    Bench {
        /// The URDF file.
        urdf: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Largest number of timed batches (the median is over batches), 1 to 1000000; fewer on a
        /// model too large for the time budget.
        #[arg(long, default_value_t = 200)]
        batches: usize,
        /// Time budget per algorithm [s], above 0 and at most 3600: on a large model the batches
        /// and the states per batch are scaled down to fit it.
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        budget: f64,
    },
}

/// How the URDF is read, shared by every `gid model` command.
#[derive(clap::Args)]
pub struct LoadArgs {
    /// The root joint: `fixed` (the root link is the world), `planar` (the 2-DOF
    /// wheel-equivalent joint of a two-wheeled base) or `free` (6-DOF, unit quaternion).
    #[arg(long, default_value = "fixed", value_parser = parse_base)]
    base: BaseKind,
    /// Joints to lock at zero, comma-separated (e.g. the wheels that a planar base stands for).
    #[arg(long, value_delimiter = ',')]
    lock: Vec<String>,
    /// Link inertias that are not physically consistent: `refuse` them (round-off is accepted),
    /// or `repair` them to the nearest consistent inertia, each change printed on stderr.
    #[arg(long, default_value = "refuse", value_parser = parse_inertia)]
    inertia: InertiaPolicy,
    /// `<mimic>` joints: load them as `independent` joints (with a warning on stderr naming
    /// them), or `refuse` the URDF.
    #[arg(long, default_value = "independent", value_parser = parse_mimic)]
    mimic: MimicPolicy,
}

fn parse_base(s: &str) -> Result<BaseKind, String> {
    s.parse()
}

fn parse_inertia(s: &str) -> Result<InertiaPolicy, String> {
    s.parse()
}

fn parse_mimic(s: &str) -> Result<MimicPolicy, String> {
    s.parse()
}

/// Entry point of `gid model`: 0 on success, 2 on bad input.
pub fn main(command: ModelCommand) -> ExitCode {
    let result = match command {
        ModelCommand::Info { urdf, load, json } => info(&urdf, &load, json),
        ModelCommand::Eval { urdf, states, load } => eval(&urdf, &states, &load),
        ModelCommand::Bench {
            urdf,
            load,
            json,
            batches,
            budget,
        } => bench(&urdf, &load, json, batches, budget),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gid model: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Whether an error is a closed stdout (`| head`), which ends the output quietly.
fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            || c.downcast_ref::<serde_json::Error>()
                .and_then(|j| j.io_error_kind())
                .is_some_and(|k| k == std::io::ErrorKind::BrokenPipe)
    })
}

/// Prints `text` and a newline to stdout; a closed pipe (`| head`) ends the output quietly.
fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

/// The largest `nv` the model tools accept: `eval` and `bench` hold two dense `nv × nv`
/// matrices (8·nv² bytes each), 4.3 GB at this size.
const MAX_NV: usize = 16384;

fn load(urdf: &Path, args: &LoadArgs) -> Result<UrdfModel> {
    let options = UrdfOptions {
        base: args.base,
        locked_joints: args.lock.clone(),
    };
    let checks = UrdfChecks {
        inertia: args.inertia,
        mimic: args.mimic,
    };
    let um = read_urdf_file_with(urdf, &options, &checks)?;
    for r in &um.inertia_repairs {
        eprintln!("gid model: {}: inertia repaired: {r}", urdf.display());
    }
    for m in &um.mimic_joints {
        eprintln!(
            "gid model: warning: {}: {m}; it is loaded as an independent joint with its own q and v \
             (as Pinocchio does by default): give it states consistent with '{}' yourself, or pass \
             --mimic refuse",
            urdf.display(),
            m.leader
        );
    }
    if um.model.nv > MAX_NV {
        bail!(
            "{}: the model has nv = {}; gid model handles at most nv = {MAX_NV} (its dense nv×nv \
             matrices would take {:.1} GB)",
            urdf.display(),
            um.model.nv,
            16.0 * (um.model.nv as f64).powi(2) / 1e9
        );
    }
    Ok(um)
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, Value::from)
}

fn info(urdf: &Path, load_args: &LoadArgs, as_json: bool) -> Result<()> {
    let um = load(urdf, load_args)?;
    let m = &um.model;
    let total: f64 = um.link_masses.iter().map(|(_, mass)| mass).sum();
    let joints: Vec<Value> = m
        .joints
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, j)| {
            json!({
                "name": j.name, "kind": j.kind.name(), "parent_link": j.parent_link,
                "child_link": m.body_names[i], "q_index": j.q_index, "nq": j.nq(),
                "v_index": j.v_index, "nv": j.nv(), "lower": opt(j.lower), "upper": opt(j.upper),
                "effort": opt(j.effort), "velocity": opt(j.velocity),
            })
        })
        .collect();
    let links: Vec<Value> = um
        .link_masses
        .iter()
        .map(|(n, mass)| json!({"name": n, "mass": mass}))
        .collect();
    if as_json {
        let out = json!({"name": m.name, "nq": m.nq, "nv": m.nv, "mass": total, "joints": joints, "links": links});
        return emit(&serde_json::to_string_pretty(&out)?);
    }
    use std::fmt::Write as _;
    let mut t = String::new();
    writeln!(
        t,
        "{} ({}): nq = {}, nv = {}, mass = {:.3} kg (all links)",
        m.name,
        urdf.display(),
        m.nq,
        m.nv,
        total
    )?;
    writeln!(
        t,
        "\n{:<24} {:<10} {:<22} {:<22} {:>3} {:>3} {:>9} {:>9} {:>8} {:>8}",
        "joint", "kind", "parent", "child", "iq", "iv", "lower", "upper", "effort", "vel"
    )?;
    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    for (i, j) in m.joints.iter().enumerate().skip(1) {
        writeln!(
            t,
            "{:<24} {:<10} {:<22} {:<22} {:>3} {:>3} {:>9} {:>9} {:>8} {:>8}",
            j.name,
            j.kind.name(),
            j.parent_link,
            m.body_names[i],
            j.q_index,
            j.v_index,
            f(j.lower),
            f(j.upper),
            f(j.effort),
            f(j.velocity)
        )?;
    }
    writeln!(t, "\n{:<28} {:>10}", "link", "mass [kg]")?;
    for (n, mass) in &um.link_masses {
        writeln!(t, "{n:<28} {mass:>10.4}")?;
    }
    emit(t.trim_end())
}

/// The largest magnitude of a state entry `model eval` accepts: far beyond any robot's state,
/// small enough that the quadratic velocity terms stay finite.
pub const STATE_MAX_ABS: f64 = 1e8;

fn vector_field(state: &Value, key: &'static str, n: usize, index: usize) -> Result<Vec<f64>> {
    let arr = state
        .get(key)
        .and_then(Value::as_array)
        .with_context(|| format!("state {index}: missing array '{key}'"))?;
    let v: Vec<f64> = arr
        .iter()
        .enumerate()
        .map(|(k, x)| {
            x.as_f64()
                .with_context(|| format!("state {index}: {key}[{k}] is not a number"))
        })
        .collect::<Result<_>>()?;
    check_vector(key, &v, n).with_context(|| format!("state {index}"))?;
    if let Some((k, x)) = v.iter().enumerate().find(|(_, x)| x.abs() > STATE_MAX_ABS) {
        bail!("state {index}: {key}[{k}] = {x:e} is out of range: expected |{key}[{k}]| ≤ {STATE_MAX_ABS:e}");
    }
    Ok(v)
}

fn rows<'a>(m: impl Iterator<Item = nalgebra::RowDVector<f64>> + 'a) -> Vec<Vec<f64>> {
    m.map(|r| r.iter().copied().collect()).collect()
}

/// Fails naming the state and the output when `x` holds a value JSON cannot carry.
fn finite<'a>(index: usize, what: &str, x: impl IntoIterator<Item = &'a f64>) -> Result<()> {
    if x.into_iter().any(|v| !v.is_finite()) {
        bail!(
            "state {index}: {what} is not finite (the state's values overflow the computation); \
             no result is written for it"
        );
    }
    Ok(())
}

/// Evaluates states one at a time and writes `{"results": [...]}` as it goes.
struct Evaluator<'m, W: Write> {
    model: &'m Model,
    data: Data,
    jac: Matrix6xX<f64>,
    out: W,
    count: usize,
    /// The first error of an evaluation (kept whole; the parser only sees its text).
    error: Option<anyhow::Error>,
}

impl<W: Write> Evaluator<'_, W> {
    fn state(&mut self, s: &Value) -> Result<()> {
        let model = self.model;
        let i = self.count;
        if !s.is_object() {
            bail!("state {i}: expected an object {{\"q\", \"v\", \"a\", \"tau\"}}");
        }
        let q = vector_field(s, "q", model.nq, i)?;
        check_configuration(model, &q).with_context(|| format!("state {i}"))?;
        let v = vector_field(s, "v", model.nv, i)?;
        let a = vector_field(s, "a", model.nv, i)?;
        let tau = vector_field(s, "tau", model.nv, i)?;
        let data = &mut self.data;
        let t = rnea(model, data, &q, &v, &a).as_slice().to_vec();
        finite(i, "rnea", &t)?;
        let h = crba(model, data, &q).clone();
        finite(i, "mass_matrix", h.iter())?;
        let g = gravity(model, data, &q).as_slice().to_vec();
        finite(i, "gravity", &g)?;
        let qdd = aba_checked(model, data, &q, &v, &tau, None)
            .with_context(|| format!("state {i}: aba"))?
            .as_slice()
            .to_vec();
        finite(i, "aba", &qdd)?;
        let com = center_of_mass(model, data, &q);
        finite(i, "com", com.iter())?;
        compute_joint_jacobians(model, data, &q);
        update_frame_placements(model, data);
        let mut frames = serde_json::Map::new();
        for (k, f) in model.frames.iter().enumerate() {
            frame_jacobian(
                model,
                data,
                k,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jac,
            );
            let pose = data.o_m_f[k];
            let what = format!("frames.{}", f.name);
            finite(i, &what, pose.rot.iter().chain(pose.trans.iter()))?;
            finite(i, &what, self.jac.iter())?;
            frames.insert(
                f.name.clone(),
                json!({
                    "rotation": rows(pose.rot.row_iter().map(|r| nalgebra::RowDVector::from_iterator(3, r.iter().copied()))),
                    "translation": pose.trans.as_slice(),
                    "jacobian": rows(self.jac.row_iter().map(|r| nalgebra::RowDVector::from_iterator(model.nv, r.iter().copied()))),
                }),
            );
        }
        let result = json!({
            "rnea": t, "mass_matrix": rows(h.row_iter().map(|r| r.into_owned())), "gravity": g,
            "aba": qdd, "com": com.as_slice(), "mass": data.mass, "frames": frames,
        });
        self.out
            .write_all(if i == 0 { b"{\"results\":[" } else { b"," })?;
        serde_json::to_writer(&mut self.out, &result)?;
        self.count += 1;
        Ok(())
    }
}

/// The top-level object: finds `states` and ignores other keys.
struct DocSeed<'e, 'm, W: Write>(&'e mut Evaluator<'m, W>);
/// The `states` array, evaluated element by element.
struct StatesSeed<'e, 'm, W: Write>(&'e mut Evaluator<'m, W>);
/// One state: parsed alone (memory of one state), evaluated and written at once.
struct StateSeed<'e, 'm, W: Write>(&'e mut Evaluator<'m, W>);

impl<'de, W: Write> DeserializeSeed<'de> for DocSeed<'_, '_, W> {
    type Value = bool;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<bool, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de, W: Write> Visitor<'de> for DocSeed<'_, '_, W> {
    type Value = bool;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "an object {{\"states\": [...]}}")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<bool, A::Error> {
        let mut found = false;
        while let Some(key) = map.next_key::<String>()? {
            if key == "states" {
                if found {
                    return Err(serde::de::Error::custom("\"states\" is given twice"));
                }
                map.next_value_seed(StatesSeed(&mut *self.0))?;
                found = true;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(found)
    }
}

impl<'de, W: Write> DeserializeSeed<'de> for StatesSeed<'_, '_, W> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de, W: Write> Visitor<'de> for StatesSeed<'_, '_, W> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "an array of states")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while seq.next_element_seed(StateSeed(&mut *self.0))?.is_some() {}
        Ok(())
    }
}

impl<'de, W: Write> DeserializeSeed<'de> for StateSeed<'_, '_, W> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        let state = <Value as serde::Deserialize>::deserialize(d)?;
        self.0.state(&state).map_err(|e| {
            let text = format!("{e:#}");
            self.0.error = Some(e);
            serde::de::Error::custom(text)
        })
    }
}

/// Evaluates every state of the JSON document read from `input` (`name` names it in errors) and
/// writes `{"results": [...]}` to `out`, one result as each state is read: memory stays that of
/// one state whatever their number. Returns the number of states. On an error the output written
/// so far is incomplete.
pub fn eval_stream<R: Read, W: Write>(
    model: &Model,
    input: R,
    out: W,
    name: &Path,
) -> Result<usize> {
    let mut ev = Evaluator {
        model,
        data: Data::new(model),
        jac: Matrix6xX::zeros(model.nv),
        out,
        count: 0,
        error: None,
    };
    let mut de = serde_json::Deserializer::from_reader(input);
    let parsed = DocSeed(&mut ev)
        .deserialize(&mut de)
        .and_then(|found| de.end().map(|_| found));
    if let Some(e) = ev.error.take() {
        return Err(e.context(format!("{}", name.display())));
    }
    match parsed {
        Ok(true) => {}
        Ok(false) => bail!("{}: expected {{\"states\": [...]}}", name.display()),
        Err(e) if e.is_io() => {
            return Err(anyhow::Error::new(e).context(format!("{}: cannot read", name.display())))
        }
        Err(e) => bail!("{}: not a valid states file: {e}", name.display()),
    }
    if ev.count == 0 {
        ev.out.write_all(b"{\"results\":[")?;
    }
    ev.out.write_all(b"]}\n")?;
    ev.out.flush()?;
    Ok(ev.count)
}

fn eval(urdf: &Path, states: &Path, load_args: &LoadArgs) -> Result<()> {
    let model: Model = load(urdf, load_args)?.model;
    let file = std::fs::File::open(states)
        .with_context(|| format!("{}: cannot read", states.display()))?;
    let out = BufWriter::new(std::io::stdout().lock());
    match eval_stream(&model, BufReader::new(file), out, states) {
        Err(e) if broken_pipe(&e) => Ok(()),
        r => r.map(|_| ()),
    }
}

/// One algorithm's timing: the median over batches and how many were run.
struct Timing {
    median_ns: f64,
    batches: usize,
    calls_per_batch: usize,
}

/// Median nanoseconds per call of `f` over at most `batches` batches of at most `n` calls (one
/// per prepared state), scaled down so that the whole takes about `budget`: one warm-up call
/// estimates the cost, and a large model gets fewer batches and fewer calls per batch.
fn time_median(batches: usize, n: usize, budget: Duration, mut f: impl FnMut(usize)) -> Timing {
    let t0 = Instant::now();
    f(0); // warm-up and estimate
    let est = t0.elapsed().as_secs_f64().max(1e-9);
    let per_batch = budget.as_secs_f64() / batches as f64;
    let calls = ((per_batch / est).floor() as usize).clamp(1, n);
    let batches =
        ((budget.as_secs_f64() / (calls as f64 * est)).floor() as usize).clamp(1, batches);
    for k in 1..calls {
        f(k); // warm-up of the rest
    }
    let start = Instant::now();
    let mut per_call = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t = Instant::now();
        for k in 0..calls {
            f(k);
        }
        per_call.push(t.elapsed().as_nanos() as f64 / calls as f64);
        // The estimate was one cold call; never run past twice the budget.
        if start.elapsed() > 2 * budget {
            break;
        }
    }
    per_call.sort_by(f64::total_cmp);
    Timing {
        median_ns: per_call[per_call.len() / 2],
        batches: per_call.len(),
        calls_per_batch: calls,
    }
}

fn bench(
    urdf: &Path,
    load_args: &LoadArgs,
    as_json: bool,
    batches: usize,
    budget: f64,
) -> Result<()> {
    if !(1..=1_000_000).contains(&batches) {
        bail!("--batches {batches} is out of range: expected 1 ≤ batches ≤ 1000000");
    }
    if !(budget.is_finite() && budget > 0.0 && budget <= 3600.0) {
        bail!("--budget {budget} is out of range: expected 0 < budget ≤ 3600 s");
    }
    let budget = Duration::from_secs_f64(budget);
    let model: Model = load(urdf, load_args)?.model;
    let mut data = Data::new(&model);
    let mut rng = Rng::new(42);
    let n = 64;
    let states: Vec<_> = (0..n)
        .map(|_| {
            let q = random_configuration(&model, &mut rng);
            (
                q,
                rng.vector(model.nv, -1.0, 1.0),
                rng.vector(model.nv, -1.0, 1.0),
                rng.vector(model.nv, -1.0, 1.0),
            )
        })
        .collect();
    let d = &mut data;
    let m = &model;
    use std::io::IsTerminal;
    let show = std::io::stderr().is_terminal();
    let names = ["rnea", "crba", "aba", "jacobians", "com"];
    let mut results = Vec::new();
    for (k, name) in names.iter().enumerate() {
        if show {
            eprint!(
                "\rgid model bench: timing {name} ({}/{})...      ",
                k + 1,
                names.len()
            );
        }
        let timing = match *name {
            "rnea" => time_median(batches, n, budget, |k| {
                std::hint::black_box(rnea(m, d, &states[k].0, &states[k].1, &states[k].2));
            }),
            "crba" => time_median(batches, n, budget, |k| {
                std::hint::black_box(crba(m, d, &states[k].0));
            }),
            "aba" => time_median(batches, n, budget, |k| {
                std::hint::black_box(aba(m, d, &states[k].0, &states[k].1, &states[k].3, None));
            }),
            "jacobians" => time_median(batches, n, budget, |k| {
                compute_joint_jacobians(m, d, &states[k].0);
                std::hint::black_box(&d.joint_jacobian);
            }),
            _ => time_median(batches, n, budget, |k| {
                std::hint::black_box(center_of_mass(m, d, &states[k].0));
            }),
        };
        results.push((*name, timing));
    }
    if show {
        eprint!("\r{:60}\r", "");
    }
    if as_json {
        let mut obj = serde_json::Map::new();
        for (name, t) in &results {
            obj.insert(
                (*name).into(),
                json!({ "median_ns": t.median_ns, "batches": t.batches, "calls_per_batch": t.calls_per_batch }),
            );
        }
        obj.insert("nq".into(), json!(model.nq));
        obj.insert("nv".into(), json!(model.nv));
        emit(&serde_json::to_string_pretty(&Value::Object(obj))?)
    } else {
        use std::fmt::Write as _;
        let mut t = String::new();
        writeln!(
            t,
            "{} (nq = {}, nv = {}), median over batches of seeded random states:",
            urdf.display(),
            model.nq,
            model.nv
        )?;
        for (name, r) in &results {
            writeln!(
                t,
                "  {name:<10} {:>10.0} ns   ({} batches of {} calls)",
                r.median_ns, r.batches, r.calls_per_batch
            )?;
        }
        if cfg!(debug_assertions) {
            writeln!(
                t,
                "  (debug build: use `cargo run --release` for meaningful numbers)"
            )?;
        }
        emit(t.trim_end())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `{"states": [s, s, ...]}` with `n` copies of one state, generated as it is read: the
    /// input never exists in memory whole.
    struct States {
        head: bool,
        left: usize,
        state: Vec<u8>,
        buf: Vec<u8>,
        pos: usize,
    }

    impl Read for States {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            if self.pos == self.buf.len() {
                self.buf.clear();
                self.pos = 0;
                if self.head {
                    self.buf
                        .extend_from_slice(b"{\"comment\": [1, 2], \"states\": [");
                    if self.left == 0 {
                        self.buf.extend_from_slice(b"]}");
                    }
                    self.head = false;
                } else if self.left > 0 {
                    self.buf.extend_from_slice(&self.state);
                    self.left -= 1;
                    self.buf
                        .extend_from_slice(if self.left > 0 { b",\n" } else { b"]}" });
                } else {
                    return Ok(0);
                }
            }
            let k = out.len().min(self.buf.len() - self.pos);
            out[..k].copy_from_slice(&self.buf[self.pos..self.pos + k]);
            self.pos += k;
            Ok(k)
        }
    }

    /// Counts what is written and keeps only its end: a writer of bounded memory.
    #[derive(Default)]
    struct Counter {
        bytes: usize,
        tail: Vec<u8>,
    }

    impl Write for Counter {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.bytes += b.len();
            self.tail.extend_from_slice(b);
            let keep = self.tail.len().saturating_sub(16);
            self.tail.drain(..keep);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn humanoid() -> Model {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/humanoid38.urdf");
        let opts = UrdfOptions {
            base: BaseKind::Free,
            locked_joints: vec![],
        };
        gid_rbd::Model::from_urdf_file(path, &opts).unwrap()
    }

    fn run(model: &Model, n: usize) -> (Counter, usize) {
        let mut rng = Rng::new(5);
        let q = random_configuration(model, &mut rng);
        let v = rng.vector(model.nv, -1.0, 1.0);
        let state = json!({"q": q, "v": v, "a": v, "tau": v})
            .to_string()
            .into_bytes();
        let input = States {
            head: true,
            left: n,
            state,
            buf: vec![],
            pos: 0,
        };
        let mut out = Counter::default();
        let (count, peak) = crate::alloc_meter::peak_during(|| {
            eval_stream(
                model,
                BufReader::new(input),
                &mut out,
                Path::new("generated"),
            )
            .unwrap()
        });
        assert_eq!(count, n);
        (out, peak)
    }

    #[test]
    fn eval_streams_in_memory_independent_of_the_number_of_states() {
        let model = humanoid();
        let (small, peak_small) = run(&model, 20);
        let (large, peak_large) = run(&model, 400);
        eprintln!(
            "eval_stream: 20 states: {} B out, peak {peak_small} B; 400 states: {} B out, peak {peak_large} B",
            small.bytes, large.bytes
        );
        // Every result was written: the output grows with the states...
        let ratio = large.bytes as f64 / small.bytes as f64;
        // The same state repeated: every result has the same bytes, so only the fixed opening
        // and closing (tens of bytes against ~225 kB a result) move the ratio off 20, by ~1e-4
        // (measured −1.4e-4); a result lost or doubled would move it by 0.05 or more: 0.01.
        assert!(
            (ratio - 20.0).abs() < 0.01,
            "{} vs {} bytes",
            large.bytes,
            small.bytes
        );
        assert_eq!(&large.tail[large.tail.len() - 4..], b"}]}\n");
        // ...but memory does not: 400 humanoid results are about 90 MB, the peak that of one.
        assert!(
            large.bytes > 20 * peak_large,
            "{} bytes written, peak {peak_large}",
            large.bytes
        );
        assert!(
            peak_large < peak_small + peak_small / 2,
            "peak {peak_large} B for 400 states vs {peak_small} B for 20"
        );
    }

    #[test]
    fn eval_output_is_the_results_object() {
        let model = humanoid();
        let (out, _) = run(&model, 0);
        assert_eq!(out.tail, b"{\"results\":[]}\n");
    }
}
