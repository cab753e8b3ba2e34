//! Running a scenario: build the loop from the files, step it, sample at the log rate, and
//! evaluate the declared checks on the samples.

use std::time::Instant;

use gid_rbd::Se3;
use gid_robot::RobotFile;
use nalgebra::Vector3;
use serde_json::Value;

use super::checks::{angle_deg, evaluate, CheckOutcome, Context, Samples};
use super::phases::Sequencer;
use super::scene::{Probe, SceneSample};
use super::Scenario;
use crate::{ClosedLoop, GraspState, GraspSupervisor, LoopError, PoseIntegral};

/// A time series with one column per signal; each header names the signal and its SI unit.
#[derive(Clone, Debug, Default)]
pub struct Log {
    /// Column headers, e.g. `t [s]`.
    pub headers: Vec<String>,
    /// The rows, one after the other (`headers.len()` values each).
    pub values: Vec<f64>,
}

impl Log {
    /// The rows.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.values.chunks(self.headers.len().max(1))
    }
    /// The column called `header`, as `(t, value)` pairs.
    pub fn column(&self, header: &str) -> Option<Vec<(f64, f64)>> {
        let c = self.headers.iter().position(|h| h == header)?;
        Some(self.rows().map(|r| (r[0], r[c])).collect())
    }
}

/// What a run gives back.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Measured figures, in order.
    pub metrics: Vec<(String, Value)>,
    /// The declared checks, then the loop's own (divergence, IJU faults).
    pub checks: Vec<CheckOutcome>,
    /// The log at the log rate.
    pub log: Log,
    /// Simulated time reached [s].
    pub simulated_s: f64,
    /// Wall time of the loop [s].
    pub wall_s: f64,
    /// Whether the watcher stopped the run before its end.
    pub interrupted: bool,
    /// The plant's true configuration at each log row (the plant model's layout: the URDF on
    /// [`RunResult::plant_base`], no joint locked).
    pub plant_q: Vec<Vec<f64>>,
    /// The URDF the plant was read from (absolute where it could be made so).
    pub urdf: std::path::PathBuf,
    /// The plant model's base: free for a wheeled or free robot, fixed for a fixed one.
    pub plant_base: gid_rbd::BaseKind,
    /// Each event's name and link.
    pub events: Vec<(String, String)>,
    /// At each log row, for each event: its point of application (world), force and moment
    /// (world axes), as the plant applied them.
    pub event_samples: Vec<Vec<[[f64; 3]; 3]>>,
    /// The frames the checks read, and where each was at the start (position, quaternion
    /// `[x, y, z, w]`): their targets.
    pub targets: Vec<(String, [f64; 3], [f64; 4])>,
    /// The scene, if the scenario has one.
    pub scene: Option<SceneRecord>,
    /// The robot's contacts with the floor (wheels, casters, soles), by name.
    pub ground_names: Vec<String>,
    /// At each log row, each floor contact touching: its index in
    /// [`RunResult::ground_names`], its point (world; a sole's centre of pressure) and the
    /// floor's force on the robot (world axes), as the plant applied them.
    pub ground_samples: Vec<Vec<GroundContact>>,
}

/// A floor contact at one log row: its index in [`RunResult::ground_names`], its point (world)
/// and the floor's force on the robot (world axes).
pub type GroundContact = (usize, [f64; 3], [f64; 3]);

/// The floor contacts of the plant's last step, one per wheel (its link's name), caster
/// (`caster_<i>`, its place in the robot file) and sole (its name; its corners summed, at their
/// centre of pressure), appended to `out` by index into `names`.
fn ground_contacts(lp: &mut ClosedLoop, names: &mut Vec<String>, out: &mut Vec<GroundContact>) {
    use gid_sim::plant::ContactKind;
    let plant = lp.plant();
    // Per contact: the force sum, the normal-weighted point sum, the normal sum.
    let mut acc: Vec<(usize, Vector3<f64>, Vector3<f64>, f64)> = Vec::new();
    for c in plant.contacts() {
        if !matches!(
            c.kind,
            ContactKind::Wheel | ContactKind::Caster | ContactKind::Sole
        ) {
            continue;
        }
        // Casters may share a link (the base's): they go by their place in the robot file.
        let name = match c.kind {
            ContactKind::Caster => format!("caster_{}", c.index),
            _ => plant.contact_name(c).to_string(),
        };
        let k = match names.iter().position(|n| *n == name) {
            Some(k) => k,
            None => {
                names.push(name);
                names.len() - 1
            }
        };
        let w = c.force.z.max(0.0);
        match acc.iter_mut().find(|a| a.0 == k) {
            Some(a) => {
                a.1 += c.force;
                a.2 += c.point * w;
                a.3 += w;
            }
            None => acc.push((k, c.force, c.point * w, w)),
        }
    }
    for (k, f, pw, w) in acc {
        if w > 0.0 {
            let p = pw / w;
            out.push((k, [p.x, p.y, p.z], [f.x, f.y, f.z]));
        }
    }
}

