//! Reference values from an independent implementation: Pinocchio 4.1, through the fixtures that
//! `tools/pinocchio_fixtures.py` writes (converted to gid's conventions, in Pinocchio's joint
//! order; mapped here by joint name). Everything agrees to 1e-9.
//!
//! The `*_dynamics` fixtures add the terms of eq. 11 and external forces: a seeded armature
//! `I_a` (Pinocchio's own, in its CRBA, RNEA and ABA) and viscosity `ν_a` on every joint, and a
//! wrench on every body in every state (Pinocchio's `fext`); there RNEA, ABA and the nonlinear
//! effects carry them, so a sign or placement error in any of them, even one shared by all of
//! gid's algorithms, fails here.

use gid_rbd::*;
use nalgebra::{Matrix6xX, Vector3};
use serde_json::Value;
use std::path::Path;

/// Relative agreement with Pinocchio: both evaluate the same float expressions in a different
/// order, so they differ by round-off (the generator's self-checks reach 1e-11 on the largest
/// mass matrices); 1e-9 leaves room for that and is far below any modelling error.
const TOL: f64 = 1e-9;

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(arr).collect()
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= TOL * (1.0 + want.abs()),
        "{what}: gid {got} vs pinocchio {want}"
    );
}

/// `got` (gid's order) against the fixture's vector `want` (its order, mapped by `vmap`), which
/// must have one entry per DOF.
fn close_vec(what: &str, got: &nalgebra::DVector<f64>, want: &Value, vmap: &[usize]) {
    let want = arr(want);
    assert_eq!(want.len(), vmap.len(), "{what}: one entry per DOF");
    for (k, w) in want.iter().enumerate() {
        close(what, got[vmap[k]], *w);
    }
}

