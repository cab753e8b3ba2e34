//! Gains in physical units. The spring objective: a spring-damper on a task's rows, applied as
//! a known force `K e + D (v̄ − ẋ)` (N/m, N·s/m), checked against gid-rbd's Jacobian and
//! kinematics directly, and through forward dynamics for the levels above it. The stiffness
//! objective: eq. 4 scaled by the row's mobility, checked through forward dynamics with an
//! external force: it balances `K e + f = 0` in every pose.

mod common;

use common::*;
use gid_control::spec::ControllerSpec;
use gid_control::{Compensation, Controller, ControllerBuilder, Objective, Settings, Space, Task};
use gid_rbd::{
    compute_joint_jacobians, frame_jacobian, gravity, random_configuration, Data, ReferenceFrame,
    Rng,
};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

fn gravity_only() -> Settings {
    Settings {
        compensation: Compensation::Gravity,
        ..Settings::default()
    }
}

/// Where the Panda's hand is at `q` (world).
fn hand_position(model: &gid_rbd::Model, q: &[f64]) -> Vector3<f64> {
    let mut data = Data::new(model);
    gid_rbd::forward_kinematics(model, &mut data, q);
    let f = &model.frames[model.frame_id("panda_hand").unwrap()];
    data.o_m_i[f.body].compose(&f.placement).trans
}

/// `H(q)⁻¹` from gid-rbd's CRBA (its lower triangle mirrored), dense.
fn mass_matrix_inverse(model: &gid_rbd::Model, q: &[f64]) -> DMatrix<f64> {
    let mut data = Data::new(model);
    let h = gid_rbd::crba(model, &mut data, q).clone();
    DMatrix::from_fn(model.nv, model.nv, |r, c| h[(r.max(c), r.min(c))])
        .try_inverse()
        .unwrap()
}

/// The Panda hand's 6D acceleration `[ω̇; p̈]` (world axes) through ABA under the controller's
/// torques at `q`, `v` and the external forces `fext`; the torques must be unsaturated.
fn hand_acceleration(
    model: &gid_rbd::Model,
    ctrl: &mut Controller,
    q: &[f64],
    v: &[f64],
    fext: Option<&[gid_rbd::Force]>,
) -> nalgebra::Vector6<f64> {
    let out = ctrl.compute(q, v).unwrap();
    assert!(
        out.report.saturations.is_empty(),
        "{:?}",
        out.report.saturations
    );
    let qdd = forward_dynamics(model, q, v, out.tau.as_slice(), fext);
    let (body, pl) = frame(model, "panda_hand");
    frame_acceleration(
        model,
        q,
        v,
        qdd.as_slice(),
        body,
        &pl,
        ReferenceFrame::LocalWorldAligned,
    )
}

