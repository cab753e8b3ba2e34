//! `gid control bench`: times one GID cycle (`Controller::compute`) of a controller file or a
//! scenario's task set on seeded states near its initial posture, with the controller's own
//! stage split.
//!
//! The file is either a scenario (it has a `[controller]` table: the robot file's model, the
//! scenario's `[initial]` joint values) or a controller file in `gid_control::spec` form, which
//! may carry an `[initial]` table of its own:
//!
//! ```toml
//! [initial]
//! leg_left_4_joint = 0.6          # 1-DOF joints by name [rad or m]; others at neutral
//! base = { position = [0.0, 0.0, 1.0], rpy = [0.0, 0.0, 0.0] }   # a free base's pose
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use gid_control::spec::ControllerSpec;
use gid_control::{Controller, RealForceMethod, Status};
use gid_rbd::spatial::log6;
use gid_rbd::{
    body_point_jacobian, compute_joint_jacobians, forward_kinematics, integrate, neutral, Data,
    JointKind, Model, ReferenceFrame, Rng, Se3,
};
use gid_robot::RobotFile;
use nalgebra::{DMatrix, DVector, Matrix6xX, UnitQuaternion};
use serde_json::{json, Map};

/// Subcommands of `gid control`.
#[derive(clap::Subcommand)]
pub enum ControlCommand {
    /// Median nanoseconds per GID cycle of a controller file or scenario on seeded states near
    /// its initial posture, and the mean time of each stage.
    Bench {
        /// A controller file (`gid_control::spec` form, optional `[initial]`) or a scenario.
        file: PathBuf,
        /// Time the task set on this URDF instead of the file's (same frame and joint names).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Time budget of the timed cycles [s], above 0 and at most 3600.
        #[arg(long, default_value_t = 2.0)]
        budget: f64,
        /// `held`: every state keeps the file's contact frames where the initial posture puts
        /// them, at rest; `free`: every DOF displaced independently (contacts off their
        /// placements). Without contacts both are the same states.
        #[arg(long, value_enum, default_value_t = StateKind::Held)]
        states: StateKind,
        /// Also write the timed states to this JSON file (`q`, `v` per state and the joints'
        /// names and indices), for timing another controller on the same states.
        #[arg(long)]
        save_states: Option<PathBuf>,
    },
}

