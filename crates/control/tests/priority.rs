//! Strict priority (paper III-A, DESIGN.md section 3), as a property over random robots from
//! `robots/`, random states, random task sets of 3 or 4 levels on different links and random
//! targets: every check goes through forward dynamics (gid-rbd's ABA, which the controller does
//! not use) of the torques the controller returns, on the controller's own model with random
//! armature and viscosity.
//!
//! * The top level, when its rows are independent and no bound binds, gets exactly the
//!   acceleration its objective asks for (eq. 4, computed here from the kinematics), and that
//!   acceleration does not move when every lower level's targets, gains and force objectives
//!   change.
//! * With the top level switched off, the next level down becomes the top and the same holds
//!   for it against the posture below.
//! * The top level adds only `J_topᵀ f_top` to the torques.
//! * With force bounds that bind (eq. 3), the top level's force, recovered from the torques,
//!   and its residual `w = ẍ − ẍ_target` satisfy the complementarity of eq. 2 row by row, and
//!   the level's report (`bound_rows`, `active`, `max_residual`) says which rows bind.
//!
//! The free-floating humanoid stands on two foot contacts: its torques are realized by the QP
//! of eq. 5-6, and forward dynamics takes the returned torques and contact wrenches.

mod common;

use std::sync::OnceLock;

use common::*;
use gid_control::{
    Contact, ContactModel, Controller, ControllerBuilder, FramePart, JointSet, Objective, Output,
    RealForceMethod, Space, Status, Task, TaskId,
};
use gid_rbd::{
    body_point_jacobian, body_point_velocity, compute_joint_jacobians, crba,
    forward_kinematics_velocity, random_configuration, BaseKind, Data, Force, JointKind, Model,
    ReferenceFrame, Rng, Se3, UrdfOptions,
};
use gid_solve::ActiveBound;
use nalgebra::{DMatrix, DVector, Matrix6xX, Rotation3, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

#[derive(Clone, Copy, Debug)]
enum Kind {
    PandaFixed,
    MobileFixed,
    MobilePlanar,
    HumanoidFree,
}

const KINDS: [Kind; 4] = [
    Kind::PandaFixed,
    Kind::MobileFixed,
    Kind::MobilePlanar,
    Kind::HumanoidFree,
];

/// The URDF model of a kind, without effort limits: the final torque clamp is the subject of
/// other tests, and a clamped torque would break exact priority by design.
fn base_model(kind: Kind) -> &'static Model {
    static MODELS: OnceLock<Vec<Model>> = OnceLock::new();
    let models = MODELS.get_or_init(|| {
        KINDS
            .iter()
            .map(|&k| {
                let (file, base, locked) = match k {
                    Kind::PandaFixed => ("panda.urdf", BaseKind::Fixed, vec![]),
                    Kind::MobileFixed => ("mobile21.urdf", BaseKind::Fixed, vec![]),
                    Kind::MobilePlanar => (
                        "mobile21.urdf",
                        BaseKind::Planar,
                        vec!["l_wheel_joint".to_string(), "r_wheel_joint".to_string()],
                    ),
                    Kind::HumanoidFree => ("humanoid38.urdf", BaseKind::Free, vec![]),
                };
                let mut m = Model::from_urdf_file(
                    robot_path(file),
                    &UrdfOptions {
                        base,
                        locked_joints: locked,
                    },
                )
                .unwrap();
                for j in m.joints.iter_mut() {
                    j.effort = None;
                }
                m
            })
            .collect()
    });
    &models[kind as usize]
}

/// The model with random armature `I_a` and viscosity `ν_a` on every actuated joint (eq. 11).
fn model_with_dynamics(kind: Kind, rng: &mut Rng) -> Model {
    let mut m = base_model(kind).clone();
    let names: Vec<String> = m
        .joints
        .iter()
        .skip(1)
        .filter(|j| !matches!(j.kind, JointKind::Free))
        .map(|j| j.name.clone())
        .collect();
    for n in names {
        let (ia, nu) = (rng.uniform(0.0, 0.05), rng.uniform(0.0, 0.5));
        m = m.with_joint_dynamics(&n, ia, nu).unwrap();
    }
    m
}