/// The scene of a run, for the replay.
#[derive(Clone, Debug)]
pub struct SceneRecord {
    /// The static supports (the floor left out): name, centre and size [m].
    pub supports: Vec<(String, [f64; 3], [f64; 3])>,
    /// The object's name and size [m].
    pub object: (String, [f64; 3]),
    /// The pads' links.
    pub pads: Vec<String>,
    /// At each log row: the object's centre and orientation `[x, y, z, w]`, and each pad's
    /// centre and force on the object (world).
    pub samples: Vec<SceneSample>,
}

/// Called about every 0.1 s of simulated time with the time reached; returning `false` stops
/// the run there (it is then reported as interrupted).
pub type Watch<'a> = &'a mut dyn FnMut(f64) -> bool;

/// Runs a scenario to its end.
pub fn run(sc: &Scenario) -> Result<RunResult, LoopError> {
    run_with(sc, &mut |_| true)
}

/// The name under which checks and signals read the robot's centre of mass.
pub const COM: &str = "com";

/// The true pose of a tracked frame: a plant frame, or (`None`) the robot's centre of mass.
fn tracked_pose(lp: &mut ClosedLoop, frame: Option<usize>) -> Se3 {
    match frame {
        Some(f) => lp.plant().frame_pose(f),
        None => Se3::from_translation(lp.plant().center_of_mass()),
    }
}

/// How far the robot's centre of mass, projected on the floor, lies inside the polygon of the
/// sole corners that carry load in the last step [m] (negative: outside); `None` when no sole
/// corner carries load.
fn support_margin(lp: &mut ClosedLoop) -> Option<f64> {
    let c = lp.plant().center_of_mass();
    let points: Vec<[f64; 2]> = lp
        .plant()
        .contacts()
        .iter()
        .filter(|f| f.kind == gid_sim::plant::ContactKind::Sole && f.force.z > 0.0)
        .map(|f| [f.point.x, f.point.y])
        .collect();
    super::checks::polygon_margin(&points, [c.x, c.y])
}

/// Whether some corner of some sole carried no load in the last step (it lifted off).
fn sole_lifted(lp: &mut ClosedLoop, soles: usize) -> bool {
    let mut loaded = vec![0usize; soles];
    for f in lp.plant().contacts() {
        if f.kind == gid_sim::plant::ContactKind::Sole && f.force.z > 0.0 {
            if let Some(n) = loaded.get_mut(f.index) {
                *n += 1;
            }
        }
    }
    loaded.iter().any(|&n| n < 4)
}