/// Entry point of `gid control`: 0 on success, 2 on bad input.
pub fn main(command: ControlCommand) -> ExitCode {
    let result = match command {
        ControlCommand::Bench {
            file,
            urdf,
            json,
            budget,
            states,
            save_states,
        } => bench(
            &file,
            urdf.as_deref(),
            json,
            budget,
            states,
            save_states.as_deref(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gid control: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The initial posture as the file gives it: 1-DOF joint values by name and a free base's pose.
#[derive(Default)]
struct Initial {
    joints: Vec<(String, f64)>,
    base: Option<Se3>,
}

/// Reads `[initial]` of a controller file: numbers are joint values, `base` a table with
/// `position` and `rpy` (both optional, default zero).
fn initial_from_toml(file: &str, v: toml::Value) -> Result<Initial> {
    let toml::Value::Table(t) = v else {
        bail!("{file}: `initial` must be a table of joint values");
    };
    let mut out = Initial::default();
    for (k, v) in t {
        match (k.as_str(), v) {
            ("base", toml::Value::Table(b)) => {
                let mut xyz = [0.0; 3];
                let mut rpy = [0.0; 3];
                for (bk, bv) in b {
                    let dst = match bk.as_str() {
                        "position" => &mut xyz,
                        "rpy" => &mut rpy,
                        _ => bail!("{file}: initial.base.{bk}: expected position or rpy"),
                    };
                    let arr: Vec<f64> = bv.clone().try_into().map_err(|_| {
                        anyhow::anyhow!("{file}: initial.base.{bk}: expected 3 numbers")
                    })?;
                    if arr.len() != 3 || arr.iter().any(|x| !x.is_finite()) {
                        bail!("{file}: initial.base.{bk}: expected 3 finite numbers, got {arr:?}");
                    }
                    dst.copy_from_slice(&arr);
                }
                out.base = Some(Se3::from_xyz_rpy(xyz, rpy));
            }
            (_, toml::Value::Float(x)) => out.joints.push((k, x)),
            (_, toml::Value::Integer(i)) => out.joints.push((k, i as f64)),
            (_, other) => bail!(
                "{file}: initial.{k}: expected a joint value (a number), got {}",
                other.type_str()
            ),
        }
    }
    Ok(out)
}

/// The controller and its initial configuration for a controller file or a scenario.
fn load(file: &Path, urdf: Option<&Path>) -> Result<(Controller, Vec<f64>)> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).with_context(|| format!("{name}: cannot read"))?;
    let mut table: toml::Table = text.parse().with_context(|| format!("{name}: not TOML"))?;
    let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    let urdf = match urdf {
        Some(u) => {
            let abs = std::path::absolute(u).with_context(|| format!("--urdf {}", u.display()))?;
            if !abs.is_file() {
                bail!("--urdf {}: no such file", u.display());
            }
            Some(abs)
        }
        None => None,
    };
    let (ctrl, initial) = if table.contains_key("controller") {
        let sc = gid_loop::scenario::Scenario::from_table(table, &name, &dir)?;
        let mut robot = RobotFile::load(sc.robot_path())
            .with_context(|| format!("{name}: robot {}", sc.robot.display()))?;
        if let Some(u) = &urdf {
            swap_urdf(&mut robot, u)?;
        }
        let cm = robot.controller_model()?;
        let ctrl = sc
            .controller
            .build_for_robot(&cm)
            .with_context(|| format!("{name}: controller"))?;
        let initial = Initial {
            joints: sc.initial.into_iter().collect(),
            base: None,
        };
        (ctrl, initial)
    } else {
        let initial = match table.remove("initial") {
            Some(v) => initial_from_toml(&name, v)?,
            None => Initial::default(),
        };
        let mut spec: ControllerSpec = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| anyhow::anyhow!("{name}: {}", e.message()))?;
        spec.dir = dir;
        let ctrl = match (&urdf, &spec.robot) {
            (Some(u), Some(r)) => {
                let mut robot = RobotFile::load(spec.dir.join(r))
                    .with_context(|| format!("{name}: robot {}", r.display()))?;
                swap_urdf(&mut robot, u)?;
                spec.robot = None;
                spec.build_for_robot(&robot.controller_model()?)
            }
            (Some(u), None) => {
                spec.urdf = Some(u.clone());
                spec.build_with_own_model()
            }
            (None, None) if spec.urdf.is_none() => {
                bail!("{name}: the file names no `urdf` (nor a robot): give one with --urdf")
            }
            (None, _) => spec.build_with_own_model(),
        }
        .with_context(|| format!("{name}: controller"))?;
        (ctrl, initial)
    };
    let q0 = configuration(&name, ctrl.model(), &initial)?;
    let mut ctrl = ctrl;
    ctrl.set_targets_from_state(&q0)
        .with_context(|| format!("{name}: initial"))?;
    Ok((ctrl, q0))
}

/// A robot file read against another URDF (same joint names).
fn swap_urdf(robot: &mut RobotFile, urdf: &Path) -> Result<()> {
    robot.urdf_text =
        std::fs::read_to_string(urdf).with_context(|| format!("--urdf {}", urdf.display()))?;
    robot.urdf = urdf.to_path_buf();
    Ok(())
}

/// `q` at neutral with the initial joint values and base pose; unknown names are errors.
fn configuration(file: &str, model: &Model, init: &Initial) -> Result<Vec<f64>> {
    let mut q = neutral(model);
    for (name, v) in &init.joints {
        if !v.is_finite() {
            bail!("{file}: initial.{name} = {v} is not finite");
        }
        let Some(j) = model.joint_id(name).filter(|&j| model.joints[j].nq() == 1) else {
            bail!(
                "{file}: initial.{name}: not a 1-DOF joint of model '{}'",
                model.name
            );
        };
        q[model.joints[j].q_index] = *v;
    }
    if let Some(m) = &init.base {
        let root = model.joints.get(1);
        if !root.is_some_and(|j| matches!(j.kind, JointKind::Free) && j.q_index == 0) {
            bail!("{file}: initial.base: the model's base is not free");
        }
        let quat = UnitQuaternion::from_matrix(&m.rot);
        q[..3].copy_from_slice(m.trans.as_slice());
        q[3..7].copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
    }
    Ok(q)
}

/// How the bench's states treat the file's contacts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StateKind {
    /// Each contact frame kept where `q0` puts it (a standing robot's soles on the floor,
    /// their velocity zero): the states a controller with those contacts meets.
    Held,
    /// Every DOF displaced independently, contacts ignored: the contact frames off their
    /// placements by up to a few cm (a harder, unphysical real-force problem).
    Free,
}