/// Alone in the controller, a spring on the hand's position gives `τ = g + J_pᵀ (K e + D (v̄ −
/// J_p q̇))`, with `e` the world position error: the same N/m in every pose (no `Λ(q)` in it).
#[test]
fn a_spring_is_its_force_through_the_jacobian() {
    let model = panda();
    let stiffness = [150.0, 300.0, 450.0];
    let damping = [5.0, 10.0, 15.0];
    let mut rng = Rng::new(3);
    for trial in 0..10 {
        let mut b = ControllerBuilder::new(model.clone());
        let id = b.add_task(Task::new("hand", Space::position("panda_hand")).objective(
            Objective::Spring {
                stiffness: stiffness.to_vec().into(),
                damping: damping.to_vec().into(),
            },
        ));
        b.settings(gravity_only());
        let mut ctrl = b.build().unwrap();
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        // Errors of up to 5 cm: forces of up to ~25 N, inside the Panda's torque limits.
        let target =
            hand_position(&model, &q) + Vector3::from_column_slice(&rng.vector(3, -0.05, 0.05));
        let target_vel = rng.vector(3, -0.3, 0.3);
        let push = rng.vector(3, -2.0, 2.0);
        ctrl.set_position_target(id, &target).unwrap();
        ctrl.set_velocity_target(id, &target_vel).unwrap();
        ctrl.set_force(id, &push).unwrap();
        let out = ctrl.compute(&q, &v).unwrap();
        assert!(
            out.report.saturations.is_empty(),
            "{:?}",
            out.report.saturations
        );
        let tau = out.tau.clone();

        let mut data = Data::new(&model);
        compute_joint_jacobians(&model, &mut data, &q);
        let fid = model.frame_id("panda_hand").unwrap();
        let f = &model.frames[fid];
        let p = data.o_m_i[f.body].compose(&f.placement).trans;
        let mut j = Matrix6xX::zeros(model.nv);
        frame_jacobian(
            &model,
            &data,
            fid,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        );
        let jp = j.fixed_rows::<3>(3).into_owned();
        let xd = &jp * DVector::from_column_slice(&v);
        let mut force = DVector::zeros(3);
        for i in 0..3 {
            force[i] =
                push[i] + stiffness[i] * (target[i] - p[i]) + damping[i] * (target_vel[i] - xd[i]);
        }
        let expected = gravity(&model, &mut data, &q).clone() + jp.transpose() * force;
        let err = (&tau - &expected).amax();
        // Two evaluations of the same products (the controller's Jacobian and recursion against
        // gid-rbd's): round-off on torques of O(10 N m), 1e-10 leaves margin.
        assert!(err < 1e-10, "trial {trial}: |τ − expected| = {err:e}");
    }
}

/// A spring at a lower level is a known force to the levels above (the paper's rule for every
/// lower level): the higher level's acceleration target is met exactly, through ABA, whatever
/// the spring's stiffness, and changing the stiffness changes the torques.
#[test]
fn levels_above_a_spring_meet_their_targets_whatever_the_spring_does() {
    let model = panda();
    let mut rng = Rng::new(21);
    for trial in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let target =
            hand_position(&model, &q) + Vector3::from_column_slice(&rng.vector(3, -0.05, 0.05));
        let acc = rng.vector(3, -1.0, 1.0);
        let mut torques = Vec::new();
        for k in [0.0, 50.0, 500.0] {
            let mut b = ControllerBuilder::new(model.clone());
            let spring = b.add_task(
                Task::new("hand", Space::position("panda_hand"))
                    .level(0)
                    .objective(Objective::Spring {
                        stiffness: k.into(),
                        damping: 10.0.into(),
                    }),
            );
            let wrist = b.add_task(
                Task::new("wrist", Space::orientation("panda_hand"))
                    .level(1)
                    .objective(Objective::Acceleration),
            );
            b.settings(gravity_only());
            let mut ctrl = b.build().unwrap();
            ctrl.set_position_target(spring, &target).unwrap();
            ctrl.set_acceleration_target(wrist, &acc).unwrap();
            let out = ctrl.compute(&q, &v).unwrap();
            assert!(
                out.report.saturations.is_empty(),
                "{:?}",
                out.report.saturations
            );
            let tau = out.tau.clone();
            let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
            let (body, pl) = frame(&model, "panda_hand");
            let xdd = frame_acceleration(
                &model,
                &q,
                &v,
                qdd.as_slice(),
                body,
                &pl,
                ReferenceFrame::LocalWorldAligned,
            );
            let err = (0..3).map(|i| (xdd[i] - acc[i]).abs()).fold(0.0, f64::max);
            // Through ABA, as in levels.rs: round-off on O(1..10) accelerations.
            assert!(err < 1e-9, "trial {trial}, K {k}: |ω̇ − target| = {err:e}");
            torques.push(tau);
        }
        let change = (&torques[2] - &torques[1]).amax();
        // The spring's force changes by 450 N/m times an error of O(1..5 cm): O(1 N m) on the
        // joints, far above round-off, unless the spring were ignored.
        assert!(change > 1e-3, "trial {trial}: the spring changed nothing");
    }
}

