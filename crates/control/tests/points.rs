//! Points spaces (`x = Σ wᵢ pᵢ`, world axes): their accelerations, errors and velocities checked
//! against gid-rbd's kinematics of each point, through forward dynamics as in `levels.rs`.

mod common;

use common::*;
use gid_control::spec::ControllerSpec;
use gid_control::{ConfigError, Controller, Objective, Space, Status, Task, WeightedPoint};
use gid_rbd::{
    forward_kinematics, integrate, random_configuration, BaseKind, Data, Model, ReferenceFrame,
    Rng, Se3,
};
use nalgebra::Vector3;

/// Three points on different branches of the humanoid (both hands and a foot), with weights.
fn terms(rng: &mut Rng) -> Vec<WeightedPoint> {
    ["right_hand_tool", "left_hand_tool", "left_sole"]
        .iter()
        .map(|f| {
            let w = rng.uniform(0.3, 1.5) * if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
            WeightedPoint {
                frame: f.to_string(),
                offset: Vector3::from_column_slice(&rng.vector(3, -0.05, 0.05)),
                weight: w,
            }
        })
        .collect()
}

fn placement(model: &Model, p: &WeightedPoint) -> (usize, Se3) {
    let (body, pl) = frame(model, &p.frame);
    (body, pl.compose(&Se3::from_translation(p.offset)))
}

/// `Σ wᵢ pᵢ` by forward kinematics, independently of the controller.
fn position(model: &Model, q: &[f64], pts: &[WeightedPoint]) -> Vector3<f64> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    pts.iter()
        .map(|p| {
            let (body, pl) = placement(model, p);
            p.weight * data.o_m_i[body].compose(&pl).trans
        })
        .sum()
}

/// `Σ wᵢ p̈ᵢ` for `q̈`, from each point's classical acceleration.
fn acceleration(
    model: &Model,
    q: &[f64],
    v: &[f64],
    qdd: &[f64],
    pts: &[WeightedPoint],
) -> Vector3<f64> {
    pts.iter()
        .map(|p| {
            let (body, pl) = placement(model, p);
            let a = frame_acceleration(
                model,
                q,
                v,
                qdd,
                body,
                &pl,
                ReferenceFrame::LocalWorldAligned,
            );
            p.weight * Vector3::new(a[3], a[4], a[5])
        })
        .sum()
}

/// An acceleration objective on a weighted sum of three points on three branches: ABA under the
/// computed τ gives the target `Σ wᵢ p̈ᵢ`, for random states, weights, offsets and targets.
#[test]
fn points_acceleration_objective_is_met_exactly() {
    let model = humanoid(BaseKind::Fixed);
    let mut rng = Rng::new(5);
    for trial in 0..10 {
        let pts = terms(&mut rng);
        let mut ctrl = Controller::new(
            model.clone(),
            vec![Task::new("combo", Space::Points(pts.clone())).objective(Objective::Acceleration)],
        )
        .unwrap();
        let id = ctrl.task("combo").unwrap();
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let target = rng.vector(3, -1.0, 1.0);
        ctrl.set_acceleration_target(id, &target).unwrap();
        let out = ctrl.compute(&q, &v).unwrap();
        assert_eq!(out.report.status, Status::Ok);
        let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
        let xdd = acceleration(&model, &q, &v, qdd.as_slice(), &pts);
        let err = (xdd - Vector3::from_column_slice(&target)).amax();
        // Through ABA: round-off of the controller's solve and ABA (~1e-12); 1e-9 leaves margin.
        assert!(err < 1e-9, "trial {trial}: |ẍ − target| = {err:e}");
    }
}

