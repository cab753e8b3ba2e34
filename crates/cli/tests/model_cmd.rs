//! `gid model info|eval|bench` as a user runs them: JSON shapes of DESIGN.md section 5, `eval`
//! agreeing with the Pinocchio fixture through the command line, and exit status 2 with a
//! message naming the fault on bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gid(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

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
    assert!(v["mass"].as_f64().unwrap() > 10.0);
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
