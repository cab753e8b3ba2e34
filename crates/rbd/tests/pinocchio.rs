//! Reference values from an independent implementation: Pinocchio 4.1, through the fixtures that
//! `tools/pinocchio_fixtures.py` writes (converted to gid's conventions, in Pinocchio's joint
//! order; mapped here by joint name). Everything agrees to 1e-9.

use gid_rbd::*;
use nalgebra::Matrix6xX;
use serde_json::Value;
use std::path::Path;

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

fn check(fixture: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text =
        std::fs::read_to_string(root.join("crates/rbd/tests/fixtures").join(fixture)).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let base: BaseKind = fx["base"].as_str().unwrap().parse().unwrap();
    let model = Model::from_urdf_file(
        root.join(fx["urdf"].as_str().unwrap()),
        &UrdfOptions {
            base,
            ..Default::default()
        },
    )
    .unwrap();
    let g = arr(&fx["gravity"]);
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
    let to_q = |x: &[f64]| {
        let mut out = vec![0.0; model.nq];
        x.iter()
            .enumerate()
            .for_each(|(k, &val)| out[qmap[k]] = val);
        out
    };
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
    for (s, r) in states.iter().zip(results) {
        let q = to_q(&arr(&s["q"]));
        let v = to_v(&arr(&s["v"]));
        let a = to_v(&arr(&s["a"]));
        let tau = to_v(&arr(&s["tau"]));
        let t = rnea(&model, &mut data, &q, &v, &a).clone();
        for (k, want) in arr(&r["rnea"]).iter().enumerate() {
            close("rnea", t[vmap[k]], *want);
        }
        let gq = gravity(&model, &mut data, &q).clone();
        for (k, want) in arr(&r["gravity"]).iter().enumerate() {
            close("gravity", gq[vmap[k]], *want);
        }
        let qdd = aba(&model, &mut data, &q, &v, &tau, None).clone();
        for (k, want) in arr(&r["aba"]).iter().enumerate() {
            close("aba", qdd[vmap[k]], *want);
        }
        let h = crba(&model, &mut data, &q).clone();
        for (i, row) in mat(&r["mass_matrix"]).iter().enumerate() {
            for (k, want) in row.iter().enumerate() {
                close("mass matrix", h[(vmap[i], vmap[k])], *want);
            }
        }
        let com = center_of_mass(&model, &mut data, &q);
        close("mass", data.mass, r["mass_moving"].as_f64().unwrap());
        for (k, want) in arr(&r["com_moving"]).iter().enumerate() {
            close("com", com[k], *want);
        }
        compute_joint_jacobians(&model, &mut data, &q);
        update_frame_placements(&model, &mut data);
        let frames = r["frames"].as_object().unwrap();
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