/// Frames the frame tasks are drawn from (distinct links along the chains).
fn frames(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::PandaFixed => &[
            "panda_link3",
            "panda_link4",
            "panda_link5",
            "panda_link6",
            "panda_link7",
            "panda_hand_tcp",
        ],
        Kind::MobileFixed | Kind::MobilePlanar => &[
            "torso",
            "head",
            "l_upper_arm",
            "l_forearm",
            "l_palm",
            "r_upper_arm",
            "r_forearm",
            "r_palm",
        ],
        Kind::HumanoidFree => &[
            "torso_2_link",
            "head_2_link",
            "arm_left_4_link",
            "left_hand_tool",
            "arm_right_4_link",
            "right_hand_tool",
        ],
    }
}

const FEET: [&str; 2] = ["left_sole", "right_sole"];
const FOOT: ContactModel = ContactModel::Surface {
    mu_t: 0.8,
    mu_r: 0.05,
    dx: 0.12,
    dy: 0.065,
};

/// A frame task of the case: which link, the point on it, which part.
#[derive(Clone, Debug)]
struct FrameTask {
    frame: &'static str,
    offset: Vector3<f64>,
    part: FramePart,
}

/// The task set: `levels[0]` is the top; each level holds frame tasks; the posture is below all.
struct Case {
    kind: Kind,
    model: Model,
    levels: Vec<Vec<FrameTask>>,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Size of the random targets (see [`random_frame_targets`]).
    scale: f64,
}

fn random_case(kind: Kind, n_levels: usize, rng: &mut Rng) -> Case {
    let model = model_with_dynamics(kind, rng);
    // Distinct frames, shuffled.
    let mut pool: Vec<&'static str> = frames(kind).to_vec();
    let mut pick = || {
        let k = (rng.next_u64() % pool.len() as u64) as usize;
        pool.swap_remove(k)
    };
    let mut names = Vec::new();
    for _ in 0..n_levels - 1 {
        names.push(pick());
    }
    let mut levels: Vec<Vec<FrameTask>> = Vec::new();
    let mut rng2 = Rng::new(rng.next_u64());
    let offset = |rng: &mut Rng| {
        Vector3::new(
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
        )
    };
    if matches!(kind, Kind::HumanoidFree) {
        // Top: both feet, in contact.
        levels.push(
            FEET.iter()
                .map(|f| FrameTask {
                    frame: f,
                    offset: Vector3::zeros(),
                    part: FramePart::Pose,
                })
                .collect(),
        );
    }
    for name in &names {
        if levels.len() == n_levels - 1 {
            break;
        }
        let part = match rng2.next_u64() % 3 {
            0 => FramePart::Pose,
            1 => FramePart::Orientation,
            _ => FramePart::Position,
        };
        levels.push(vec![FrameTask {
            frame: name,
            offset: offset(&mut rng2),
            part,
        }]);
    }
    let (q, v) = random_state(kind, &model, &mut rng2);
    let scale = if matches!(kind, Kind::HumanoidFree) {
        0.2
    } else {
        1.0
    };
    Case {
        kind,
        model,
        levels,
        q,
        v,
        scale,
    }
}

fn random_state(kind: Kind, model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let mut q = random_configuration(model, rng);
    let mut v = rng.vector(model.nv, -1.0, 1.0);
    if matches!(kind, Kind::HumanoidFree) {
        // Standing: soles on the ground, the joints near their zero posture, slow.
        let q0 = gid_rbd::neutral(model);
        let dq = rng.vector(model.nv, -0.1, 0.1);
        let mut dq6 = dq.clone();
        dq6[..6].fill(0.0);
        gid_rbd::integrate(model, &q0, &dq6, &mut q);
        q[2] = 1.0;
        v = rng.vector(model.nv, -0.2, 0.2);
    }
    (q, v)
}

