//! `gid model info|eval|bench`: inspect any URDF with the dynamics library, evaluate its
//! rigid-body terms for given states (to cross-check against any other tool), and time the
//! algorithms on it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use gid_rbd::{
    aba, center_of_mass, check_vector, compute_joint_jacobians, crba, frame_jacobian, gravity,
    random_configuration, read_urdf_file, rnea, update_frame_placements, BaseKind, Data, Model,
    ReferenceFrame, Rng, UrdfModel, UrdfOptions,
};
use nalgebra::Matrix6xX;
use serde_json::{json, Value};

/// Subcommands of `gid model`.
#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Joints in order, links with mass, total mass, nq and nv of a URDF.
    Info {
        /// The URDF file.
        urdf: PathBuf,
        #[command(flatten)]
        base: BaseArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Rigid-body terms (RNEA, mass matrix, gravity, ABA, centre of mass, every link's placement
    /// and world-aligned Jacobian) for each state of a JSON file.
    Eval {
        /// The URDF file.
        urdf: PathBuf,
        /// `{"states": [{"q": [..], "v": [..], "a": [..], "tau": [..]}]}` in this model's order.
        #[arg(long)]
        states: PathBuf,
        #[command(flatten)]
        base: BaseArgs,
    },
    /// Median nanoseconds per call of rnea, crba, aba, jacobians and com over seeded random states.
    Bench {
        /// The URDF file.
        urdf: PathBuf,
        #[command(flatten)]
        base: BaseArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Number of timed batches (the median is over batches).
        #[arg(long, default_value_t = 200)]
        batches: usize,
    },
}

/// How the URDF's root is attached, shared by every `gid model` command.
#[derive(clap::Args)]
pub struct BaseArgs {
    /// The root joint: `fixed` (the root link is the world), `planar` (the 2-DOF
    /// wheel-equivalent joint of a two-wheeled base) or `free` (6-DOF, unit quaternion).
    #[arg(long, default_value = "fixed", value_parser = parse_base)]
    base: BaseKind,
    /// Joints to lock at zero, comma-separated (e.g. the wheels that a planar base stands for).
    #[arg(long, value_delimiter = ',')]
    lock: Vec<String>,
}

fn parse_base(s: &str) -> Result<BaseKind, String> {
    s.parse()
}

/// Entry point of `gid model`: 0 on success, 2 on bad input.
pub fn main(command: ModelCommand) -> ExitCode {
    let result = match command {
        ModelCommand::Info { urdf, base, json } => info(&urdf, &base, json),
        ModelCommand::Eval { urdf, states, base } => eval(&urdf, &states, &base),
        ModelCommand::Bench {
            urdf,
            base,
            json,
            batches,
        } => bench(&urdf, &base, json, batches),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gid model: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Prints `text` and a newline to stdout; a closed pipe (`| head`) ends the output quietly.
fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

fn load(urdf: &Path, base: &BaseArgs) -> Result<UrdfModel> {
    let options = UrdfOptions {
        base: base.base,
        locked_joints: base.lock.clone(),
    };
    Ok(read_urdf_file(urdf, &options)?)
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, Value::from)
}

fn info(urdf: &Path, base: &BaseArgs, as_json: bool) -> Result<()> {
    let um = load(urdf, base)?;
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
    Ok(v)
}

fn rows<'a>(m: impl Iterator<Item = nalgebra::RowDVector<f64>> + 'a) -> Vec<Vec<f64>> {
    m.map(|r| r.iter().copied().collect()).collect()
}

fn eval(urdf: &Path, states: &Path, base: &BaseArgs) -> Result<()> {
    let model: Model = load(urdf, base)?.model;
    let text = std::fs::read_to_string(states)
        .with_context(|| format!("{}: cannot read", states.display()))?;
    let doc: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", states.display()))?;
    let list = doc
        .get("states")
        .and_then(Value::as_array)
        .with_context(|| format!("{}: expected {{\"states\": [...]}}", states.display()))?;
    let mut data = Data::new(&model);
    let mut results = Vec::with_capacity(list.len());
    let mut jac = Matrix6xX::zeros(model.nv);
    for (i, s) in list.iter().enumerate() {
        let q = vector_field(s, "q", model.nq, i)?;
        let v = vector_field(s, "v", model.nv, i)?;
        let a = vector_field(s, "a", model.nv, i)?;
        let tau = vector_field(s, "tau", model.nv, i)?;
        let t = rnea(&model, &mut data, &q, &v, &a).as_slice().to_vec();
        let h = crba(&model, &mut data, &q).clone();
        let g = gravity(&model, &mut data, &q).as_slice().to_vec();
        let qdd = aba(&model, &mut data, &q, &v, &tau, None)
            .as_slice()
            .to_vec();
        let com = center_of_mass(&model, &mut data, &q);
        compute_joint_jacobians(&model, &mut data, &q);
        update_frame_placements(&model, &mut data);
        let mut frames = serde_json::Map::new();
        for (k, f) in model.frames.iter().enumerate() {
            frame_jacobian(
                &model,
                &data,
                k,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            );
            let pose = data.o_m_f[k];
            frames.insert(
                f.name.clone(),
                json!({
                    "rotation": rows(pose.rot.row_iter().map(|r| nalgebra::RowDVector::from_iterator(3, r.iter().copied()))),
                    "translation": pose.trans.as_slice(),
                    "jacobian": rows(jac.row_iter().map(|r| nalgebra::RowDVector::from_iterator(model.nv, r.iter().copied()))),
                }),
            );
        }
        results.push(json!({
            "rnea": t, "mass_matrix": rows(h.row_iter().map(|r| r.into_owned())), "gravity": g,
            "aba": qdd, "com": com.as_slice(), "mass": data.mass, "frames": frames,
        }));
    }
    emit(&serde_json::to_string(&json!({ "results": results }))?)
}

/// Median nanoseconds per call of `f` over `batches` batches, each cycling once through the
/// `n` prepared states.
fn time_median(batches: usize, n: usize, mut f: impl FnMut(usize)) -> f64 {
    for k in 0..n {
        f(k); // warm-up
    }
    let mut per_call: Vec<f64> = (0..batches)
        .map(|_| {
            let t0 = Instant::now();
            for k in 0..n {
                f(k);
            }
            t0.elapsed().as_nanos() as f64 / n as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[per_call.len() / 2]
}

fn bench(urdf: &Path, base: &BaseArgs, as_json: bool, batches: usize) -> Result<()> {
    if batches == 0 {
        bail!("--batches must be at least 1");
    }
    let model: Model = load(urdf, base)?.model;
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
    let r_rnea = time_median(batches, n, |k| {
        std::hint::black_box(rnea(m, d, &states[k].0, &states[k].1, &states[k].2));
    });
    let r_crba = time_median(batches, n, |k| {
        std::hint::black_box(crba(m, d, &states[k].0));
    });
    let r_aba = time_median(batches, n, |k| {
        std::hint::black_box(aba(m, d, &states[k].0, &states[k].1, &states[k].3, None));
    });
    let r_jac = time_median(batches, n, |k| {
        compute_joint_jacobians(m, d, &states[k].0);
        std::hint::black_box(&d.joint_jacobian);
    });
    let r_com = time_median(batches, n, |k| {
        std::hint::black_box(center_of_mass(m, d, &states[k].0));
    });
    let results = [
        ("rnea", r_rnea),
        ("crba", r_crba),
        ("aba", r_aba),
        ("jacobians", r_jac),
        ("com", r_com),
    ];
    if as_json {
        let mut obj = serde_json::Map::new();
        for (name, ns) in results {
            obj.insert(name.into(), json!({ "median_ns": ns }));
        }
        obj.insert("nq".into(), json!(model.nq));
        obj.insert("nv".into(), json!(model.nv));
        emit(&serde_json::to_string_pretty(&Value::Object(obj))?)
    } else {
        use std::fmt::Write as _;
        let mut t = String::new();
        writeln!(
            t,
            "{} (nq = {}, nv = {}), median over {batches} batches of {n} seeded random states:",
            urdf.display(),
            model.nq,
            model.nv
        )?;
        for (name, ns) in results {
            writeln!(t, "  {name:<10} {ns:>10.0} ns")?;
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