fn yaw(r: &nalgebra::Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

/// A scenario's robot file, its controller with the targets set from the initial posture, and
/// that posture (the controller's `q`): what [`build_controller`] gives.
pub struct Start {
    /// The robot file.
    pub robot: RobotFile,
    /// The controller of `[controller]` on the robot file's model, its targets where the
    /// initial posture puts the frames.
    pub ctrl: gid_control::Controller,
    /// The initial posture `[initial]` (others at the neutral configuration).
    pub q0: Vec<f64>,
}

/// Reads the robot file and builds the controller at the initial posture, as a run starts.
pub fn build_controller(sc: &Scenario) -> Result<Start, LoopError> {
    let robot_path = sc.robot_path();
    let robot = RobotFile::load(&robot_path).map_err(|e| LoopError::invalid("robot", e))?;
    let cm = robot
        .controller_model()
        .map_err(|e| LoopError::invalid("robot", e))?;
    let mut ctrl = sc
        .controller
        .build_for_robot(&cm)
        .map_err(|e| LoopError::invalid("controller", e))?;
    let mut q0 = sc.initial_configuration(ctrl.model(), &robot.urdf)?;
    crate::stand_on_floor(&robot, ctrl.model(), &mut q0)?;
    ctrl.set_targets_from_state(&q0)
        .map_err(|e| LoopError::invalid("initial", e))?;
    Ok(Start { robot, ctrl, q0 })
}

/// A scenario's closed loop as [`run`] builds it, before its first tick: the loop with the
/// scenario's events added, its integral supervisors, its phases and grasp supervisor, and the
/// initial posture. `gid serve` steps one live with [`Built::tick`].
pub struct Built {
    /// The loop.
    pub lp: ClosedLoop,
    /// The integral supervisors, updated when GID is due.
    pub integrals: Vec<PoseIntegral>,
    grasp: Option<GraspSupervisor>,
    sequencer: Sequencer,
    probe: Option<Probe>,
    phase_times: std::collections::BTreeMap<String, [f64; 2]>,
    scene: Option<gid_sim::scene::Scene>,
    /// The initial configuration (the controller's layout).
    pub q0: Vec<f64>,
    q_est: Vec<f64>,
}

impl Built {
    /// One board period: the integrals when GID is due (on the state the loop estimated for it
    /// last period), then the loop's tick with the phases and the grasp supervisor.
    pub fn tick(&mut self) {
        tick(
            &mut self.lp,
            &mut self.integrals,
            &mut self.q_est,
            &mut self.sequencer,
            &mut self.grasp,
        );
    }
}

/// One board period of a scenario's loop: the integrals when GID is due (on the state the loop
/// estimated for it last period, kept in `q_est`), then the loop's tick with the phases and the
/// grasp supervisor.
fn tick(
    lp: &mut ClosedLoop,
    integrals: &mut [PoseIntegral],
    q_est: &mut [f64],
    sequencer: &mut Sequencer,
    grasp: &mut Option<GraspSupervisor>,
) {
    if lp.gid_due() {
        q_est.copy_from_slice(lp.estimated_q());
        let dt = lp.control_dt();
        for i in integrals.iter_mut() {
            i.update(lp.controller(), q_est, dt);
        }
    }
    lp.tick_with(|ctrl, q, v, t| {
        sequencer.update(ctrl, q, t, grasp.as_mut());
        if let Some(g) = grasp.as_mut() {
            g.update(ctrl, q, v, t);
        }
    });
}

/// Builds a scenario's closed loop (controller, initial posture, integrals, scene, phases,
/// grasp, events), and returns it with the robot file it was built from.
pub fn build(sc: &Scenario) -> Result<(RobotFile, Built), LoopError> {
    let Start {
        robot,
        mut ctrl,
        q0,
    } = build_controller(sc)?;
    let mut integrals = Vec::new();
    for (task, spec) in &sc.integrals {
        let id = ctrl
            .task(task)
            .ok_or_else(|| LoopError::invalid(format!("integrals.{task}"), "no such task"))?;
        integrals.push(
            PoseIntegral::new(&mut ctrl, id, &q0, spec.rate, spec.limit).map_err(
                |LoopError::Invalid { why, .. }| {
                    LoopError::invalid(format!("integrals.{task}"), why)
                },
            )?,
        );
    }
    let scene = sc.scene.as_ref().map(|s| s.scene()).transpose()?;
    let settings = sc.loop_.settings(gid_sim::plant::PlantSettings {
        scene: scene.clone(),
        ..sc.plant.settings()
    });
    let mut lp = ClosedLoop::new(&robot, ctrl, &q0, settings)?;
    let to_world = lp.controller_to_world();
    let grasp = match (&sc.grasp, &sc.scene) {
        (Some(g), Some(s)) => Some(g.supervisor(s, lp.controller(), &q0, &to_world)?),
        _ => None,
    };
    let phase_times = sc.timeline("phases")?;
    let sequencer = Sequencer::new(
        &sc.phases,
        &phase_times,
        lp.controller(),
        &sc.controller,
        &q0,
        grasp.as_ref().map(|g| g.told()),
    )?;
    let probe = sc.scene.as_ref().map(|s| {
        Probe::new(
            s,
            sc.grasp.as_ref().map_or(1.0, |g| g.limits.friction),
            to_world,
        )
    });
    for (name, e) in &sc.events {
        lp.add_interaction(name, &e.interaction(name)?)
            .map_err(|err| LoopError::invalid(format!("events.{name}"), err))?;
    }
    let q_est = q0.clone();
    Ok((
        robot,
        Built {
            lp,
            integrals,
            grasp,
            sequencer,
            probe,
            phase_times,
            scene,
            q0,
            q_est,
        },
    ))
}

/// Runs a scenario, with a watcher (progress, interruption).
pub fn run_with(sc: &Scenario, watch: Watch<'_>) -> Result<RunResult, LoopError> {
    let (robot, built) = build(sc)?;
    let Built {
        mut lp,
        mut integrals,
        mut grasp,
        mut sequencer,
        mut probe,
        phase_times,
        scene,
        q0,
        ..
    } = built;
    let model = lp.controller().model().clone();

    // What is sampled: every frame a check or a signal reads, and the base of a wheeled robot.
    let wheeled = robot.wheels().is_some();
    let mut frames: Vec<String> = Vec::new();
    let mut track = |f: &str| {
        if !frames.iter().any(|x| x == f) {
            frames.push(f.to_string());
        }
    };
    for c in sc.checks.values().chain(sc.metrics.values()) {
        if let Some(l) = c.link(&sc.events) {
            track(l);
        }
    }
    let mut joint_cols: Vec<(String, usize, bool)> = Vec::new(); // header, index, is torque
    for s in &sc.signals {
        match (s.kind.as_str(), &s.joint, &s.frame) {
            ("frame", None, Some(f)) => track(f),
            (k @ ("gid_torque" | "estimated_q"), Some(j), None) => {
                let jid = model.joint_id(j).filter(|&i| model.joints[i].nv() == 1).ok_or_else(|| {
                    LoopError::invalid("signal", format!("'{j}' is not a 1-DOF joint of the controller"))
                })?;
                let jt = &model.joints[jid];
                if k == "gid_torque" {
                    joint_cols.push((format!("{j} gid_torque [N m]"), jt.v_index, true));
                } else {
                    joint_cols.push((format!("{j} estimated_q [rad]"), jt.q_index, false));
                }
            }
            _ => {
                return Err(LoopError::invalid(
                    "signal",
                    format!(
                        "kind '{}' needs `frame` (frame) or `joint` (gid_torque, estimated_q), nothing else",
                        s.kind
                    ),
                ))
            }
        }
    }
    let base_frame = robot
        .urdf_model(&gid_rbd::UrdfOptions::default())
        .map_err(|e| LoopError::invalid("robot", e))?
        .model
        .body_names[0]
        .clone();
    if wheeled {
        track(&base_frame);
    }
    if let Some(s) = &sc.scene {
        track(&s.object.name);
    }
    // `com` is the robot's true centre of mass (no orientation), unless the URDF has a link of
    // that name.
    let mut frame_ids: Vec<Option<usize>> = Vec::new();
    for f in &frames {
        let id = lp.plant().model().frame_id(f);
        if id.is_none() && f != COM {
            return Err(LoopError::invalid(
                f.as_str(),
                format!(
                    "no such link in {} (read by a check or a signal)",
                    robot.urdf.display()
                ),
            ));
        }
        frame_ids.push(id);
    }
    let event_names: Vec<String> = sc.events.keys().cloned().collect();
    // Each event's point, in the body of its link, for the record.
    let mut event_points = Vec::new();
    for e in sc.events.values() {
        let m = lp.plant().model();
        let f = m.frame_id(&e.link).ok_or_else(|| {
            LoopError::invalid(&e.link, format!("no such link in {}", robot.urdf.display()))
        })?;
        let fr = &m.frames[f];
        event_points.push((fr.body, fr.placement.act_point(&Vector3::from(e.point))));
    }
    let mut event_samples = Vec::new();
    let mut ground_names = Vec::new();
    let mut ground_samples = Vec::new();

    let mut headers: Vec<String> = vec!["t [s]".into()];
    if wheeled {
        for h in [
            "base_x [m]",
            "base_y [m]",
            "base_yaw [rad]",
            "odometry_x [m]",
            "odometry_y [m]",
            "odometry_yaw [rad]",
            "l_wheel gid_torque [N m]",
            "r_wheel gid_torque [N m]",
        ] {
            headers.push(h.into());
        }
    }
    headers.push("kinetic_energy [J]".into());
    let soles = !robot.soles.is_empty();
    if soles {
        headers.push("support_margin [m]".into());
    }
    for e in &event_names {
        for a in ["x", "y", "z"] {
            headers.push(format!("{e} force_{a} [N]"));
        }
        for a in ["x", "y", "z"] {
            headers.push(format!("{e} torque_{a} [N m]"));
        }
    }
    for f in &frames {
        for a in ["x", "y", "z"] {
            headers.push(format!("{f} {a} [m]"));
        }
        headers.push(format!("{f} position_error [m]"));
        headers.push(format!("{f} orientation_error [deg]"));
    }
    for (h, _, _) in &joint_cols {
        headers.push(h.clone());
    }
    if let Some(p) = &probe {
        headers.extend(p.headers(grasp.is_some()));
    }
    // The plant's robot (an object is appended after it).
    let robot_nq = lp.plant().model().nq - if scene.is_some() { 7 } else { 0 };
    let mut scene_samples = Vec::new();

    let board_dt = lp.board_dt();
    let steps = (sc.duration / board_dt).round().max(1.0) as u64;
    let log_every = ((1.0 / (sc.log_rate * board_dt)).round() as u64).max(1);
    let start: Vec<Se3> = frame_ids
        .iter()
        .map(|&f| tracked_pose(&mut lp, f))
        .collect();
    let mut samples = Samples {
        t: Vec::new(),
        dt: log_every as f64 * board_dt,
        grasp: Vec::new(),
        object_half: probe.as_ref().map_or(Vector3::zeros(), |p| p.half()),
        frames: frames.clone(),
        poses: Vec::new(),
        start: start.clone(),
        kinetic: Vec::new(),
        support: Vec::new(),
        lifted: Vec::new(),
    };
    let mut log = Log {
        headers,
        values: Vec::new(),
    };
    let mut plant_q = Vec::new();
    let mut q_est = q0.clone();
    let mut diverged_at = None;
    let mut interrupted = false;
    let watch_every = ((0.1 / board_dt).round() as u64).max(1);
    let wall = Instant::now();
    let mut row: Vec<f64> = Vec::with_capacity(log.headers.len());
    for k in 0..steps {
        tick(
            &mut lp,
            &mut integrals,
            &mut q_est,
            &mut sequencer,
            &mut grasp,
        );
        if lp.plant().has_diverged() {
            diverged_at = Some(lp.time());
            break;
        }
        if k % log_every == 0 || k + 1 == steps {
            row.clear();
            let t = lp.time();
            row.push(t);
            let poses: Vec<Se3> = frame_ids
                .iter()
                .map(|&f| tracked_pose(&mut lp, f))
                .collect();
            if wheeled {
                let bi = frames.iter().position(|f| *f == base_frame).unwrap_or(0);
                let b = poses[bi];
                let qe = lp.estimated_q();
                let w = lp.wheel_torques();
                row.extend([
                    b.trans.x,
                    b.trans.y,
                    yaw(&b.rot),
                    qe[0],
                    qe[1],
                    qe[2],
                    w[0],
                    w[1],
                ]);
            }
            let ke = lp.plant().kinetic_energy();
            row.push(ke);
            let margin = if soles { support_margin(&mut lp) } else { None };
            if soles {
                row.push(margin.unwrap_or(f64::NAN));
            }
            let mut applied = Vec::with_capacity(event_names.len());
            for (e, (body, p)) in event_names.iter().zip(&event_points) {
                let (f, m) = lp
                    .interaction_wrench(e)
                    .unwrap_or((Vector3::zeros(), Vector3::zeros()));
                row.extend(f.iter().chain(m.iter()));
                let at = lp.plant().body_pose(*body).act_point(p);
                applied.push([at.into(), f.into(), m.into()]);
            }
            event_samples.push(applied);
            let mut ground = Vec::new();
            ground_contacts(&mut lp, &mut ground_names, &mut ground);
            ground_samples.push(ground);
            for (p, p0) in poses.iter().zip(&start) {
                row.extend(p.trans.iter());
                row.push((p.trans - p0.trans).norm());
                row.push(angle_deg(p, p0));
            }
            for (_, i, torque) in &joint_cols {
                row.push(if *torque {
                    lp.gid_torques()[*i]
                } else {
                    lp.estimated_q()[*i]
                });
            }
            if let Some(p) = probe.as_mut() {
                let (g, scene) = p.sample(&mut lp, grasp.as_ref(), &mut row);
                samples.grasp.extend(g);
                scene_samples.push(scene);
            }
            log.values.extend_from_slice(&row);
            samples.t.push(t);
            samples.poses.push(poses);
            samples.kinetic.push(ke);
            if soles {
                samples.support.push(margin);
                samples.lifted.push(sole_lifted(&mut lp, robot.soles.len()));
            }
            plant_q.push(lp.plant().q()[..robot_nq].to_vec());
        }
        if k % watch_every == 0 && !watch(lp.time()) {
            interrupted = true;
            break;
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let simulated_s = lp.time();

    let cx = Context {
        events: &sc.events,
        phases: &phase_times,
        grasp: grasp.is_some(),
    };
    let mut checks: Vec<CheckOutcome> = sc
        .checks
        .iter()
        .map(|(name, c)| evaluate(name, c, &cx, sc.duration, &samples))
        .collect();
    let whole = [0.0, simulated_s];
    // A run whose state left physics fails here, whatever the windows above saw.
    checks.push(CheckOutcome::at_most(
        "simulation_diverged_at_s",
        diverged_at.unwrap_or(0.0),
        0.0,
        whole,
    ));
    let faults = lp.iju_faults();
    checks.push(CheckOutcome::at_most(
        "iju_faults",
        faults.len() as f64,
        0.0,
        whole,
    ));
    if scene.is_some() {
        checks.push(CheckOutcome::at_most(
            "plant_contact_failures",
            lp.plant().contact_failures() as f64,
            0.0,
            whole,
        ));
    }
    // A grasp the object's GID found infeasible before the object moved was let go.
    let aborted_at = match grasp.as_ref().map(|g| g.state()) {
        Some(GraspState::Aborted(t)) => Some(t),
        _ => None,
    };
    if grasp.is_some() {
        checks.push(CheckOutcome::at_most(
            "grasp_aborted",
            if aborted_at.is_some() { 1.0 } else { 0.0 },
            0.0,
            whole,
        ));
    }

    let st = lp.stats().clone();
    let mut metrics: Vec<(String, Value)> = Vec::new();
    for (name, c) in &sc.metrics {
        let v = evaluate(name, c, &cx, sc.duration, &samples).value;
        metrics.push((
            name.clone(),
            v.and_then(serde_json::Number::from_f64)
                .map_or(Value::Null, Value::Number),
        ));
    }
    let mut num = |k: &str, v: f64| {
        metrics.push((
            k.into(),
            serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number),
        ))
    };
    num("gid_cycles", st.gid_cycles as f64);
    num("gid_safe_cycles", st.gid_safe as f64);
    num(
        "gid_mean_us",
        1e6 * st.gid_wall / st.gid_cycles.max(1) as f64,
    );
    num("iju_saturated_periods", st.iju_saturations as f64);
    num("contact_failures", lp.plant().contact_failures() as f64);
    if let Some(g) = &grasp {
        num("grasp_infeasible_cycles", g.infeasible_cycles() as f64);
        if let Some(t) = aborted_at {
            num("grasp_aborted_at_s", t);
        }
    }
    num(
        "closed_loop_real_time_factor",
        if wall_s > 0.0 {
            simulated_s / wall_s
        } else {
            0.0
        },
    );
    let names: Vec<String> = lp
        .plant()
        .drive_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let sat: serde_json::Map<String, Value> = names
        .iter()
        .zip(&st.drive_saturations)
        .filter(|(_, &n)| n > 0)
        .map(|(name, &n)| (name.clone(), Value::from(n)))
        .collect();
    metrics.push(("iju_saturated_periods_by_joint".into(), Value::Object(sat)));
    let fj: serde_json::Map<String, Value> = faults
        .into_iter()
        .map(|(n, f)| (n, Value::from(format!("{f:?}"))))
        .collect();
    metrics.push(("iju_faults_by_joint".into(), Value::Object(fj)));
    let targets = frames
        .iter()
        .zip(&start)
        .map(|(f, p)| {
            let q = nalgebra::UnitQuaternion::from_matrix(&p.rot);
            (f.clone(), p.trans.into(), [q.i, q.j, q.k, q.w])
        })
        .collect();
    Ok(RunResult {
        metrics,
        checks,
        log,
        simulated_s,
        wall_s,
        interrupted,
        plant_q,
        urdf: robot.urdf.canonicalize().unwrap_or(robot.urdf.clone()),
        plant_base: match robot.base {
            gid_robot::Base::Fixed(_) => gid_rbd::BaseKind::Fixed,
            gid_robot::Base::Wheeled(_) | gid_robot::Base::Free(_) => gid_rbd::BaseKind::Free,
        },
        events: sc
            .events
            .iter()
            .map(|(n, e)| (n.clone(), e.link.clone()))
            .collect(),
        event_samples,
        targets,
        scene: sc.scene.as_ref().map(|s| SceneRecord {
            supports: s
                .supports
                .iter()
                .map(|(n, b)| (n.clone(), b.centre, b.size))
                .collect(),
            object: (s.object.name.clone(), s.object.size),
            pads: probe.as_ref().map_or(Vec::new(), |p| p.pads().to_vec()),
            samples: scene_samples,
        }),
        ground_names,
        ground_samples,
    })
}