/// Builds the controller of a case: level numbers from the top down `10·(n−1) … 10`, the posture
/// at level 0, optional force bounds on the top level's task 0.
fn build(
    case: &Case,
    top_bounds: Option<(Vec<f64>, Vec<f64>)>,
) -> (Controller, Vec<Vec<TaskId>>, TaskId) {
    let mut b = ControllerBuilder::new(case.model.clone());
    let n = case.levels.len();
    let mut ids = Vec::new();
    for (k, lvl) in case.levels.iter().enumerate() {
        let number = 10 * (n - k) as i32;
        let mut row = Vec::new();
        for (i, t) in lvl.iter().enumerate() {
            let space = Space::Frame {
                frame: t.frame.into(),
                offset: t.offset,
                part: t.part,
                axes: gid_control::Axes::World,
            };
            let mut task = Task::new(&format!("l{k}t{i}"), space)
                .level(number)
                .objective(Objective::impedance(1.0, 1.0));
            if k == 0 && i == 0 {
                if let Some((lo, up)) = &top_bounds {
                    task = task.bounds(lo.clone(), up.clone());
                }
            }
            row.push(b.add_task(task));
        }
        ids.push(row);
    }
    let posture = b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .level(0)
            .objective(Objective::impedance(1.0, 1.0)),
    );
    if matches!(case.kind, Kind::HumanoidFree) {
        for f in FEET {
            b.add_contact(Contact::new(f, f, FOOT));
        }
    }
    (b.build().unwrap(), ids, posture)
}

/// Every target a task can take, drawn at random.
#[derive(Clone, Debug)]
struct Targets {
    pose: Se3,
    vel: Vec<f64>,
    acc: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    force: Vec<f64>,
}

/// Random targets within `scale` of the task's current pose (1 for the fixed and wheeled bases;
/// less for the standing humanoid, whose feet's friction must carry what the targets ask).
fn random_frame_targets(
    ctrl: &mut Controller,
    id: TaskId,
    q: &[f64],
    rng: &mut Rng,
    force: bool,
    scale: f64,
) -> Targets {
    let dim = ctrl.task_dim(id).unwrap();
    let now = ctrl.task_pose(id, q).unwrap();
    let axis = Vector3::new(
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
    );
    let rot = UnitQuaternion::from_scaled_axis(axis * 0.3 * scale);
    let pose = Se3::new(
        rot.to_rotation_matrix().into_inner() * now.rot,
        now.trans
            + scale
                * Vector3::new(
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                ),
    );
    Targets {
        pose,
        vel: rng.vector(dim, -0.5 * scale, 0.5 * scale),
        acc: rng.vector(dim, -scale, scale),
        kp: rng.vector(dim, 5.0, 100.0),
        kd: rng.vector(dim, 1.0, 20.0),
        force: if force {
            rng.vector(dim, -2.0, 2.0)
        } else {
            vec![0.0; dim]
        },
    }
}

fn apply_frame_targets(ctrl: &mut Controller, id: TaskId, t: &Targets) {
    ctrl.set_pose_target(id, &t.pose).unwrap();
    ctrl.set_velocity_target(id, &t.vel).unwrap();
    ctrl.set_acceleration_target(id, &t.acc).unwrap();
    ctrl.set_gains(id, &t.kp, &t.kd).unwrap();
    ctrl.set_force(id, &t.force).unwrap();
}

/// The posture's joint target, velocity target, gains and force objective.
#[derive(Clone, Debug)]
struct Posture {
    q: Vec<f64>,
    vel: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    force: Vec<f64>,
}

