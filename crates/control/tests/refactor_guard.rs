//! Refactoring regression guard, NOT a correctness test: the fixture `fixtures/refactor_guard.txt`
//! holds the controller's own outputs (written by the code before `controller.rs` was split into
//! modules), and this test checks that today's code reproduces them. It proves that a refactor or
//! a speed-up changed nothing; it says nothing about whether the outputs are right (the other
//! tests do that against independent algorithms).
//!
//! Cases: the section VI-B task set on mobile21 (default settings and every level through the
//! box LCP), the humanoid on two feet (the real-force QP of eq. 5-6, CoM, relative position,
//! posture), and Panda sets with binding force bounds, a singular level, a disabled task, force
//! objectives, local axes, velocity and momentum objectives. Each case runs a sequence of seeded
//! states through ONE controller (so anything carried from cycle to cycle, such as a warm start,
//! is exercised) and records per cycle the torques, the virtual torques, the wheel torques, the
//! contact wrenches, every level's virtual force `f_v` and the report's discrete outcomes.
//!
//! Floats are compared to `REL_TOL` relative to each recorded vector's largest entry (at least
//! 1). Regenerate (only when a change of results is intended and reviewed) with
//! `GID_WRITE_REFACTOR_GUARD=1 cargo test -p gid-control --test refactor_guard`.

mod common;

use std::fmt::Write as _;

use common::mobile21::Robot;
use common::*;
use gid_control::{
    Contact, ContactModel, Controller, ControllerBuilder, JointSet, Objective, Settings, Space,
    Task,
};
use gid_rbd::{random_configuration, BaseKind, Rng, Se3};
use nalgebra::Vector3;

/// Tolerance of the comparison, relative to the largest entry of each recorded vector.
/// Bit equality held through the split of `controller.rs` into modules and the first speed-ups
/// (packed supports, contiguous factors, kinematics reused by CRBA and RNEA), which kept every
/// operation and its order. `1e-12` since a joint-space level without force bounds is solved
/// as `f = Λ (ẍ − c)` with `Λ = H` or its Schur complement (controller/joint_level.rs) instead
/// of through the pivoted Cholesky factors of `Λ⁻¹ = (H⁻¹)_SS`: the same linear system, other
/// arithmetic, so the forces differ by round-off amplified by the condition of `H`. The
/// discrete outcomes (dependent rows, active bounds, statuses) must still match exactly.
/// `4e-12`, not `1e-12`: the worst difference, 1.8e-12, is on the humanoid's unloaded foot,
/// whose wrench is zero to 2e-12 N (so its scale is the floor of 1) while the QP that finds it
/// works with the other foot's 980 N (`--nocapture` prints the worst difference).
/// The humanoid's lines were rewritten once, on purpose: its adjusting QP had been solved with
/// `G + δI` (the solver's regularization for a semidefinite `G` fired at `δ = 1e-3`, the
/// weights' spread `1e-3 … 1e6` being at its `1e-9` threshold), which doubled the contact
/// weight; with the regularization kept below the weights' spread (`Settings::qp`) the answers
/// moved by 1.9e-9 relative, the same whether the whole QP or the reduced one solves it.
/// They were rewritten a second time when the reduced adjusting QP began to eliminate `y_U`
/// in closed form (realforce.rs): other arithmetic for the same optimum, which moved 22 of the
/// 80 humanoid lines by up to 7.8e-12 relative (the unloaded foot's wrench, zero to 1e-11 N)
/// and left every other case's lines as recorded.
const REL_TOL: f64 = 4e-12;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/refactor_guard.txt"
);

/// The per-level virtual forces `f_v`, read from the controller's `Debug` output (the only
/// view of them that the public API has; the field is called `fv` in each level's state).
fn level_forces(ctrl: &Controller) -> Vec<Vec<f64>> {
    let s = format!("{ctrl:?}");
    let mut out = Vec::new();
    let mut rest = s.as_str();
    while let Some(i) = rest.find(", fv: ") {
        rest = &rest[i + 6..];
        let open = rest.find('[').unwrap();
        let close = rest.find(']').unwrap();
        let v = rest[open + 1..close]
            .split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .map(|x| x.parse::<f64>().unwrap())
            .collect();
        out.push(v);
        rest = &rest[close..];
    }
    assert_eq!(out.len(), ctrl.output().report.levels.len());
    out
}

