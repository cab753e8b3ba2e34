//! `gid control bench` as a user runs it: the JSON shape of DESIGN.md section 5, the rows it
//! reports against the task sets' own sizes, and exit status 2 naming the fault on bad input.
//! Nothing here depends on how fast the machine is: only shapes, counts and the invariant that
//! the levels' own timers sit inside the levels stage.

mod common;

use std::path::PathBuf;

use common::{gid, root};
use serde_json::Value;

fn bench_json(args: &[&str]) -> Value {
    let mut all = vec!["control", "bench"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--json", "--budget", "0.05"]);
    let (code, out, err) = gid(&all);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

/// The contract's keys, every stage timed, and each level's timer inside the levels stage.
fn check_shape(v: &Value, levels: &[i32]) {
    let median = v["cycle"]["median_ns"].as_u64().unwrap();
    assert!(median > 0);
    let mean = v["cycle"]["mean_ns"].as_f64().unwrap();
    assert!(mean.is_finite() && mean > 0.0);
    assert!(v["cycle"]["cycles"].as_u64().unwrap() >= 1);
    let stage = |k: &str| {
        let x = v["stages"][k]["mean_ns"].as_f64();
        assert!(
            x.is_some_and(|x| x.is_finite() && x > 0.0),
            "stage {k}: {v}"
        );
        x.unwrap()
    };
    for k in ["kinematics", "dynamics", "levels", "real_force"] {
        stage(k);
    }
    let per_level: f64 = levels.iter().map(|l| stage(&format!("level_{l}"))).sum();
    // The levels' stage reads the clock once per level, so its time can equal the sum of the
    // levels' times exactly; the sum of their means then differs from its mean by the float
    // rounding of the divisions (1e-16 relative; 1e-12 allows it and nothing else).
    assert!(per_level <= stage("levels") * (1.0 + 1e-12), "{v}");
    let st = &v["status"];
    let n = ["ok", "degraded", "safe"]
        .iter()
        .map(|k| st[*k].as_u64().unwrap())
        .sum::<u64>();
    assert_eq!(n, v["cycle"]["cycles"].as_u64().unwrap());
    assert_eq!(
        st["safe"], 0,
        "no cycle may fall back to the safe output: {v}"
    );
}

#[test]
fn scenario_rows_are_its_task_set() {
    let v = bench_json(&["scenarios/interaction.toml"]);
    check_shape(&v, &[1, 2]);
    // Planar base (2) + 19 body joints; level 2: head 3 rows (pitch, yaw, forward), each hand
    // 5, the pair 1 + 1, the base's yaw 1; level 1: the body's posture, one row per body joint
    // (none on the base).
    assert_eq!(v["nv"], 21);
    assert_eq!(v["rows"]["level_2"], 16);
    assert_eq!(v["rows"]["level_1"], 19);
    assert_eq!(v["rows"]["contact_forces"], 0);
}

#[test]
fn humanoid_spec_rows_and_urdf_override() {
    let v = bench_json(&["specs/humanoid38-stand.toml"]);
    check_shape(&v, &[1, 2, 3]);
    // Free base (6) + 32 joints; feet 2 × 6; CoM 3 + hands 2 × 6; posture on the 32 actuated
    // joints; two surface contacts of 6 force variables each.
    assert_eq!(v["nv"], 38);
    assert_eq!(v["rows"]["level_3"], 12);
    assert_eq!(v["rows"]["level_2"], 15);
    assert_eq!(v["rows"]["level_1"], 32);
    assert_eq!(v["rows"]["contact_forces"], 12);
    // By default the states keep both soles where the initial posture puts them.
    assert_eq!(v["states"]["kind"], "held");
    assert_eq!(v["states"]["contacts_held"], 2);
    assert_eq!(v["states"]["count"], 64);
    let f = bench_json(&["specs/humanoid38-stand.toml", "--states", "free"]);
    check_shape(&f, &[1, 2, 3]);
    assert_eq!(f["states"]["kind"], "free");
    assert_eq!(f["states"]["contacts_held"], 0);
    assert_eq!(f["rows"], v["rows"]);
    // --save-states writes the timed states with the joints' layout.
    let path = std::env::temp_dir().join(format!("gid_states_{}.json", std::process::id()));
    let (code, _, err) = gid(&[
        "control",
        "bench",
        "specs/humanoid38-stand.toml",
        "--budget",
        "0.01",
        "--save-states",
        path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(saved["q"].as_array().unwrap().len(), 64);
    assert_eq!(saved["q"][0].as_array().unwrap().len(), 39);
    assert_eq!(saved["v"][63].as_array().unwrap().len(), 38);
    assert_eq!(saved["q0"].as_array().unwrap().len(), 39);
    assert_eq!(saved["joints"][0]["name"], "root_joint");
    assert_eq!(saved["joints"].as_array().unwrap().len(), 33);
    // The same URDF given explicitly times the same task set.
    let w = bench_json(&[
        "specs/humanoid38-stand.toml",
        "--urdf",
        "robots/humanoid38.urdf",
    ]);
    assert_eq!(w["rows"], v["rows"]);
    // A robot without the frames is refused, naming the frame.
    let (code, _, err) = gid(&[
        "control",
        "bench",
        "specs/humanoid38-stand.toml",
        "--urdf",
        "robots/panda.urdf",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("left_sole"), "{err}");
}

/// `specs/talos-stand.toml` names TALOS's frames and joints: humanoid38 has TALOS's joint names,
/// so with its four task links renamed to TALOS's the file must load and run as the humanoid's.
#[test]
fn talos_spec_runs_on_a_model_with_talos_names() {
    let text = std::fs::read_to_string(root().join("robots/humanoid38.urdf")).unwrap();
    let renamed = [
        ("left_sole", "left_sole_link"),
        ("right_sole", "right_sole_link"),
        ("left_hand_tool", "gripper_left_base_link"),
        ("right_hand_tool", "gripper_right_base_link"),
    ]
    .iter()
    .fold(text, |t, (a, b)| {
        t.replace(&format!("\"{a}\""), &format!("\"{b}\""))
    });
    let path = temp_spec("humanoid38_talos_names.urdf", &renamed);
    let v = bench_json(&["specs/talos-stand.toml", "--urdf", path.to_str().unwrap()]);
    check_shape(&v, &[1, 2, 3]);
    assert_eq!(v["nv"], 38);
    assert_eq!(v["rows"]["level_3"], 12);
    assert_eq!(v["rows"]["level_2"], 15);
    assert_eq!(v["rows"]["level_1"], 32);
    assert_eq!(v["states"]["contacts_held"], 2);
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_dir(path.parent().unwrap());
}

fn temp_spec(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gid_control_cmd_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_input_exits_2_naming_the_fault() {
    let panda = root().join("robots/panda.urdf");
    let head = format!("urdf = {:?}\n", panda.display().to_string());
    let task = "[[task]]\nname = \"hand\"\nlevel = 1\nspace = \"pose\"\nframe = \"panda_hand\"\n\
                objective = \"impedance\"\nstiffness = 100.0\ndamping = 20.0\n";
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{head}[initial]\nno_such_joint = 0.1\n{task}"),
            "initial.no_such_joint",
        ),
        (
            format!("{head}[initial]\nbase = {{ position = [0.0, 0.0, 1.0] }}\n{task}"),
            "initial.base",
        ),
        (
            format!("{head}[initial]\npanda_joint1 = \"up\"\n{task}"),
            "initial.panda_joint1",
        ),
        (format!("{head}speed = 3\n{task}"), "speed"),
        (
            format!("{head}{}", task.replace("panda_hand", "no_link")),
            "no_link",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = temp_spec(&format!("bad{i}.toml"), text);
        let (code, out, err) = gid(&["control", "bench", p.to_str().unwrap(), "--json"]);
        assert_eq!(code, 2, "case {i}: {out}");
        assert!(
            err.contains(needle),
            "case {i}: expected '{needle}' in: {err}"
        );
        assert!(
            err.contains(&format!("bad{i}.toml")),
            "case {i} names the file: {err}"
        );
    }
    // A good file of the same form runs.
    let p = temp_spec(
        "good.toml",
        &format!("{head}[initial]\npanda_joint4 = -2.0\n{task}"),
    );
    let v = bench_json(&[p.to_str().unwrap()]);
    check_shape(&v, &[1]);
    assert_eq!(v["rows"]["level_1"], 6);
    for (args, needle) in [
        (vec!["no/such/file.toml"], "no/such/file.toml"),
        (
            vec!["specs/humanoid38-stand.toml", "--urdf", "no/such.urdf"],
            "no/such.urdf",
        ),
        (
            vec!["specs/humanoid38-stand.toml", "--budget", "0"],
            "--budget",
        ),
        // TALOS is not shipped: its file names no URDF and says to give one.
        (vec!["specs/talos-stand.toml"], "--urdf"),
    ] {
        let mut all = vec!["control", "bench"];
        all.extend(args);
        let (code, _, err) = gid(&all);
        assert_eq!(code, 2, "{all:?}");
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
    }
    // The files this test wrote; the directory goes with the last test to leave it empty.
    for i in 0..cases.len() {
        let _ = std::fs::remove_file(p.with_file_name(format!("bad{i}.toml")));
    }
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_dir(p.parent().unwrap());
}