/// New random targets, gains and force objective for the posture, applied.
fn randomize_posture(
    ctrl: &mut Controller,
    id: TaskId,
    model: &Model,
    q: &[f64],
    rng: &mut Rng,
    scale: f64,
) -> Posture {
    let dim = ctrl.task_dim(id).unwrap();
    // The posture's joints are the actuated ones: perturb q and read their entries back.
    let dq: Vec<f64> = rng.vector(model.nv, -0.4 * scale, 0.4 * scale);
    let mut qt = vec![0.0; model.nq];
    gid_rbd::integrate(model, q, &dq, &mut qt);
    let mut target = Vec::new();
    for j in model.joints.iter().skip(1) {
        if !matches!(j.kind, JointKind::Free) {
            target.extend_from_slice(&qt[j.q_index..j.q_index + j.nq()]);
        }
    }
    let p = Posture {
        q: target,
        vel: rng.vector(dim, -0.5 * scale, 0.5 * scale),
        kp: rng.vector(dim, 1.0, 50.0),
        kd: rng.vector(dim, 1.0, 15.0),
        force: rng.vector(dim, -1.0, 1.0),
    };
    apply_posture(ctrl, id, &p);
    p
}

fn apply_posture(ctrl: &mut Controller, id: TaskId, p: &Posture) {
    ctrl.set_joint_target(id, &p.q).unwrap();
    ctrl.set_velocity_target(id, &p.vel).unwrap();
    ctrl.set_gains(id, &p.kp, &p.kd).unwrap();
    ctrl.set_force(id, &p.force).unwrap();
}

/// `q̈` of the controller's model under the output's torques and (for the humanoid) its contact
/// wrenches.
fn qdd_of(case: &Case, out: &Output) -> DVector<f64> {
    let m = &case.model;
    let fext = (!out.contact_wrenches.is_empty()).then(|| {
        let mut f = vec![Force::zero(); m.nbodies()];
        for (c, name) in FEET.iter().enumerate() {
            let (body, pl) = frame(m, name);
            f[body] += pl.act_force(&out.contact_wrenches[c]);
        }
        f
    });
    forward_dynamics(m, &case.q, &case.v, out.tau.as_slice(), fext.as_deref())
}

/// A frame task's rows (the part's rows of `[angular; linear]`).
fn part_rows(part: FramePart) -> std::ops::Range<usize> {
    match part {
        FramePart::Position => 3..6,
        FramePart::Orientation => 0..3,
        FramePart::Pose => 0..6,
    }
}

fn placement(m: &Model, t: &FrameTask) -> (usize, Se3) {
    let (body, pl) = frame(m, t.frame);
    (body, pl.compose(&Se3::from_translation(t.offset)))
}

/// The level's achieved acceleration for `q̈`, rows stacked in task order.
fn level_acc(case: &Case, lvl: &[FrameTask], qdd: &DVector<f64>) -> DVector<f64> {
    let mut out = Vec::new();
    for t in lvl {
        let (body, pl) = placement(&case.model, t);
        let a = frame_acceleration(
            &case.model,
            &case.q,
            &case.v,
            qdd.as_slice(),
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
        );
        out.extend(part_rows(t.part).map(|r| a[r]));
    }
    DVector::from_vec(out)
}

/// The level's stacked Jacobian (world-aligned at each task point).
fn level_jacobian(case: &Case, lvl: &[FrameTask]) -> DMatrix<f64> {
    let m = &case.model;
    let mut data = Data::new(m);
    compute_joint_jacobians(m, &mut data, &case.q);
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for t in lvl {
        let (body, pl) = placement(m, t);
        let mut j = Matrix6xX::zeros(m.nv);
        body_point_jacobian(
            m,
            &data,
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        );
        for r in part_rows(t.part) {
            rows.push(j.row(r).iter().copied().collect());
        }
    }
    DMatrix::from_fn(rows.len(), m.nv, |i, k| rows[i][k])
}