/// One cycle's record: named float vectors and one line of discrete outcomes.
fn record(ctrl: &Controller, lines: &mut Vec<(String, Vec<f64>)>, tag: &str) {
    let out = ctrl.output();
    lines.push((format!("{tag} tau"), out.tau.iter().copied().collect()));
    lines.push((
        format!("{tag} vtau"),
        out.virtual_tau.iter().copied().collect(),
    ));
    if let Some(w) = out.wheel_torques {
        lines.push((format!("{tag} wheels"), w.to_vec()));
    }
    for (c, (w, ww)) in out
        .contact_wrenches
        .iter()
        .zip(&out.contact_wrenches_world)
        .enumerate()
    {
        let mut v: Vec<f64> = w.to_vector().iter().copied().collect();
        v.extend(ww.to_vector().iter());
        lines.push((format!("{tag} contact{c}"), v));
    }
    for (l, fv) in level_forces(ctrl).into_iter().enumerate() {
        lines.push((format!("{tag} fv{l}"), fv));
    }
    let rep = &out.report;
    let mut d = format!("{:?} {:?}", rep.status, rep.real_force.method);
    for l in &rep.levels {
        let _ = write!(
            d,
            " | {:?} dep {} bound {}",
            l.status, l.dependent_rows, l.bound_rows
        );
        for a in &l.active {
            let _ = write!(d, " {a:?}");
        }
    }
    for s in &rep.saturations {
        let _ = write!(d, " sat {}", s.dof);
    }
    lines.push((format!("{tag} discrete {d}"), vec![]));
}

fn states(
    rng: &mut Rng,
    q0: &[f64],
    nv: usize,
    n: usize,
    dq: f64,
    dv: f64,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    (0..n)
        .map(|_| {
            let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-dq, dq)).collect();
            (q, rng.vector(nv, -dv, dv))
        })
        .collect()
}

fn mobile21(always_lcp: bool, lines: &mut Vec<(String, Vec<f64>)>) {
    let r = Robot::load(robot_path("mobile21.urdf"), robot_path("mobile21.toml")).unwrap();
    let q0 = r.reaching_posture();
    let (mut b, ids) = r.interaction_builder(&Default::default());
    b.settings(Settings {
        always_lcp,
        ..Settings::default()
    });
    let mut ctrl = b.build().unwrap();
    ctrl.set_targets_from_state(&q0).unwrap();
    let head0 = ctrl.task_pose(ids.head, &q0).unwrap();
    let mut rng = Rng::new(42);
    let nv = r.model.nv;
    for (i, (q, v)) in states(&mut rng, &q0, nv, 16, 0.05, 0.3).iter().enumerate() {
        if i == 8 {
            let mut t = head0;
            t.trans.x += 0.05;
            ctrl.set_pose_target(ids.head, &t).unwrap();
            ctrl.set_force(ids.left_hand, &[0.0, 0.0, 0.0, 0.0, -5.0, 2.0])
                .unwrap();
        }
        ctrl.compute(q, v).unwrap();
        record(&ctrl, lines, &format!("mobile21 lcp={always_lcp} {i}"));
    }
}

fn humanoid_feet(lines: &mut Vec<(String, Vec<f64>)>) {
    let model = humanoid(BaseKind::Free);
    let foot = ContactModel::Surface {
        mu_t: 0.7,
        mu_r: 0.02,
        dx: 0.12,
        dy: 0.065,
    };
    let mut b = ControllerBuilder::new(model.clone());
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_task(
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        b.add_contact(Contact::new(name, frame, foot));
    }
    b.add_task(
        Task::new(
            "hands",
            Space::relative_position("right_hand_tool", "left_hand_tool"),
        )
        .level(1)
        .objective(Objective::impedance(50.0, 14.0)),
    );
    let com = b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::impedance(20.0, 9.0)),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    let mut ctrl = b.build().unwrap();
    let mut q0 = gid_rbd::neutral(&model);
    q0[2] = 1.0;
    ctrl.set_targets_from_state(&q0).unwrap();
    let mut rng = Rng::new(11);
    let nv = model.nv;
    let mut sts = states(&mut rng, &q0, nv, 10, 0.0, 0.05);
    // Small joint deviations only (keep the quaternion of the free base normalized).
    for (q, _) in sts.iter_mut() {
        for x in q.iter_mut().skip(7) {
            *x += rng.uniform(-0.02, 0.02);
        }
    }
    for (i, (q, v)) in sts.iter().enumerate() {
        if i == 5 {
            ctrl.set_acceleration_target(com, &[0.0, 3.0, 0.0]).unwrap();
        }
        ctrl.compute(q, v).unwrap();
        record(&ctrl, lines, &format!("humanoid {i}"));
    }
}