/// Impedance on the relative position of the two hands: `ẍ = K e − D ẋ` with the error
/// `e = x̄ − (p_r − p_l)` from forward kinematics and `ẋ` by central differences of the same
/// position along `q̇`; `task_pose` is that position, and `set_targets_from_state` makes it the
/// target.
#[test]
fn relative_position_error_and_velocity_match_kinematics() {
    let model = humanoid(BaseKind::Fixed);
    // What `relative_position` must mean, written out for the independent evaluation.
    let pts = vec![
        WeightedPoint::new("right_hand_tool", 1.0),
        WeightedPoint::new("left_hand_tool", -1.0),
    ];
    let (k, d) = ([40.0, 90.0, 10.0], [5.0, 2.0, 8.0]);
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new(
            "apart",
            Space::relative_position("right_hand_tool", "left_hand_tool"),
        )
        .objective(Objective::Impedance {
            stiffness: k.to_vec().into(),
            damping: d.to_vec().into(),
        })],
    )
    .unwrap();
    let id = ctrl.task("apart").unwrap();
    let mut rng = Rng::new(3);
    for trial in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let x = position(&model, &q, &pts);
        let pose = ctrl.task_pose(id, &q).unwrap();
        // The same kinematics composed two ways: round-off only.
        assert!((pose.trans - x).amax() < 1e-12, "trial {trial}: task_pose");
        let h = 1e-6;
        let step = |s: f64| {
            let mut qs = vec![0.0; model.nq];
            let vs: Vec<f64> = v.iter().map(|x| x * s).collect();
            integrate(&model, &q, &vs, &mut qs);
            position(&model, &qs, &pts)
        };
        let xd = (step(h) - step(-h)) / (2.0 * h);
        let target = x + Vector3::from_column_slice(&rng.vector(3, -0.1, 0.1));
        ctrl.set_position_target(id, &target).unwrap();
        let out = ctrl.compute(&q, &v).unwrap();
        let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
        let xdd = acceleration(&model, &q, &v, qdd.as_slice(), &pts);
        for i in 0..3 {
            let want = k[i] * (target[i] - x[i]) - d[i] * xd[i];
            // The expected ẍ uses ẋ by central differences (h = 1e-6: error ~1e-16 / h ≈ 1e-10,
            // times the damping gain): 1e-6 relative bounds it.
            assert!(
                (xdd[i] - want).abs() < 1e-6 * (1.0 + want.abs()),
                "trial {trial} row {i}: ẍ = {}, K e − D ẋ = {want}",
                xdd[i]
            );
        }
        // Where the hands already are, at rest: no acceleration asked.
        ctrl.set_targets_from_state(&q).unwrap();
        let zero = vec![0.0; model.nv];
        let out = ctrl.compute(&q, &zero).unwrap();
        let qdd = forward_dynamics(&model, &q, &zero, out.tau.as_slice(), None);
        // Holding still at the current state: ẍ is round-off (~1e-12).
        assert!(acceleration(&model, &q, &zero, qdd.as_slice(), &pts).amax() < 1e-9);
    }
}

/// A stiff relative and a soft mean objective on the hands, at one level, are two independent
/// rows per axis: both are met exactly (the level is regular), while the same two rows on one
/// hand would be dependent on a third.
#[test]
fn relative_and_mean_rows_share_a_level() {
    let model = humanoid(BaseKind::Fixed);
    let hands = ["right_hand_tool", "left_hand_tool"];
    let mut ctrl = Controller::new(
        model.clone(),
        vec![
            Task::new("apart", Space::relative_position(hands[0], hands[1]))
                .objective(Objective::Acceleration),
            Task::new("mean", Space::mean_position(&hands)).objective(Objective::Acceleration),
        ],
    )
    .unwrap();
    let (apart, mean) = (ctrl.task("apart").unwrap(), ctrl.task("mean").unwrap());
    let mut rng = Rng::new(9);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.3, 0.3);
    let (ta, tm) = (rng.vector(3, -1.0, 1.0), rng.vector(3, -1.0, 1.0));
    ctrl.set_acceleration_target(apart, &ta).unwrap();
    ctrl.set_acceleration_target(mean, &tm).unwrap();
    let out = ctrl.compute(&q, &v).unwrap();
    assert_eq!(out.report.status, Status::Ok);
    let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
    let p = |f: &str| {
        acceleration(
            &model,
            &q,
            &v,
            qdd.as_slice(),
            &[WeightedPoint::new(f, 1.0)],
        )
    };
    let (r, l) = (p(hands[0]), p(hands[1]));
    // Both rows met through ABA: the controller's and ABA's round-off (~1e-12); 1e-9 leaves
    // margin.
    assert!((r - l - Vector3::from_column_slice(&ta)).amax() < 1e-9);
    assert!(((r + l) * 0.5 - Vector3::from_column_slice(&tm)).amax() < 1e-9);
}