/// The target acceleration of eq. 4 with feed-forward, `ā + K_p e + K_v (v̄ − ẋ)`, from this
/// test's own kinematics: `e` is the position error and `log(R̄ Rᵀ)` (world axes).
fn target_acc(case: &Case, t: &FrameTask, tg: &Targets) -> Vec<f64> {
    let m = &case.model;
    let mut data = Data::new(m);
    forward_kinematics_velocity(m, &mut data, &case.q, &case.v);
    let (body, pl) = placement(m, t);
    let x = data.o_m_i[body].compose(&pl);
    let vel = body_point_velocity(&data, body, &pl, ReferenceFrame::LocalWorldAligned).to_vector();
    let e_rot = Rotation3::from_matrix_unchecked(tg.pose.rot * x.rot.transpose()).scaled_axis();
    let e_pos = tg.pose.trans - x.trans;
    let e6 = Vector6::new(e_rot.x, e_rot.y, e_rot.z, e_pos.x, e_pos.y, e_pos.z);
    part_rows(t.part)
        .enumerate()
        .map(|(i, r)| tg.acc[i] + tg.kp[i] * e6[r] + tg.kd[i] * (tg.vel[i] - vel[r]))
        .collect()
}

/// The smallest eigenvalue of the unit-diagonal scaled `Λ⁻¹ = J H⁻¹ Jᵀ` (H with armature):
/// how independent the level's rows are (1: orthogonal, 0: dependent).
fn independence(case: &Case, j: &DMatrix<f64>) -> f64 {
    let m = &case.model;
    let mut data = Data::new(m);
    let h = crba(m, &mut data, &case.q).clone();
    let hinv_jt = h.cholesky().unwrap().solve(&j.transpose());
    let li = j * hinv_jt;
    let d = DVector::from_fn(li.nrows(), |i, _| 1.0 / li[(i, i)].sqrt());
    let s = DMatrix::from_diagonal(&d);
    let scaled = &s * li * &s;
    scaled.symmetric_eigenvalues().min()
}

/// `f` with `Jᵀ f = Δτ` in the least-squares sense, and the relative part of `Δτ` outside the
/// range of `Jᵀ`.
fn force_from_torques(j: &DMatrix<f64>, dtau: &DVector<f64>) -> (DVector<f64>, f64) {
    let jjt = j * j.transpose();
    let f = jjt.cholesky().unwrap().solve(&(j * dtau));
    let resid = (j.transpose() * &f - dtau).norm() / dtau.norm().max(1e-300);
    (f, resid)
}

fn rel(a: &DVector<f64>, b: &DVector<f64>, scale: f64) -> f64 {
    (a - b).amax() / scale.max(1.0)
}

/// Round-off budget of "does not move" and "equals its target": 1e-9 of the level's
/// acceleration scale (the bound). The achieved accelerations come from ABA of torques
/// ~1e2 N m through `H⁻¹` with light links (cond(H) up to ~1e5 with armature): the errors seen
/// are ~1e-12 to 1e-11 relative, so 1e-9 leaves two orders of margin.
const REL: f64 = 1e-9;

/// "Rows independent": the smallest eigenvalue of the unit-diagonal `Λ⁻¹` above 1e-4, far from
/// the controller's own dependent-row threshold (pivots ≤ 1e-8), so that no row of the level
/// is set aside and its condition number (≤ 1e4) keeps the round-off above within budget.
const INDEPENDENT: f64 = 1e-4;

/// A change of `q̈` this large (rad/s², m/s²) is far above the round-off (~1e-10) and proves
/// that the lower levels' new targets did act.
const VISIBLE: f64 = 1e-3;

fn status_ok(out: &Output) -> bool {
    out.report.status == Status::Ok
        && out.report.saturations.is_empty()
        && out.report.real_force.method != RealForceMethod::QpAdjusted
}