fn check(fixture: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text =
        std::fs::read_to_string(root.join("crates/rbd/tests/fixtures").join(fixture)).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let base: BaseKind = fx["base"].as_str().unwrap().parse().unwrap();
    let mut model = Model::from_urdf_file(
        root.join(fx["urdf"].as_str().unwrap()),
        &UrdfOptions {
            base,
            ..Default::default()
        },
    )
    .unwrap();
    let g = arr(&fx["gravity"]);
    // The same constant (−9.81) written twice: exact.
    assert!((model.gravity - nalgebra::Vector3::new(g[0], g[1], g[2])).norm() < 1e-15);
    assert_eq!(model.nv, fx["nv"].as_u64().unwrap() as usize);
    // Index maps: the fixture's q/v index → ours.
    let mut qmap = vec![usize::MAX; model.nq];
    let mut vmap = vec![usize::MAX; model.nv];
    for j in fx["joints"].as_array().unwrap() {
        let id = model.joint_id(j["name"].as_str().unwrap()).unwrap();
        let ours = &model.joints[id];
        let (fq, fnq, fv, fnv) = (
            j["q_index"].as_u64().unwrap() as usize,
            j["nq"].as_u64().unwrap() as usize,
            j["v_index"].as_u64().unwrap() as usize,
            j["nv"].as_u64().unwrap() as usize,
        );
        assert_eq!((fnq, fnv), (ours.nq(), ours.nv()), "joint {}", ours.name);
        for k in 0..fnq {
            qmap[fq + k] = ours.q_index + k;
        }
        for k in 0..fnv {
            vmap[fv + k] = ours.v_index + k;
        }
    }
    assert!(
        qmap.iter().chain(vmap.iter()).all(|&i| i != usize::MAX),
        "every DOF mapped"
    );
    // The dynamics fixtures' armature and viscosity, joint by joint (absent: rigid bodies only).
    let mut dynamics = false;
    for j in fx["joints"].as_array().unwrap() {
        if let (Some(ia), Some(nu)) = (j["armature"].as_f64(), j["damping"].as_f64()) {
            model = model
                .with_joint_dynamics(j["name"].as_str().unwrap(), ia, nu)
                .unwrap();
            dynamics |= ia > 0.0 && nu > 0.0;
        }
    }
    assert_eq!(
        dynamics,
        fixture.contains("_dynamics"),
        "{fixture}: a dynamics fixture sets armature and viscosity, the others do not"
    );
    let bodies: Vec<usize> = fx["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| model.joint_id(j["name"].as_str().unwrap()).unwrap())
        .collect();
    let to_q = |x: &[f64]| {
        let mut out = vec![0.0; model.nq];
        x.iter()
            .enumerate()
            .for_each(|(k, &val)| out[qmap[k]] = val);
        out
    };
    let mut fext = vec![Force::zero(); model.nbodies()];
    let to_v = |x: &[f64]| {
        let mut out = vec![0.0; model.nv];
        x.iter()
            .enumerate()
            .for_each(|(k, &val)| out[vmap[k]] = val);
        out
    };
    let mut data = Data::new(&model);
    let mut jac = Matrix6xX::zeros(model.nv);
    let states = fx["states"].as_array().unwrap();
    let results = fx["results"].as_array().unwrap();
    assert!(!states.is_empty());
    assert_eq!(states.len(), results.len(), "one result per state");
    for (s, r) in states.iter().zip(results) {
        let q = to_q(&arr(&s["q"]));
        let v = to_v(&arr(&s["v"]));
        let a = to_v(&arr(&s["a"]));
        let tau = to_v(&arr(&s["tau"]));
        // The state's wrenches [n; f], one per entry of "joints", on that joint's body.
        fext.fill(Force::zero());
        if let Some(ws) = s.get("fext") {
            let ws = mat(ws);
            assert_eq!(ws.len(), bodies.len(), "one wrench per joint");
            for (w, &b) in ws.iter().zip(&bodies) {
                fext[b] = Force {
                    ang: Vector3::new(w[0], w[1], w[2]),
                    lin: Vector3::new(w[3], w[4], w[5]),
                };
            }
        }
        assert_eq!(
            s.get("fext").is_some(),
            dynamics,
            "fext exactly in the dynamics fixtures"
        );
        let t = rnea_with_forces(&model, &mut data, &q, &v, &a, &fext).clone();
        close_vec("rnea", &t, &r["rnea"], &vmap);
        let gq = gravity(&model, &mut data, &q).clone();
        close_vec("gravity", &gq, &r["gravity"], &vmap);
        let qdd = aba(&model, &mut data, &q, &v, &tau, Some(&fext)).clone();
        close_vec("aba", &qdd, &r["aba"], &vmap);
        if dynamics {
            let b = nonlinear_effects(&model, &mut data, &q, &v).clone();
            close_vec("nonlinear effects", &b, &r["nle"], &vmap);
        }
        let h = crba(&model, &mut data, &q).clone();
        let rows = mat(&r["mass_matrix"]);
        assert_eq!(rows.len(), model.nv, "mass matrix rows");
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row.len(), model.nv, "mass matrix row {i}");
            for (k, want) in row.iter().enumerate() {
                close("mass matrix", h[(vmap[i], vmap[k])], *want);
            }
        }
        let com = center_of_mass(&model, &mut data, &q);
        close("mass", data.mass, r["mass_moving"].as_f64().unwrap());
        let com_want = arr(&r["com_moving"]);
        assert_eq!(com_want.len(), 3, "com");
        for (k, want) in com_want.iter().enumerate() {
            close("com", com[k], *want);
        }
        compute_joint_jacobians(&model, &mut data, &q);
        update_frame_placements(&model, &mut data);
        // The dynamics fixtures leave out the kinematics (the rigid-body fixtures check them).
        let Some(frames) = r.get("frames").map(|f| f.as_object().unwrap()) else {
            assert!(dynamics, "{fixture}: frames missing");
            continue;
        };
        for (name, f) in frames {
            let id = model
                .frame_id(name)
                .unwrap_or_else(|| panic!("frame {name}"));
            let pose = data.o_m_f[id];
            for (i, row) in mat(&f["rotation"]).iter().enumerate() {
                for (k, want) in row.iter().enumerate() {
                    close(&format!("{name} rotation"), pose.rot[(i, k)], *want);
                }
            }
            for (k, want) in arr(&f["translation"]).iter().enumerate() {
                close(&format!("{name} translation"), pose.trans[k], *want);
            }
            frame_jacobian(
                &model,
                &data,
                id,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            );
            for (i, row) in mat(&f["jacobian"]).iter().enumerate() {
                for (k, want) in row.iter().enumerate() {
                    close(&format!("{name} jacobian"), jac[(i, vmap[k])], *want);
                }
            }
        }
    }
}

#[test]
fn panda_fixed_base_matches_pinocchio() {
    check("panda_fixed.json");
}

#[test]
fn mobile21_fixed_base_matches_pinocchio() {
    check("mobile21_fixed.json");
}

#[test]
fn mobile21_free_base_matches_pinocchio() {
    check("mobile21_free.json");
}

#[test]
fn humanoid38_free_base_matches_pinocchio() {
    check("humanoid38_free.json");
}

#[test]
fn panda_with_armature_viscosity_and_external_forces_matches_pinocchio() {
    check("panda_fixed_dynamics.json");
}

#[test]
fn humanoid38_with_armature_viscosity_and_external_forces_matches_pinocchio() {
    check("humanoid38_free_dynamics.json");
}