/// A spring's rows take no force from the level's LCP: a spring at the same level as an
/// acceleration objective on the same point is added after the LCP, so at zero error and zero
/// velocity it changes nothing.
#[test]
fn a_spring_at_rest_on_its_target_adds_nothing() {
    let model = panda();
    let mut rng = Rng::new(5);
    let q = random_configuration(&model, &mut rng);
    let v = vec![0.0; model.nv];
    let mut ctrl = Controller::new(
        model.clone(),
        vec![
            Task::new("hand", Space::pose("panda_hand")).objective(Objective::Spring {
                stiffness: 1000.0.into(),
                damping: 50.0.into(),
            }),
        ],
    )
    .unwrap();
    let id = ctrl.task("hand").unwrap();
    let pose = ctrl.task_pose(id, &q).unwrap();
    ctrl.set_pose_target(id, &pose).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    let mut data = Data::new(&model);
    let g = gravity(&model, &mut data, &q).clone();
    // The pose error is the round-off of re-orthonormalizing the target: ~1e-16 rad times
    // 1000 N m/rad.
    assert!((&tau - &g).amax() < 1e-10, "τ − g = {}", (&tau - &g).amax());
}

/// A `Stiffness` row under an external force `f` at rest is in balance exactly where
/// `K e + f = 0`, whatever the pose: through ABA with the force applied, the row's acceleration
/// vanishes there. An `Impedance` with the gain that matches at one pose does not balance at
/// the others (its stiffness is `k / m(q)`).
#[test]
fn a_stiffness_row_holds_a_force_with_its_newtons_per_metre_in_every_pose() {
    let model = panda();
    let (body, pl) = frame(&model, "panda_hand");
    let stiffness = 400.0;
    let f = Vector3::new(10.0, 0.0, 0.0);
    let mut rng = Rng::new(9);
    let mut impedance_misses = 0.0f64;
    let mut k_impedance = None;
    for trial in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let v = vec![0.0; model.nv];
        let p = hand_position(&model, &q);
        // Where the balance is: e = −f / K along x.
        let target = p - f / stiffness;
        let mut data = Data::new(&model);
        gid_rbd::forward_kinematics(&model, &mut data, &q);
        let rot = data.o_m_i[body].rot;
        let mut fext = vec![gid_rbd::Force::zero(); model.nbodies()];
        let f_body = rot.transpose() * f;
        fext[body] = gid_rbd::Force::new(pl.trans.cross(&f_body), f_body);
        // The row's mobility at this pose, from gid-rbd alone: m = J_x H⁻¹ J_xᵀ.
        let j = point_jacobian(&model, &q, body, &pl, ReferenceFrame::LocalWorldAligned);
        let hinv = mass_matrix_inverse(&model, &q);
        let jx = j.row(3).into_owned();
        let m = (&jx * hinv * jx.transpose())[(0, 0)];
        // The impedance that matches at the first pose: k = K m(q₀).
        let k = *k_impedance.get_or_insert(stiffness * m);
        for (name, objective) in [
            (
                "stiffness",
                Objective::Stiffness {
                    stiffness: stiffness.into(),
                    damping: 20.0.into(),
                },
            ),
            ("impedance", Objective::impedance(k, 20.0)),
        ] {
            let mut b = ControllerBuilder::new(model.clone());
            let id = b.add_task(
                Task::new("hand", Space::position("panda_hand"))
                    .select(&[0])
                    .objective(objective),
            );
            b.settings(gravity_only());
            let mut ctrl = b.build().unwrap();
            ctrl.set_position_target(id, &target).unwrap();
            let xdd = hand_acceleration(&model, &mut ctrl, &q, &v, Some(&fext));
            if name == "stiffness" {
                // Through ABA with the force: round-off on accelerations of O(10 m/s²).
                assert!(
                    xdd[3].abs() < 1e-9,
                    "trial {trial}: ẍ = {:e} at the balance",
                    xdd[3]
                );
            } else {
                impedance_misses = impedance_misses.max(xdd[3].abs());
            }
        }
    }
    // The impedance's balance is off by (k / m(q) − K) e at the other poses: with mobilities
    // that differ by tens of percent between random poses, O(0.1..1 m/s²).
    assert!(
        impedance_misses > 1e-2,
        "the impedance balanced everywhere: {impedance_misses:e}"
    );
}