fn check_priority(kind: Kind, n_levels: usize, seed: u64) -> Result<(), TestCaseError> {
    let mut rng = Rng::new(seed);
    let case = random_case(kind, n_levels, &mut rng);
    let (mut ctrl, ids, posture) = build(&case, None);
    let j_top = level_jacobian(&case, &case.levels[0]);
    // The higher level is feasible: rows independent (no bound: build(.., None)).
    prop_assume!(independence(&case, &j_top) > INDEPENDENT);

    let mut targets: Vec<Vec<Targets>> = Vec::new();
    for (k, lvl) in ids.iter().enumerate() {
        let mut row = Vec::new();
        for &id in lvl {
            // Force objectives on the lower levels only: the top's own would add to its force.
            let t = random_frame_targets(&mut ctrl, id, &case.q, &mut rng, k > 0, case.scale);
            apply_frame_targets(&mut ctrl, id, &t);
            row.push(t);
        }
        targets.push(row);
    }
    randomize_posture(
        &mut ctrl,
        posture,
        &case.model,
        &case.q,
        &mut rng,
        case.scale,
    );
    let out_a = ctrl.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&out_a), "{:?}", out_a.report.status);
    prop_assert_eq!(out_a.report.levels.last().unwrap().dependent_rows, 0);
    let qdd_a = qdd_of(&case, &out_a);
    let top_a = level_acc(&case, &case.levels[0], &qdd_a);
    let want: Vec<f64> = case.levels[0]
        .iter()
        .zip(&targets[0])
        .flat_map(|(t, tg)| target_acc(&case, t, tg))
        .collect();
    let want = DVector::from_vec(want);
    let scale = want.amax().max(top_a.amax());
    prop_assert!(
        rel(&top_a, &want, scale) < REL,
        "{kind:?}: top level misses its target by {:e} (scale {scale})",
        rel(&top_a, &want, scale)
    );

    // Change every lower level: targets, gains, force objectives.
    for (k, lvl) in ids.iter().enumerate().skip(1) {
        for (i, &id) in lvl.iter().enumerate() {
            let t = random_frame_targets(&mut ctrl, id, &case.q, &mut rng, true, case.scale);
            apply_frame_targets(&mut ctrl, id, &t);
            targets[k][i] = t;
        }
    }
    randomize_posture(
        &mut ctrl,
        posture,
        &case.model,
        &case.q,
        &mut rng,
        case.scale,
    );
    let out_b = ctrl.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&out_b));
    let qdd_b = qdd_of(&case, &out_b);
    // The change is visible below (so "does not move" means something) ...
    prop_assert!(
        (&qdd_a - &qdd_b).amax() > VISIBLE,
        "the lower levels' change did not change q̈"
    );
    // ... and invisible at the top.
    let top_b = level_acc(&case, &case.levels[0], &qdd_b);
    prop_assert!(
        rel(&top_a, &top_b, scale) < REL,
        "{kind:?}: the top level moved by {:e} (scale {scale}) when lower targets changed",
        rel(&top_a, &top_b, scale)
    );

    // Switch the top off: it added only J_topᵀ f_top (fixed-base and planar: eq. 7, τ = τ_v).
    for &id in &ids[0] {
        ctrl.set_enabled(id, false).unwrap();
    }
    let out_c = ctrl.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&out_c));
    let dtau = &out_b.virtual_tau - &out_c.virtual_tau;
    let (_, outside) = force_from_torques(&j_top, &dtau);
    // 1e-9: the same round-off budget, now on torques of the same scale.
    prop_assert!(
        outside < REL,
        "the top level added torque outside Jᵀ: {outside:e}"
    );

    // The next level is now the top: it is met and does not move with the posture.
    let lvl1 = &case.levels[1];
    let j1 = level_jacobian(&case, lvl1);
    if independence(&case, &j1) > INDEPENDENT {
        // Without its force objective (added after its LCP, paper III-A) it is met exactly.
        for (i, &id) in ids[1].iter().enumerate() {
            let zero = vec![0.0; targets[1][i].force.len()];
            ctrl.set_force(id, &zero).unwrap();
        }
        let out_c = ctrl.compute(&case.q, &case.v).unwrap().clone();
        prop_assume!(status_ok(&out_c));
        let qdd_c = qdd_of(&case, &out_c);
        let acc_c = level_acc(&case, lvl1, &qdd_c);
        let want1 = DVector::from_vec(
            lvl1.iter()
                .zip(&targets[1])
                .flat_map(|(t, tg)| target_acc(&case, t, tg))
                .collect(),
        );
        let s1 = acc_c.amax().max(want1.amax());
        prop_assert!(
            rel(&acc_c, &want1, s1) < REL,
            "{kind:?}: with the top off, the second level misses its target by {:e}",
            rel(&acc_c, &want1, s1)
        );
        randomize_posture(
            &mut ctrl,
            posture,
            &case.model,
            &case.q,
            &mut rng,
            case.scale,
        );
        let out_d = ctrl.compute(&case.q, &case.v).unwrap().clone();
        prop_assume!(status_ok(&out_d));
        let qdd_d = qdd_of(&case, &out_d);
        prop_assert!((&qdd_c - &qdd_d).amax() > VISIBLE);
        let acc_d = level_acc(&case, lvl1, &qdd_d);
        prop_assert!(
            rel(&acc_c, &acc_d, s1) < REL,
            "{kind:?}: the second level moved by {:e} with the top off",
            rel(&acc_c, &acc_d, s1)
        );
    }
    Ok(())
}