/// 64 seeded states near `q0`: each DOF displaced uniformly within ±0.05 (rad or m) and moving
/// at up to ±0.3 (rad/s or m/s), as in the controller crate's `gid_cycle` bench. With
/// [`StateKind::Held`] each state is then projected onto the contacts: Gauss-Newton steps of
/// least norm bring every contact frame back to its placement at `q0` (6D for a surface, the
/// point for a point contact), and the velocity loses its part that would move them
/// (`v ← v − J⁺ J v`).
fn states(
    model: &Model,
    q0: &[f64],
    contacts: &[HeldContact],
    kind: StateKind,
) -> Result<Vec<(Vec<f64>, Vec<f64>)>> {
    let mut rng = Rng::new(42);
    let mut data = Data::new(model);
    let targets: Vec<Se3> = {
        forward_kinematics(model, &mut data, q0);
        contacts
            .iter()
            .map(|c| data.o_m_i[c.body].compose(&c.placement))
            .collect()
    };
    let rows: usize = contacts.iter().map(|c| c.dim).sum();
    let mut jac = DMatrix::zeros(rows, model.nv);
    let mut err = DVector::zeros(rows);
    let mut scratch = Matrix6xX::zeros(model.nv);
    let mut out = Vec::with_capacity(64);
    for _ in 0..64 {
        let dq = rng.vector(model.nv, -0.05, 0.05);
        let mut q = vec![0.0; model.nq];
        integrate(model, q0, &dq, &mut q);
        let mut v = DVector::from_vec(rng.vector(model.nv, -0.3, 0.3));
        if kind == StateKind::Held && rows > 0 {
            // The contact Jacobian (local axes, the rows each contact holds) and error.
            let mut linearize = |q: &[f64], jac: &mut DMatrix<f64>, err: &mut DVector<f64>| {
                compute_joint_jacobians(model, &mut data, q);
                let mut r = 0;
                for (c, target) in contacts.iter().zip(&targets) {
                    let x = data.o_m_i[c.body].compose(&c.placement);
                    let e = log6(&target.inv_compose(&x)).to_vector();
                    body_point_jacobian(
                        model,
                        &data,
                        c.body,
                        &c.placement,
                        ReferenceFrame::Local,
                        &mut scratch,
                    );
                    let first = 6 - c.dim; // a point contact holds its position only
                    for k in 0..c.dim {
                        err[r + k] = e[first + k];
                        jac.row_mut(r + k).copy_from(&scratch.row(first + k));
                    }
                    r += c.dim;
                }
            };
            // Least-norm step J⁺ b = Jᵀ (J Jᵀ)⁻¹ b.
            let pinv = |jac: &DMatrix<f64>, b: &DVector<f64>| -> Result<DVector<f64>> {
                let chol = (jac * jac.transpose())
                    .cholesky()
                    .context("the contact frames' Jacobian is singular at a bench state")?;
                Ok(jac.transpose() * chol.solve(b))
            };
            let mut converged = false;
            for _ in 0..50 {
                linearize(&q, &mut jac, &mut err);
                // 1e-12 m or rad: round-off of a pose a metre from the origin.
                if err.amax() <= 1e-12 {
                    converged = true;
                    break;
                }
                let step = -pinv(&jac, &err)?;
                let before = q.clone();
                integrate(model, &before, step.as_slice(), &mut q);
            }
            if !converged {
                bail!("cannot bring the contact frames back to their initial placements");
            }
            v -= pinv(&jac, &(&jac * &v))?;
        }
        out.push((q, v.as_slice().to_vec()));
    }
    Ok(out)
}