/// A stiffness block: the hand's position (300, 400, 500 N/m) and orientation (20, 30, 40
/// N m/rad) as two `Stiffness` tasks in one block hold a wrench on the hand (a force and a
/// moment at once) exactly where `K e + w = 0` on all six rows, in every pose: through ABA with
/// the wrench applied, the hand's 6D acceleration vanishes there. Scaled row by row, the same
/// rows are not in balance there: a force on a point also accelerates it along its other rows
/// (the off-diagonal mobilities of the arm), which the rows then hold as a load of their own.
#[test]
fn a_stiffness_block_holds_a_wrench_on_its_rows_with_its_springs_in_every_pose() {
    let model = panda();
    let (body, pl) = frame(&model, "panda_hand");
    let k_pos = Vector3::new(300.0, 400.0, 500.0);
    let k_rot = Vector3::new(20.0, 30.0, 40.0);
    let mut rng = Rng::new(21);
    let mut per_row_misses = 0.0f64;
    for trial in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let v = vec![0.0; model.nv];
        let f = Vector3::from_column_slice(&rng.vector(3, -10.0, 10.0));
        let n = Vector3::from_column_slice(&rng.vector(3, -0.5, 0.5));
        let mut data = Data::new(&model);
        gid_rbd::forward_kinematics(&model, &mut data, &q);
        let hand = data.o_m_i[body].compose(&pl);
        // The balance: e = −w / K, with e = p̄ − p and e_rot = log(R̄ Rᵀ) (world axes).
        let target_pos = hand.trans - f.component_div(&k_pos);
        let turn = nalgebra::Rotation3::new(-n.component_div(&k_rot));
        let target = gid_rbd::Se3 {
            rot: turn.matrix() * hand.rot,
            trans: target_pos,
        };
        // The wrench on the body: force and moment about the body's origin, body axes.
        let rot = data.o_m_i[body].rot;
        let (f_b, n_b) = (rot.transpose() * f, rot.transpose() * n);
        let mut fext = vec![gid_rbd::Force::zero(); model.nbodies()];
        fext[body] = gid_rbd::Force::new(n_b + pl.trans.cross(&f_b), f_b);
        for block in [true, false] {
            let stiffness = |k: &Vector3<f64>| Objective::Stiffness {
                stiffness: k.as_slice().to_vec().into(),
                damping: 1.0.into(),
            };
            let mut position =
                Task::new("position", Space::position("panda_hand")).objective(stiffness(&k_pos));
            let mut orientation = Task::new("orientation", Space::orientation("panda_hand"))
                .objective(stiffness(&k_rot));
            if block {
                position = position.stiffness_block("hand");
                orientation = orientation.stiffness_block("hand");
            }
            let mut b = ControllerBuilder::new(model.clone());
            let ids = [b.add_task(position), b.add_task(orientation)];
            b.settings(gravity_only());
            let mut ctrl = b.build().unwrap();
            for id in ids {
                ctrl.set_pose_target(id, &target).unwrap();
            }
            let xdd = hand_acceleration(&model, &mut ctrl, &q, &v, Some(&fext));
            if block {
                // Round-off through ABA on accelerations of O(10..100): the light hand's
                // angular mobility is hundreds per kg m².
                assert!(
                    xdd.amax() < 1e-8,
                    "trial {trial}: [ω̇; p̈] = {:e} at the balance",
                    xdd.amax()
                );
            } else {
                per_row_misses = per_row_misses.max(xdd.amax());
            }
        }
    }
    assert!(
        per_row_misses > 1e-2,
        "the rows balanced one by one too: {per_row_misses:e}"
    );
}