fn panda_sets(lines: &mut Vec<(String, Vec<f64>)>) {
    let model = panda();
    let mut b = ControllerBuilder::new(model.clone());
    let hand = b.add_task(
        Task::new(
            "hand",
            Space::position("panda_hand").at(Vector3::new(0.0, 0.0, 0.1)),
        )
        .level(2)
        .objective(Objective::Acceleration)
        .bounds(vec![-3.0, -1e9, -2.0], vec![3.0, 1e9, 2.0]),
    );
    b.add_task(
        Task::new("hand_twin", Space::position("panda_hand"))
            .level(2)
            .objective(Objective::impedance(50.0, 10.0)),
    );
    let orient = b.add_task(
        Task::new("orient", Space::orientation("panda_hand").local())
            .level(1)
            .objective(Objective::impedance(30.0, 8.0))
            .max_force(4.0),
    );
    let mom = b.add_task(
        Task::new("momentum", Space::Momentum)
            .level(1)
            .objective(Objective::Velocity { gain: 2.0.into() })
            .select(&[0, 1, 2]),
    );
    b.add_task(
        Task::new("elbow", Space::joints(&["panda_joint4", "panda_joint2"]))
            .objective(Objective::Position { bandwidth: 5.0 }),
    );
    let mut ctrl = b.build().unwrap();
    let mut rng = Rng::new(3);
    let q0 = random_configuration(&model, &mut rng);
    ctrl.set_targets_from_state(&q0).unwrap();
    let nv = model.nv;
    for (i, (q, v)) in states(&mut rng, &q0, nv, 14, 0.1, 0.5).iter().enumerate() {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        ctrl.set_acceleration_target(hand, &[sign * 10.0, 0.3, -sign * 20.0])
            .unwrap();
        if i == 4 {
            ctrl.set_force(orient, &[0.5, -0.2, 0.1]).unwrap();
            ctrl.set_velocity_target(mom, &[0.1, 0.0, -0.1, 0.0, 0.0, 0.0])
                .unwrap();
        }
        if i == 7 {
            ctrl.set_enabled(orient, false).unwrap();
        }
        if i == 10 {
            ctrl.set_enabled(orient, true).unwrap();
            ctrl.set_pose_target(orient, &Se3::identity()).unwrap();
        }
        ctrl.compute(q, v).unwrap();
        record(&ctrl, lines, &format!("panda {i}"));
    }
}

fn all_records() -> Vec<(String, Vec<f64>)> {
    let mut lines = Vec::new();
    mobile21(false, &mut lines);
    mobile21(true, &mut lines);
    humanoid_feet(&mut lines);
    panda_sets(&mut lines);
    lines
}

fn bits(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{:016x}", x.to_bits()))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn outputs_match_the_recorded_fixture() {
    let records = all_records();
    if std::env::var_os("GID_WRITE_REFACTOR_GUARD").is_some() {
        let mut s = String::from(
            "# refactor guard: the controller's own outputs (f64 bit patterns), see tests/refactor_guard.rs\n",
        );
        for (tag, v) in &records {
            let _ = writeln!(s, "{tag}\t{}", bits(v));
        }
        std::fs::create_dir_all(std::path::Path::new(FIXTURE).parent().unwrap()).unwrap();
        std::fs::write(FIXTURE, s).unwrap();
        return;
    }
    let text = std::fs::read_to_string(FIXTURE).expect("the fixture file");
    let expected: Vec<(String, Vec<f64>)> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let (tag, v) = l.split_once('\t').unwrap();
            let v = v
                .split_whitespace()
                .map(|h| f64::from_bits(u64::from_str_radix(h, 16).unwrap()))
                .collect();
            (tag.to_string(), v)
        })
        .collect();
    assert_eq!(records.len(), expected.len(), "number of records");
    let mut worst = 0.0f64;
    for ((tag, v), (etag, ev)) in records.iter().zip(&expected) {
        assert_eq!(tag, etag, "record tags (discrete outcomes) differ");
        assert_eq!(v.len(), ev.len(), "{tag}: length");
        let scale = ev.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (k, (a, e)) in v.iter().zip(ev).enumerate() {
            let d = (a - e).abs() / scale;
            worst = worst.max(d);
            if REL_TOL == 0.0 {
                assert_eq!(
                    a.to_bits(),
                    e.to_bits(),
                    "{tag}[{k}]: {a:e} vs recorded {e:e}"
                );
            } else {
                assert!(
                    d <= REL_TOL,
                    "{tag}[{k}]: {a:e} vs recorded {e:e} (rel {d:e})"
                );
            }
        }
    }
    println!("refactor guard: worst relative difference {worst:e}");
}