/// A contact of the controller as the bench holds it: its body, the contact frame on that
/// body, and how many rows it holds (6 for a surface, 3 for a point).
struct HeldContact {
    body: usize,
    placement: Se3,
    dim: usize,
}

/// The controller's contacts resolved against its model.
fn held_contacts(ctrl: &Controller) -> Result<Vec<HeldContact>> {
    let model = ctrl.model();
    ctrl.contacts()
        .map(|c| {
            let f = model.frame_id(&c.frame).with_context(|| {
                format!("contact '{}': no frame '{}' in the model", c.name, c.frame)
            })?;
            let frame = &model.frames[f];
            Ok(HeldContact {
                body: frame.body,
                placement: frame.placement.compose(&c.placement),
                dim: c.model.dim(),
            })
        })
        .collect()
}

const STAGES: [&str; 4] = ["kinematics", "dynamics", "levels", "real_force"];

fn bench(
    file: &Path,
    urdf: Option<&Path>,
    as_json: bool,
    budget: f64,
    kind: StateKind,
    save: Option<&Path>,
) -> Result<()> {
    if !(budget.is_finite() && budget > 0.0 && budget <= 3600.0) {
        bail!("--budget {budget}: expected 0 < seconds ≤ 3600");
    }
    let (mut ctrl, q0) = load(file, urdf)?;
    let held = held_contacts(&ctrl)?;
    let states = states(ctrl.model(), &q0, &held, kind)
        .with_context(|| format!("{}: bench states", file.display()))?;
    if let Some(path) = save {
        let model = ctrl.model();
        let joints: Vec<_> = model
            .joints
            .iter()
            .skip(1)
            .map(|j| {
                json!({"name": j.name, "q_index": j.q_index, "v_index": j.v_index,
                       "nq": j.nq(), "nv": j.nv()})
            })
            .collect();
        let (qs, vs): (Vec<_>, Vec<_>) = states.iter().cloned().unzip();
        let doc = json!({"model": model.name, "nq": model.nq, "nv": model.nv,
                         "joints": joints, "q0": q0, "q": qs, "v": vs});
        std::fs::write(path, serde_json::to_string(&doc)?)
            .with_context(|| format!("--save-states {}", path.display()))?;
    }
    let nlev = ctrl.output().report.levels.len();
    // Warm-up: caches, branch predictors, and any state carried from cycle to cycle.
    for (q, v) in &states {
        ctrl.compute(q, v)?;
    }
    let budget = Duration::from_secs_f64(budget);
    let mut per_call: Vec<u64> = Vec::new();
    // Per stage (the four, then each level): every cycle's time, for the mean and the median.
    let mut stage_ns: Vec<Vec<u64>> = vec![Vec::new(); 4 + nlev];
    let mut lcp_cycles = vec![0usize; nlev];
    let (mut ok, mut degraded, mut safe) = (0usize, 0usize, 0usize);
    // The real-force QP: active-set changes, and cycles that needed Δf_v (the second QP).
    let (mut qp_iterations, mut adjusted, mut reduced) = (0usize, 0usize, 0usize);
    let start = Instant::now();
    'outer: loop {
        for (q, v) in &states {
            let t0 = Instant::now();
            let out = ctrl.compute(q, v)?;
            per_call.push(t0.elapsed().as_nanos() as u64);
            let t = &out.report.timings;
            for (s, x) in stage_ns.iter_mut().zip([
                t.kinematics_ns,
                t.dynamics_ns,
                t.levels_ns,
                t.real_force_ns,
            ]) {
                s.push(x);
            }
            for (l, r) in out.report.levels.iter().enumerate() {
                stage_ns[4 + l].push(r.time_ns);
                lcp_cycles[l] += usize::from(r.iterations > 0);
            }
            qp_iterations += out.report.real_force.qp_iterations;
            adjusted += usize::from(out.report.real_force.method == RealForceMethod::QpAdjusted);
            reduced += usize::from(out.report.real_force.reduced);
            match out.report.status {
                Status::Ok => ok += 1,
                Status::Degraded => degraded += 1,
                Status::Safe(_) => safe += 1,
            }
            if per_call.len() >= 1_000_000 || start.elapsed() > budget {
                break 'outer;
            }
        }
    }
    let n = per_call.len();
    // The mean as well: where the real-force QP needs its adjusting stage in about half the
    // states, the per-cycle times are bimodal and the median sits between the modes.
    let cycle_mean = per_call.iter().sum::<u64>() as f64 / n as f64;
    per_call.sort_unstable();
    let median = per_call[n / 2];
    // Mean and median of one stage's times.
    let summary = |x: &mut Vec<u64>| {
        let mean = x.iter().sum::<u64>() as f64 / n as f64;
        x.sort_unstable();
        (mean, x[n / 2])
    };
    let model = ctrl.model();
    let rep = &ctrl.output().report;
    let mut stages = Map::new();
    for (name, x) in STAGES.iter().zip(stage_ns.iter_mut()) {
        let (mean, median) = summary(x);
        stages.insert(
            name.to_string(),
            json!({ "mean_ns": mean, "median_ns": median }),
        );
    }
    stages["real_force"]["qp_iterations_mean"] = json!(qp_iterations as f64 / n as f64);
    stages["real_force"]["adjusted_fraction"] = json!(adjusted as f64 / n as f64);
    // Of those, the cycles whose adjusting QP was solved reduced (`Settings::reduced_qp`).
    stages["real_force"]["reduced_fraction"] = json!(reduced as f64 / n as f64);
    let mut rows = Map::new();
    for (l, r) in rep.levels.iter().enumerate() {
        let key = format!("level_{}", r.level);
        let (mean, median) = summary(&mut stage_ns[4 + l]);
        stages.insert(
            key.clone(),
            json!({
                "mean_ns": mean,
                "median_ns": median,
                "lcp_fraction": lcp_cycles[l] as f64 / n as f64,
            }),
        );
        rows.insert(key, json!(r.rows));
    }
    // Force variables of the real-force QP (eq. 5-6) and its inequality rows (eq. 10).
    let forces: usize = ctrl.contacts().map(|c| c.model.dim()).sum();
    let inequalities: usize = ctrl.contacts().map(|c| c.rows()).sum();
    rows.insert("contact_forces".into(), json!(forces));
    rows.insert("contact_inequalities".into(), json!(inequalities));
    let out = json!({
        "file": file.display().to_string(),
        "model": model.name,
        "cycle": { "median_ns": median, "mean_ns": cycle_mean, "cycles": n },
        "stages": stages,
        "nv": model.nv,
        "rows": rows,
        "status": { "ok": ok, "degraded": degraded, "safe": safe },
        "states": {
            "count": states.len(),
            // The flag's own spelling (`--states`), so the two cannot drift apart.
            "kind": clap::ValueEnum::to_possible_value(&kind).map(|v| v.get_name().to_string()),
            "contacts_held": if kind == StateKind::Held { held.len() } else { 0 },
        },
    });
    if as_json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{} on {} (nv = {}), {} cycles on {} seeded states near the initial posture ({}):",
        file.display(),
        model.name,
        model.nv,
        n,
        states.len(),
        match kind {
            StateKind::Held if !held.is_empty() => "contacts held",
            StateKind::Held => "no contacts",
            StateKind::Free => "contacts not held",
        }
    );
    println!("  cycle        median {median:>9} ns, mean {cycle_mean:>9.0} ns");
    let line = |name: &str, indent: &str| {
        let rows = rows
            .get(name)
            .map(|r| format!("  ({r} rows)"))
            .unwrap_or_default();
        let mean = stages[name]["mean_ns"].as_f64().unwrap_or(0.0);
        let median = &stages[name]["median_ns"];
        println!("  {indent}{name:<12} mean {mean:>9.0} ns, median {median:>9} ns{rows}");
    };
    for name in STAGES {
        line(name, "");
        if name == "levels" {
            for r in rep.levels.iter().rev() {
                line(&format!("level_{}", r.level), "  ");
            }
        }
    }
    println!(
        "  contacts: {} force variables, {} inequality rows; status: {ok} ok, {degraded} degraded, {safe} safe",
        rows["contact_forces"], rows["contact_inequalities"]
    );
    if forces > 0 {
        println!(
            "  real-force QP: {:.0} % of cycles adjusted ({:.0} % reduced), {:.1} active-set changes per cycle",
            100.0 * adjusted as f64 / n as f64,
            100.0 * reduced as f64 / n as f64,
            qp_iterations as f64 / n as f64
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Held states put every sole back on its initial placement, at rest, and stay near the
    /// initial posture; free states are the raw perturbations (the soles off by centimetres).
    #[test]
    fn held_states_keep_the_soles_in_place_at_rest() {
        let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs/humanoid38-stand.toml");
        let (ctrl, q0) = load(&spec, None).unwrap();
        let held = held_contacts(&ctrl).unwrap();
        assert_eq!(held.len(), 2);
        let model = ctrl.model();
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, &q0);
        let targets: Vec<Se3> = held
            .iter()
            .map(|c| data.o_m_i[c.body].compose(&c.placement))
            .collect();
        for (kind, off) in [(StateKind::Held, false), (StateKind::Free, true)] {
            let (mut worst_pose, mut worst_vel, mut worst_dq) = (0.0f64, 0.0f64, 0.0f64);
            for (q, v) in states(model, &q0, &held, kind).unwrap() {
                // Checked another way than the projection works: the frames' positions and
                // rotation matrices against the initial ones, and their velocities from the
                // velocity pass, not from the Jacobian.
                gid_rbd::forward_kinematics_velocity(model, &mut data, &q, &v);
                for (c, t) in held.iter().zip(&targets) {
                    let x = data.o_m_i[c.body].compose(&c.placement);
                    worst_pose = worst_pose
                        .max((x.trans - t.trans).amax())
                        .max((x.rot - t.rot).amax());
                    let w = gid_rbd::body_point_velocity(
                        &data,
                        c.body,
                        &c.placement,
                        ReferenceFrame::Local,
                    );
                    worst_vel = worst_vel.max(w.ang.amax()).max(w.lin.amax());
                }
                let mut dq = vec![0.0; model.nv];
                gid_rbd::difference(model, &q0, &q, &mut dq);
                worst_dq = worst_dq.max(dq.iter().fold(0.0f64, |m, x| m.max(x.abs())));
            }
            if off {
                // ±0.05 on ~7 DOFs of each leg's chain moves a sole by centimetres.
                assert!(worst_pose > 1e-2, "free states: {worst_pose}");
            } else {
                // Converged to 1e-12 (the Gauss-Newton stop); the velocity's residual is
                // round-off of J J⁺ on entries of about 1.
                assert!(worst_pose <= 1e-12, "held pose error {worst_pose}");
                assert!(worst_vel <= 1e-12, "held sole velocity {worst_vel}");
            }
            // The projection is a least-norm correction: the states stay near q0 (each DOF
            // drawn within ±0.05; the correction adds at most a few times that).
            assert!(worst_dq < 0.2, "{kind:?}: {worst_dq}");
        }
    }
}