proptest! {
    // Seeded: the same 128 cases every run, so a failure reproduces (both properties: 0.6 s).
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: RngSeed::Fixed(18),
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_higher_level_does_not_move_when_lower_targets_change(
        kind in 0usize..4, n_levels in 3usize..=4, seed in any::<u64>()
    ) {
        check_priority(KINDS[kind], n_levels, seed)?;
    }
}

/// Eq. 2-3 with bounds that bind: the top level's task 0 gets bounds below the force it needs
/// unbounded on a random subset of its rows (at least one). The force it then applies,
/// recovered from the torques (`J_topᵀ f = τ_v − τ_v(top off)`), and its residual
/// `w = ẍ − ẍ_target` (forward dynamics) satisfy the complementarity of eq. 2 row by row, and
/// the level's report says which rows bind.
fn check_bounds(kind: Kind, seed: u64) -> Result<(), TestCaseError> {
    let mut rng = Rng::new(seed);
    let case = random_case(kind, 3, &mut rng);
    let j_top = level_jacobian(&case, &case.levels[0]);
    prop_assume!(independence(&case, &j_top) > INDEPENDENT);

    // The unbounded force first.
    let (mut free, ids, posture) = build(&case, None);
    let mut targets: Vec<Vec<Targets>> = Vec::new();
    for (k, lvl) in ids.iter().enumerate() {
        targets.push(
            lvl.iter()
                .map(|&id| {
                    let t =
                        random_frame_targets(&mut free, id, &case.q, &mut rng, k > 0, case.scale);
                    apply_frame_targets(&mut free, id, &t);
                    t
                })
                .collect(),
        );
    }
    let pt = randomize_posture(
        &mut free,
        posture,
        &case.model,
        &case.q,
        &mut rng,
        case.scale,
    );
    let on = free.compute(&case.q, &case.v).unwrap().clone();
    for &id in &ids[0] {
        free.set_enabled(id, false).unwrap();
    }
    let off = free.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&on) && status_ok(&off));
    let (f_free, _) = force_from_torques(&j_top, &(&on.virtual_tau - &off.virtual_tau));

    // Bounds on task 0's rows (its rows come first in the level).
    let dim0 = case.levels[0][0].part.dim();
    let forced = (rng.next_u64() % dim0 as u64) as usize;
    let mut lo = vec![f64::NEG_INFINITY; dim0];
    let mut up = vec![f64::INFINITY; dim0];
    for r in 0..dim0 {
        if r == forced || rng.next_f64() < 0.4 {
            let f = f_free[r].abs() * rng.uniform(0.2, 0.9);
            // Symmetric or one-sided, both must hold L ≤ 0 ≤ U.
            if rng.next_f64() < 0.5 {
                lo[r] = -f;
                up[r] = f;
            } else if f_free[r] > 0.0 {
                up[r] = f;
            } else {
                lo[r] = -f;
            }
        }
    }
    let (mut ctrl, ids, posture) = build(&case, Some((lo.clone(), up.clone())));
    for (k, lvl) in ids.iter().enumerate() {
        for (i, &id) in lvl.iter().enumerate() {
            apply_frame_targets(&mut ctrl, id, &targets[k][i]);
        }
    }
    apply_posture(&mut ctrl, posture, &pt);
    let out = ctrl.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&out), "{:?}", out.report.status);
    for &id in &ids[0] {
        ctrl.set_enabled(id, false).unwrap();
    }
    let off = ctrl.compute(&case.q, &case.v).unwrap().clone();
    prop_assume!(status_ok(&off));
    let (f, outside) = force_from_torques(&j_top, &(&out.virtual_tau - &off.virtual_tau));
    prop_assert!(outside < REL, "torque outside J_topᵀ: {outside:e}");

    let qdd = qdd_of(&case, &out);
    let acc = level_acc(&case, &case.levels[0], &qdd);
    let want = DVector::from_vec(
        case.levels[0]
            .iter()
            .zip(&targets[0])
            .flat_map(|(t, tg)| target_acc(&case, t, tg))
            .collect(),
    );
    let w = &acc - &want;
    let rep = &out.report.levels.last().unwrap();
    prop_assert_eq!(rep.rows, want.len());
    // Tolerances: the same 1e-9 relative round-off budget as above, on the level's force and
    // acceleration scales.
    let tol_w = REL * want.amax().max(acc.amax()).max(1.0);
    let tol_f = REL * f.amax().max(f_free.amax()).max(1.0);
    let mut bound = 0;
    for r in 0..want.len() {
        let (l, u) = if r < dim0 {
            (lo[r], up[r])
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        match rep.active[r] {
            ActiveBound::Upper => {
                bound += 1;
                prop_assert!((f[r] - u).abs() <= tol_f, "row {r}: f {} at U {u}", f[r]);
                prop_assert!(w[r] <= tol_w, "row {r} at U needs w ≤ 0: {}", w[r]);
            }
            ActiveBound::Lower => {
                bound += 1;
                prop_assert!((f[r] - l).abs() <= tol_f, "row {r}: f {} at L {l}", f[r]);
                prop_assert!(w[r] >= -tol_w, "row {r} at L needs w ≥ 0: {}", w[r]);
            }
            ActiveBound::Free => {
                prop_assert!(
                    f[r] >= l - tol_f && f[r] <= u + tol_f,
                    "row {r}: f {} outside [{l}, {u}]",
                    f[r]
                );
                prop_assert!(w[r].abs() <= tol_w, "free row {r} must be met: w {}", w[r]);
            }
            ActiveBound::Fixed => prop_assert!(false, "row {r} reported dependent"),
        }
    }
    // f_free violates a bound, so the unique LCP solution has a bound row.
    prop_assert!(bound >= 1, "no row reported bound");
    prop_assert_eq!(rep.bound_rows, bound);
    prop_assert!(
        (rep.max_residual - w.amax()).abs() <= tol_w,
        "max_residual {} vs |w|max {}",
        rep.max_residual,
        w.amax()
    );
    Ok(())
}

proptest! {
    // Seeded, as above.
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: RngSeed::Fixed(18),
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_binding_bound_holds_complementarity_and_is_reported(
        kind in 0usize..4, seed in any::<u64>()
    ) {
        check_bounds(KINDS[kind], seed)?;
    }
}
