//! `gid model info|eval|bench` as a user runs them: JSON shapes of DESIGN.md section 5, `eval`
//! agreeing with the Pinocchio fixture through the command line, and exit status 2 with a
//! message naming the fault on bad input.

use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::{gid, root};

#[test]
fn info_json_has_the_contract_shape() {
    let (code, out, err) = gid(&[
        "model",
        "info",
        "robots/mobile21.urdf",
        "--base",
        "planar",
        "--lock",
        "l_wheel_joint,r_wheel_joint",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["nv"], 21);
    assert_eq!(v["nq"], 22);
    // The sum of mobile21.urdf's 24 <mass> values, 19.217235 kg (added up outside gid); the
    // file's decimals summed: round-off.
    assert!((v["mass"].as_f64().unwrap() - 19.217235).abs() < 1e-9);
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints[0]["name"], "root_joint");
    assert_eq!(joints[0]["kind"], "planar");
    assert!(
        joints[0]["lower"].is_null(),
        "a limit that does not exist is null"
    );
    for key in [
        "name",
        "kind",
        "parent_link",
        "child_link",
        "q_index",
        "nq",
        "v_index",
        "nv",
        "lower",
        "upper",
        "effort",
        "velocity",
    ] {
        assert!(joints[1].get(key).is_some(), "joint field {key}");
    }
    let links = v["links"].as_array().unwrap();
    let sum: f64 = links.iter().map(|l| l["mass"].as_f64().unwrap()).sum();
    // The same masses summed in another order: round-off on ~20 kg.
    assert!((sum - v["mass"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn eval_through_the_command_line_agrees_with_pinocchio() {
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("crates/rbd/tests/fixtures/panda_fixed.json"))
            .unwrap(),
    )
    .unwrap();
    // Panda's joint order is the same in both tools, so the states go in as they are.
    let states = serde_json::json!({ "states": fx["states"] });
    let dir = std::env::temp_dir().join(format!("gid-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("states.json");
    std::fs::write(&file, states.to_string()).unwrap();
    let (code, out, err) = gid(&[
        "model",
        "eval",
        "robots/panda.urdf",
        "--states",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let got: Value = serde_json::from_str(&out).unwrap();
    let results = got["results"].as_array().unwrap();
    assert_eq!(results.len(), fx["results"].as_array().unwrap().len());
    // As crates/rbd/tests/pinocchio.rs: both tools evaluate the same expressions in another
    // order (round-off, ~1e-11 relative on the largest entries); 1e-9 relative is far below
    // any modelling error. The JSON carries shortest round-trip floats: no loss in transit.
    let close = |a: &Value, b: &Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{what}: {a} vs {b}");
    };
    // Arrays are compared entry by entry only after their lengths agree (and are non-zero),
    // so a short or empty output fails instead of zipping to nothing.
    fn pairs<'a>(
        a: &'a Value,
        b: &'a Value,
        what: &str,
    ) -> impl Iterator<Item = (&'a Value, &'a Value)> {
        let (a, b) = (a.as_array().unwrap(), b.as_array().unwrap());
        assert!(
            !b.is_empty() && a.len() == b.len(),
            "{what}: {} entries, the fixture has {}",
            a.len(),
            b.len()
        );
        a.iter().zip(b)
    }
    for (r, w) in pairs(&got["results"], &fx["results"], "results") {
        for key in ["rnea", "gravity", "aba", "com"] {
            let want = &w[if key == "com" { "com_moving" } else { key }];
            for (a, b) in pairs(&r[key], want, key) {
                close(a, b, key);
            }
        }
        close(&r["mass"], &w["mass_moving"], "mass");
        for (ra, wa) in pairs(&r["mass_matrix"], &w["mass_matrix"], "mass_matrix") {
            for (a, b) in pairs(ra, wa, "mass_matrix row") {
                close(a, b, "mass_matrix");
            }
        }
        let jac = &r["frames"]["panda_hand"]["jacobian"];
        let want = &w["frames"]["panda_hand"]["jacobian"];
        for (ra, wa) in pairs(jac, want, "jacobian") {
            for (a, b) in pairs(ra, wa, "jacobian row") {
                close(a, b, "jacobian");
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_json_has_every_algorithm() {
    let (code, out, err) = gid(&[
        "model",
        "bench",
        "robots/panda.urdf",
        "--json",
        "--batches",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for key in ["rnea", "crba", "aba", "jacobians", "com"] {
        assert!(v[key]["median_ns"].as_f64().unwrap() > 0.0, "{key}");
    }
}

#[test]
fn bad_input_exits_2_and_names_the_fault() {
    let (code, _, err) = gid(&["model", "info", "robots/missing.urdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("robots/missing.urdf"), "{err}");
    let (code, _, err) = gid(&[
        "model",
        "info",
        "robots/mobile21.urdf",
        "--lock",
        "no_such_joint",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no_such_joint"), "{err}");
    let dir = std::env::temp_dir().join(format!("gid-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("states.json");
    std::fs::write(
        &file,
        r#"{"states": [{"q": [0, 0], "v": [], "a": [], "tau": []}]}"#,
    )
    .unwrap();
    let (code, _, err) = gid(&[
        "model",
        "eval",
        "robots/panda.urdf",
        "--states",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("state 0") && err.contains("q has 2 entries") && err.contains("expects 9"),
        "{err}"
    );
    std::fs::write(
        &file,
        r#"{"states": [{"q": [0, 0, 0, 0, 0, 0, 0, 0, "x"]}]}"#,
    )
    .unwrap();
    let (code, _, err) = gid(&[
        "model",
        "eval",
        "robots/panda.urdf",
        "--states",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("q[8] is not a number"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gid-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;

/// A fixed-base arm: `base`, then `upper` on the revolute `shoulder`, then `hand` on the
/// revolute `wrist`, with `hand_inertial` as the hand's `<inertial>` (empty for none), and
/// `extra` before `</robot>`.
fn arm_urdf(hand_inertial: &str, extra: &str) -> String {
    format!(
        r#"<robot name="arm">
  <link name="base">{INERTIAL}</link>
  <link name="upper"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="hand">{hand_inertial}</link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="wrist" type="revolute"><parent link="upper"/><child link="hand"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  {extra}
</robot>"#
    )
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn links_off_the_tree_and_self_joints_exit_2_naming_them() {
    let dir = scratch("topology");
    let detached = arm_urdf(
        INERTIAL,
        r#"<link name="c1"/><link name="c2"/>
  <joint name="ca" type="fixed"><parent link="c1"/><child link="c2"/></joint>
  <joint name="cb" type="fixed"><parent link="c2"/><child link="c1"/></joint>"#,
    );
    let f = write(&dir, "detached.urdf", &detached);
    let (code, out, err) = gid(&["model", "info", &f, "--json"]);
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains("'c1'") && err.contains("'c2'") && err.contains("cannot be reached"),
        "{err}"
    );
    let selfie = arm_urdf(
        INERTIAL,
        r#"<link name="lonely"/><joint name="selfie" type="fixed"><parent link="lonely"/><child link="lonely"/></joint>"#,
    );
    let f = write(&dir, "self.urdf", &selfie);
    let (code, _, err) = gid(&["model", "info", &f]);
    assert_eq!(code, 2);
    assert!(
        err.contains("joint 'selfie'") && err.contains("itself"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn round_off_inertias_load_and_indefinite_ones_need_the_repair_opt_in() {
    let dir = scratch("inertia");
    // iCub's exporter round-off on a massless link.
    let icub = arm_urdf(
        r#"<inertial><mass value="0.5"/><origin xyz="0.1 0 0"/><inertia ixx="0" iyy="0" izz="0" ixy="2.407e-35" ixz="0" iyz="0"/></inertial>"#,
        "",
    );
    let f = write(&dir, "roundoff.urdf", &icub);
    let (code, _, err) = gid(&["model", "info", &f, "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("repaired"), "{err}");
    // Genuinely indefinite (principal moments -0.002, 0.01, 0.02).
    let bad = arm_urdf(
        r#"<inertial><mass value="0.5"/><inertia ixx="0.004" iyy="0.004" izz="0.02" ixy="0.006" ixz="0" iyz="0"/></inertial>"#,
        "",
    );
    let f = write(&dir, "indefinite.urdf", &bad);
    let (code, _, err) = gid(&["model", "info", &f]);
    assert_eq!(code, 2);
    assert!(
        err.contains("link 'hand'") && err.contains("--inertia repair"),
        "{err}"
    );
    for cmd in ["info", "bench"] {
        let mut args = vec!["model", cmd, f.as_str(), "--inertia", "repair", "--json"];
        if cmd == "bench" {
            args.extend(["--batches", "2", "--budget", "0.05"]);
        }
        let (code, out, err) = gid(&args);
        assert_eq!(code, 0, "{cmd}: {err}");
        assert!(
            err.contains("link 'hand'")
                && err.contains("inertia repaired")
                && err.contains("-2.000000e-3"),
            "{cmd}: {err}"
        );
        serde_json::from_str::<Value>(&out).unwrap();
    }
    // eval with the repaired model: a physical (positive definite) mass matrix.
    let states = write(
        &dir,
        "states.json",
        r#"{"states": [{"q": [0.1, 0.2], "v": [0, 0], "a": [0, 0], "tau": [0, 0]}]}"#,
    );
    let (code, out, err) = gid(&[
        "model",
        "eval",
        &f,
        "--states",
        &states,
        "--inertia",
        "repair",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let h = &v["results"][0]["mass_matrix"];
    let (h00, h01, h11) = (
        h[0][0].as_f64().unwrap(),
        h[0][1].as_f64().unwrap(),
        h[1][1].as_f64().unwrap(),
    );
    assert!(h11 > 0.0 && h00 * h11 - h01 * h01 > 0.0, "{h}");
    let (code, _, err) = gid(&["model", "info", &f, "--inertia", "fix"]);
    assert_eq!(code, 2);
    assert!(err.contains("refuse or repair"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mimic_joints_are_warned_about_or_refused() {
    let (code, _, err) = gid(&["model", "info", "robots/panda.urdf", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning")
            && err.contains("'panda_finger_joint2' mimics 'panda_finger_joint1'")
            && err.contains("independent"),
        "{err}"
    );
    let (code, _, err) = gid(&["model", "info", "robots/panda.urdf", "--mimic", "refuse"]);
    assert_eq!(code, 2);
    assert!(err.contains("panda_finger_joint2"), "{err}");
    // Locking the follower: nothing moves independently, nothing to warn about.
    let (code, _, err) = gid(&[
        "model",
        "info",
        "robots/panda.urdf",
        "--lock",
        "panda_finger_joint2",
        "--mimic",
        "refuse",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn eval_names_the_joint_of_a_massless_leaf_instead_of_printing_null() {
    let dir = scratch("massless");
    let states = write(
        &dir,
        "states.json",
        r#"{"states": [{"q": [0.1, 0.2], "v": [0.3, 0], "a": [0, 0], "tau": [0, 0.1]}]}"#,
    );
    for hand in ["", r#"<inertial><mass value="0"/></inertial>"#] {
        let f = write(&dir, "arm.urdf", &arm_urdf(hand, ""));
        let (code, out, err) = gid(&["model", "eval", &f, "--states", &states]);
        assert_eq!(code, 2, "{out}");
        assert!(!out.contains("null"), "{out}");
        assert!(
            err.contains("state 0") && err.contains("joint 'wrist'") && err.contains("singular"),
            "{err}"
        );
        // Locked, the leaf is part of `upper` and the model is regular.
        let (code, out, err) = gid(&[
            "model",
            "eval",
            &f,
            "--states",
            &write(
                &dir,
                "s1.json",
                r#"{"states": [{"q": [0.1], "v": [0.3], "a": [0], "tau": [0.1]}]}"#,
            ),
            "--lock",
            "wrist",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(!out.contains("null"), "{out}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn eval_refuses_bad_quaternions_and_huge_values_by_state_and_field() {
    let dir = scratch("quat");
    let n = 39;
    let nv = 38;
    let state = |q3: [f64; 4], vk: f64| {
        let mut q = vec![0.0; n];
        q[3..7].copy_from_slice(&q3);
        let mut v = vec![0.0; nv];
        v[5] = vk;
        serde_json::json!({"q": q, "v": v, "a": vec![0.0; nv], "tau": vec![0.0; nv]})
    };
    let good = state([0.0, 0.0, 0.0, 1.0], 0.0);
    for (bad, needles) in [
        (
            state([0.0; 4], 0.0),
            vec!["state 1", "q[3..7]", "root_joint", "norm 0"],
        ),
        (
            state([0.0, 0.0, 0.0, 1.0], 1e200),
            vec!["state 1", "v[5]", "out of range", "1e8"],
        ),
        (
            state([1e200, 0.0, 0.0, 0.0], 0.0),
            vec!["state 1", "q[3]", "out of range"],
        ),
    ] {
        let doc = serde_json::json!({ "states": [good.clone(), bad] });
        let f = write(&dir, "states.json", &doc.to_string());
        let (code, out, err) = gid(&[
            "model",
            "eval",
            "robots/humanoid38.urdf",
            "--base",
            "free",
            "--states",
            &f,
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(!out.contains("null"), "no nulls");
        for n in needles {
            assert!(err.contains(n), "'{err}' should mention '{n}'");
        }
    }
    // A NaN cannot be written in JSON; a string in its place is named.
    let f = write(&dir, "nan.json", r#"{"states": [{"q": [NaN]}]}"#);
    let (code, _, err) = gid(&["model", "eval", "robots/panda.urdf", "--states", &f]);
    assert_eq!(code, 2);
    assert!(err.contains("nan.json") && err.contains("line 1"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn json_numbers_with_17_digits_read_back_exactly() {
    // A slider along x from the world origin: the link's translation is q itself, computed
    // exactly, so the number printed must be the number read.
    let urdf = r#"<robot name="slider">
  <link name="world"/>
  <link name="slider"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="x" type="prismatic"><parent link="world"/><child link="slider"/><axis xyz="1 0 0"/><limit lower="-10" upper="10" effort="1" velocity="1"/></joint>
</robot>"#;
    let dir = scratch("roundtrip");
    let f = write(&dir, "slider.urdf", urdf);
    let mut rng = gid_rbd::Rng::new(17);
    let texts: Vec<String> = (0..300)
        .map(|_| {
            format!(
                "{:.16e}",
                rng.uniform(-1.0, 1.0) * 10f64.powi((rng.next_u64() % 9) as i32 - 4)
            )
        })
        .collect();
    // The parser itself reads every 17-digit value as Rust's correctly rounded parse does.
    for t in &texts {
        let exact: f64 = t.parse().unwrap();
        assert_eq!(
            serde_json::from_str::<f64>(t).unwrap().to_bits(),
            exact.to_bits(),
            "{t}"
        );
    }
    let states: Vec<String> = texts
        .iter()
        .map(|t| format!(r#"{{"q": [{t}], "v": [0], "a": [0], "tau": [0]}}"#))
        .collect();
    let s = write(
        &dir,
        "states.json",
        &format!(r#"{{"states": [{}]}}"#, states.join(",")),
    );
    let (code, out, err) = gid(&["model", "eval", &f, "--states", &s]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("{\"results\":[{") && out.trim_end().ends_with("}]}"));
    let v: Value = serde_json::from_str(&out).unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), texts.len());
    for (r, t) in results.iter().zip(&texts) {
        let exact: f64 = t.parse().unwrap();
        let got = r["frames"]["slider"]["translation"][0].as_f64().unwrap();
        assert_eq!(got.to_bits(), exact.to_bits(), "{t} came back as {got:e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A chain of `n` revolute links, axes alternating between x and y.
fn chain_urdf(n: usize) -> String {
    let mut t = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        t.push_str(&format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"0.1\"/><inertia ixx=\"1e-4\" iyy=\"1e-4\" izz=\"1e-4\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"{}\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1,
            if i % 2 == 0 { "0 1 0" } else { "1 0 0" }
        ));
    }
    t.push_str("</robot>\n");
    t
}

#[test]
fn bench_on_a_5000_link_chain_scales_its_batches_and_shows_progress_on_a_terminal() {
    // It used to print nothing for 2 minutes. The batches are scaled to the time budget (a
    // short one here, to keep the test cheap); a terminal shows which algorithm is timed.
    let n = 5000;
    let dir = scratch("chain");
    let f = write(&dir, "chain.urdf", &chain_urdf(n));
    let (code, out, err) = gid(&["model", "bench", &f, "--json", "--budget", "0.2"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("timing"), "progress on a pipe: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["nv"], n);
    for key in ["rnea", "crba", "aba", "jacobians", "com"] {
        assert!(v[key]["median_ns"].as_f64().unwrap() > 0.0, "{key}");
        assert!(v[key]["batches"].as_u64().unwrap() >= 1, "{key}");
    }
    // CRBA is O(n²) on a chain: it must have been scaled down, not run 200 × 64 times.
    assert!(
        v["crba"]["batches"].as_u64().unwrap() * v["crba"]["calls_per_batch"].as_u64().unwrap()
            < 200 * 64
    );
    let mut term = common::Terminal::start(&["model", "bench", &f, "--budget", "0.05"]);
    assert!(
        term.wait_for("timing crba (2/5)", std::time::Duration::from_secs(300)),
        "no progress shown: {}",
        term.text
    );
    let (code, text) = term.finish();
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("median"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Peak resident memory [kB] of `gid args...` run in the repository root with its output
/// discarded (from wait4(2)); asserts exit status 0.
fn peak_rss_kb(args: &[&str]) -> i64 {
    // Waited for below by wait4(2), which std cannot see.
    #[allow(clippy::zombie_processes)]
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: wait4(2) of our own child, not yet waited for, into a zeroed rusage.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::wait4(pid, &mut status, 0, &mut usage), pid);
        usage
    };
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{args:?}"
    );
    usage.ru_maxrss
}

#[test]
fn eval_memory_does_not_grow_with_the_number_of_states() {
    // 10k humanoid states used to take 8.6 GB (the whole output was built in memory): each
    // result (about 100 kB here) is now written as it is computed.
    let dir = scratch("stream");
    let mut rng = gid_rbd::Rng::new(3);
    let mut state = |_| {
        let mut q: Vec<f64> = (0..39).map(|_| rng.uniform(-1.0, 1.0)).collect();
        q[3..7].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        let mut v = || {
            (0..38)
                .map(|_| rng.uniform(-1.0, 1.0))
                .collect::<Vec<f64>>()
        };
        serde_json::json!({"q": q, "v": v(), "a": v(), "tau": v()})
    };
    let few: Vec<Value> = (0..40).map(&mut state).collect();
    let many: Vec<Value> = (0..400).map(&mut state).collect();
    let rss = |states: &[Value], name: &str| {
        let f = write(
            &dir,
            name,
            &serde_json::json!({ "states": states }).to_string(),
        );
        let args = ["model", "eval", "robots/humanoid38.urdf", "--base", "free"];
        peak_rss_kb(&[&args[..], &["--states", &f]].concat())
    };
    let (small, large) = (rss(&few, "few.json"), rss(&many, "many.json"));
    // Ten times the states (36 MB more output) may not take 8 MB more memory.
    assert!(
        large < small + 8 * 1024,
        "{small} kB for 40 states, {large} kB for 400"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_flags_out_of_range_exit_2() {
    for (flag, value, needle) in [
        ("--batches", "0", "1 ≤ batches"),
        ("--budget", "nan", "0 < budget"),
        ("--budget", "-1", "0 < budget"),
        ("--budget", "1e9", "0 < budget"),
    ] {
        let arg = format!("{flag}={value}");
        let (code, _, err) = gid(&["model", "bench", "robots/panda.urdf", &arg]);
        assert_eq!(code, 2, "{flag} {value}");
        assert!(err.contains(needle), "{err}");
    }
}