/// A twist of the two-wheeled robot's base (a torque about the vertical) is a force on the
/// base's yaw row: with the yaw row and both hands' positions in one stiffness block, the
/// robot is in balance (no joint accelerates, through ABA with the torque applied) where the
/// yaw row's spring alone holds the torque and the hands sit on their targets. Scaled row by
/// row, the hands' rows take a share of it and the body accelerates there.
#[test]
fn a_twist_on_the_base_is_held_by_the_base_yaw_row_of_the_block_alone() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let robot = common::mobile21::Robot::load_default(root).unwrap();
    let model = &robot.model;
    let q = robot.reaching_posture();
    let v = vec![0.0; model.nv];
    let (k_yaw, torque) = (30.0, 6.0);
    let mut per_row_miss = 0.0f64;
    for block in [true, false] {
        let stiffness = |k: f64| Objective::Stiffness {
            stiffness: k.into(),
            damping: 1.0.into(),
        };
        let mut tasks = vec![
            Task::new("base_yaw", Space::orientation("base_link"))
                .select(&[2])
                .objective(stiffness(k_yaw)),
            Task::new("l_hand", Space::position("l_palm")).objective(stiffness(300.0)),
            Task::new("r_hand", Space::position("r_palm")).objective(stiffness(300.0)),
        ];
        if block {
            tasks = tasks
                .into_iter()
                .map(|t| t.stiffness_block("touched"))
                .collect();
        }
        let mut b = robot.builder();
        let ids: Vec<_> = tasks.into_iter().map(|t| b.add_task(t)).collect();
        b.settings(gravity_only());
        let mut ctrl = b.build().unwrap();
        for &id in &ids {
            let mut pose = ctrl.task_pose(id, &q).unwrap();
            if id == ids[0] {
                // The balance of the yaw row: K e = −τ, e = log(R̄ Rᵀ)_z.
                pose.rot =
                    *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -torque / k_yaw)
                        .matrix()
                        * pose.rot;
            }
            ctrl.set_pose_target(id, &pose).unwrap();
        }
        let out = ctrl.compute(&q, &v).unwrap();
        assert!(
            out.report.saturations.is_empty(),
            "{:?}",
            out.report.saturations
        );
        let (body, _) = frame(model, "base_link");
        let mut fext = vec![gid_rbd::Force::zero(); model.nbodies()];
        // The base is upright at the reaching posture: its z axis is the world's.
        fext[body] = gid_rbd::Force::new(Vector3::new(0.0, 0.0, torque), Vector3::zeros());
        let qdd = forward_dynamics(model, &q, &v, out.tau.as_slice(), Some(&fext));
        if block {
            assert!(qdd.amax() < 1e-9, "q̈ = {:e} at the balance", qdd.amax());
        } else {
            per_row_miss = qdd.amax();
        }
    }
    assert!(
        per_row_miss > 1e-2,
        "row by row the twist balanced too: {per_row_miss:e}"
    );
}