#[test]
fn bad_points_are_config_errors_naming_the_task_and_frame() {
    let model = humanoid(BaseKind::Fixed);
    let build = |pts: Vec<WeightedPoint>| {
        Controller::new(model.clone(), vec![Task::new("combo", Space::Points(pts))]).unwrap_err()
    };
    let err = build(vec![]);
    assert!(matches!(err, ConfigError::Invalid { .. }), "{err}");
    let err = build(vec![WeightedPoint::new("left_hand_tool", 0.0)]);
    assert!(
        err.to_string().contains("left_hand_tool") && err.to_string().contains("combo"),
        "{err}"
    );
    let err = build(vec![WeightedPoint::new("left_hand_tool", f64::NAN)]);
    assert!(err.to_string().contains("non-zero"), "{err}");
    let err = build(vec![WeightedPoint::new("no_such_link", 1.0)]);
    assert!(
        matches!(&err, ConfigError::UnknownName { name, .. } if name == "no_such_link"),
        "{err}"
    );
    let mut off = WeightedPoint::new("left_hand_tool", 1.0);
    off.offset.x = f64::INFINITY;
    assert!(build(vec![off]).to_string().contains("offset"));
}

/// `space = "points"` in a controller file, and the keys that do not belong with it refused.
#[test]
fn points_space_in_a_controller_file() {
    let dir = robot_path("");
    let file = std::path::Path::new(&dir).join("points_test.toml");
    let head = r#"
urdf = "humanoid38.urdf"
base = "fixed"
[[task]]
name = "apart"
space = "points"
objective = "acceleration"
points = [{ frame = "right_hand_tool", weight = 1.0 }, { frame = "left_hand_tool", offset = [0.0, 0.0, 0.1], weight = -1.0 }]
"#;
    let spec = ControllerSpec::from_toml_str(head, &file).unwrap();
    let ctrl = spec.build_with_own_model().unwrap();
    assert!(ctrl.task("apart").is_some());
    let bad = format!("{head}frame = \"pelvis\"\n");
    let err = ControllerSpec::from_toml_str(&bad, &file)
        .and_then(|s| s.build_with_own_model())
        .unwrap_err();
    assert!(err.to_string().contains("points"), "{err}");
    let bad = head.replace(
        "space = \"points\"",
        "space = \"position\"\nframe = \"pelvis\"",
    );
    let err = ControllerSpec::from_toml_str(&bad, &file)
        .and_then(|s| s.build_with_own_model())
        .unwrap_err();
    assert!(err.to_string().contains("`points`"), "{err}");
}

/// With equal gains on every row, holding two hands by their relative position and their midpoint
/// is the same objective as holding each hand: the rows are an invertible linear map of each
/// other, and so are their target accelerations, so GID gives the same torques.
#[test]
fn pair_rows_with_equal_gains_are_the_individual_rows_in_other_coordinates() {
    let model = humanoid(BaseKind::Fixed);
    let hands = ["right_hand_tool", "left_hand_tool"];
    let (k, d) = (60.0, 11.0);
    let imp = || Objective::impedance(k, d);
    let mut single = Controller::new(
        model.clone(),
        hands
            .iter()
            .map(|h| Task::new(h, Space::position(h)).objective(imp()))
            .collect(),
    )
    .unwrap();
    let mut pair = Controller::new(
        model.clone(),
        vec![
            Task::new("apart", Space::relative_position(hands[0], hands[1])).objective(imp()),
            Task::new("mean", Space::mean_position(&hands)).objective(imp()),
        ],
    )
    .unwrap();
    let mut rng = Rng::new(21);
    for trial in 0..10 {
        let q0 = random_configuration(&model, &mut rng);
        let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.1, 0.1)).collect();
        let v = rng.vector(model.nv, -0.5, 0.5);
        single.set_targets_from_state(&q0).unwrap();
        pair.set_targets_from_state(&q0).unwrap();
        let a = single.compute(&q, &v).unwrap().tau.clone();
        let b = pair.compute(&q, &v).unwrap().tau.clone();
        let diff = (&a - &b).amax();
        // One weighted point vs the same point as a pair: the same solve in another row order,
        // round-off ~1e-12 relative.
        assert!(
            diff < 1e-8 * (1.0 + a.amax()),
            "trial {trial}: |τ_single − τ_pair| = {diff:e} (|τ| = {})",
            a.amax()
        );
    }
}