/// `stiffness_block` names a block of one level's `stiffness` tasks: on another objective, or
/// on tasks at two levels, the file is refused, naming the task.
#[test]
fn stiffness_blocks_are_refused_off_stiffness_objectives_and_across_levels() {
    let file = robot_path("controller.toml");
    let spec = |second: &str| {
        format!(
            r#"
urdf = "panda.urdf"
base = "fixed"
[[task]]
name = "hand"
level = 1
space = "position"
frame = "panda_hand"
objective = "stiffness"
stiffness = 300.0
damping = 10.0
stiffness_block = "arm"
[[task]]
name = "wrist"
space = "orientation"
frame = "panda_hand"
stiffness = 20.0
damping = 1.0
stiffness_block = "arm"
{second}
"#
        )
    };
    let build = |text: &str| {
        ControllerSpec::from_toml_str(text, &file)
            .unwrap()
            .build_with_own_model()
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    build(&spec("level = 1\nobjective = \"stiffness\"")).unwrap();
    let err = build(&spec("level = 1\nobjective = \"impedance\"")).unwrap_err();
    assert!(
        err.contains("wrist") && err.contains("stiffness_block 'arm' is for a `stiffness`"),
        "{err}"
    );
    let err = build(&spec("level = 2\nobjective = \"stiffness\"")).unwrap_err();
    assert!(
        err.contains("level 2")
            && err.contains("level 1")
            && err.contains("hand")
            && err.contains("task 'wrist'")
            && err.contains("one level"),
        "{err}"
    );
    let err = build(&spec(
        "level = 1\nobjective = \"stiffness\"\nmax_force = 1.0",
    ))
    .unwrap_err();
    assert!(
        err.contains("wrist") && err.contains("force bounds"),
        "{err}"
    );
    let err = build(&spec("level = 1\nobjective = \"stiffness\"").replace(
        "damping = 1.0\nstiffness_block = \"arm\"",
        "damping = 1.0\nstiffness_block = \"\"",
    ))
    .unwrap_err();
    assert!(err.contains("wrist") && err.contains("empty name"), "{err}");
}

/// In closed loop a stiffness block's rows accelerate as `M (K e + D (v̄ − ẋ))`, `M = J H⁻¹ Jᵀ`
/// over the block: through ABA, at random states in motion (the damping acts), on the Panda's
/// hand (position and orientation, two tasks in one block), with `M`, `e` and `ẋ` computed
/// from gid-rbd alone.
#[test]
fn a_stiffness_block_s_rows_accelerate_through_the_block_s_mobility() {
    let model = panda();
    let (body, pl) = frame(&model, "panda_hand");
    let (k_pos, d_pos) = ([300.0, 400.0, 500.0], [30.0, 20.0, 40.0]);
    let (k_rot, d_rot) = ([20.0, 30.0, 40.0], [1.0, 2.0, 0.5]);
    let mut rng = Rng::new(33);
    for trial in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let stiffness = |k: &[f64; 3], d: &[f64; 3]| Objective::Stiffness {
            stiffness: k.to_vec().into(),
            damping: d.to_vec().into(),
        };
        let mut b = ControllerBuilder::new(model.clone());
        let ids = [
            b.add_task(
                Task::new("position", Space::position("panda_hand"))
                    .objective(stiffness(&k_pos, &d_pos))
                    .stiffness_block("hand"),
            ),
            b.add_task(
                Task::new("orientation", Space::orientation("panda_hand"))
                    .objective(stiffness(&k_rot, &d_rot))
                    .stiffness_block("hand"),
            ),
        ];
        b.settings(gravity_only());
        let mut ctrl = b.build().unwrap();
        let mut data = Data::new(&model);
        gid_rbd::forward_kinematics(&model, &mut data, &q);
        let hand = data.o_m_i[body].compose(&pl);
        let target = gid_rbd::Se3 {
            rot: nalgebra::Rotation3::new(Vector3::from_column_slice(&rng.vector(3, -0.2, 0.2)))
                .matrix()
                * hand.rot,
            trans: hand.trans + Vector3::from_column_slice(&rng.vector(3, -0.03, 0.03)),
        };
        for id in ids {
            ctrl.set_pose_target(id, &target).unwrap();
        }
        let xdd = hand_acceleration(&model, &mut ctrl, &q, &v, None);
        // The block's rows in the controller's order: position [x y z], then orientation.
        let j6 = point_jacobian(&model, &q, body, &pl, ReferenceFrame::LocalWorldAligned);
        let order = [3, 4, 5, 0, 1, 2];
        let j = DMatrix::from_fn(6, model.nv, |r, c| j6[(order[r], c)]);
        let m = &j * mass_matrix_inverse(&model, &q) * j.transpose();
        let xd = &j * DVector::from_column_slice(&v);
        let e_pos = target.trans - hand.trans;
        let e_rot = gid_control::log3(&(target.rot * hand.rot.transpose()));
        let spring = DVector::from_fn(6, |r, _| {
            if r < 3 {
                k_pos[r] * e_pos[r] - d_pos[r] * xd[r]
            } else {
                k_rot[r - 3] * e_rot[r - 3] - d_rot[r - 3] * xd[r]
            }
        });
        let want = &m * spring;
        let got = DVector::from_fn(6, |r, _| xdd[order[r]]);
        assert!(
            (&got - &want).amax() < 1e-8 * want.amax().max(1.0),
            "trial {trial}: ẍ = {got:?}, M (K e − D ẋ) = {want:?}"
        );
    }
}

/// A disabled task of a stiffness block acts on nothing, not even through the block's other
/// rows: the torques equal those of the controller without it.
#[test]
fn a_disabled_task_of_a_stiffness_block_passes_nothing_to_the_others() {
    let model = panda();
    let mut rng = Rng::new(41);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.5, 0.5);
    let stiffness = |k: f64| Objective::Stiffness {
        stiffness: k.into(),
        damping: (0.1 * k).into(),
    };
    let tau = |with_orientation: bool| {
        let mut b = ControllerBuilder::new(model.clone());
        let pos = b.add_task(
            Task::new("position", Space::position("panda_hand"))
                .objective(stiffness(300.0))
                .stiffness_block("hand"),
        );
        let ori = with_orientation.then(|| {
            b.add_task(
                Task::new("orientation", Space::orientation("panda_hand"))
                    .objective(stiffness(20.0))
                    .stiffness_block("hand"),
            )
        });
        b.settings(gravity_only());
        let mut ctrl = b.build().unwrap();
        let mut pose = ctrl.task_pose(pos, &q).unwrap();
        pose.trans += Vector3::new(0.02, -0.01, 0.03);
        ctrl.set_pose_target(pos, &pose).unwrap();
        if let Some(ori) = ori {
            // 0.2 rad off: its spring would pull hard on the position rows through the block.
            pose.rot =
                *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.2).matrix() * pose.rot;
            ctrl.set_pose_target(ori, &pose).unwrap();
            ctrl.set_enabled(ori, false).unwrap();
        }
        ctrl.compute(&q, &v).unwrap().tau.clone()
    };
    let (alone, disabled) = (tau(false), tau(true));
    assert!(
        (&alone - &disabled).amax() < 1e-9 * alone.amax().max(1.0),
        "τ alone {alone:?}, with the disabled task {disabled:?}"
    );
}

#[test]
fn spec_files_take_spring_objectives_and_refuse_incomplete_ones() {
    let ok = r#"
urdf = "panda.urdf"
base = "fixed"
[[task]]
name = "hand"
space = "position"
frame = "panda_hand"
objective = "spring"
stiffness = 300.0
damping = [10.0, 10.0, 20.0]
"#;
    let file = robot_path("controller.toml");
    let ctrl = ControllerSpec::from_toml_str(ok, &file)
        .unwrap()
        .build_with_own_model()
        .unwrap();
    assert!(ctrl.task("hand").is_some());

    let no_damping = ok.replace("damping = [10.0, 10.0, 20.0]\n", "");
    let err = ControllerSpec::from_toml_str(&no_damping, &file)
        .unwrap()
        .build_with_own_model()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("hand") && err.contains("objective 'spring' needs `damping`"),
        "{err}"
    );

    let stiff = ok.replace("\"spring\"", "\"stiffness\"");
    let ctrl = ControllerSpec::from_toml_str(&stiff, &file)
        .unwrap()
        .build_with_own_model()
        .unwrap();
    assert!(ctrl.task("hand").is_some());

    let momentum = r#"
urdf = "panda.urdf"
base = "fixed"
[[task]]
name = "h"
space = "momentum"
objective = "spring"
stiffness = 1.0
damping = 1.0
"#;
    let err = ControllerSpec::from_toml_str(momentum, &file)
        .unwrap()
        .build_with_own_model()
        .unwrap_err()
        .to_string();
    assert!(err.contains("momentum has no position"), "{err}");
}
