//! The static compliance a scenario's task set gives the robot, predicted from the controller
//! alone: where the body comes to rest under each of the scenario's events held constant.
//!
//! ```text
//! cargo run --release -p gid-loop --example compliance -- scenarios/interaction.toml
//! ```
//!
//! At rest (`q̇ = 0`) the plant is in equilibrium where the controller's torques, gravity and the
//! event balance: `τ(q) − g(q) + Jᵀ w = 0`. Linearised about the initial posture `q₀` (where
//! `τ(q₀) = g(q₀)`), the displacement is `δq = K⁻¹ Jᵀ w` with the closed loop's static
//! stiffness `K = −∂(τ − g)/∂q`, here by central differences of [`Controller::compute`] on the
//! controller's own model (friction, integrals and the plant's compliances left out; each is
//! a separate question). For every event the tool prints the displacement of the base and of
//! every frame the scenario's checks read, along the event's direction and in all, and the
//! band that the stiction of the non-IJU drives leaves (the displacement their breakaway torque
//! alone would hold).
//!
//! [`Controller::compute`]: gid_control::Controller::compute

use std::process::ExitCode;

use gid_loop::scenario::{self, Scenario};
use gid_rbd::{frame_jacobian, integrate, Data, ReferenceFrame};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let joints = args.iter().any(|a| a == "--joints");
    let Some(path) = args.iter().find(|a| !a.starts_with("--")) else {
        eprintln!("usage: compliance SCENARIO.toml [--joints]");
        return ExitCode::from(2);
    };
    match run(path, joints) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("compliance: {e}");
            ExitCode::from(2)
        }
    }
}

/// `joints`: also print each joint's static displacement under each event (linear and
/// nonlinear), to see which joints carry a coupling.
fn run(path: &str, joints: bool) -> Result<(), Box<dyn std::error::Error>> {
    let sc = Scenario::from_file(path)?;
    let scenario::Start {
        robot,
        mut ctrl,
        q0,
        ..
    } = scenario::build_controller(&sc)?;
    let model = ctrl.model().clone();
    let nv = model.nv;
    let zero = vec![0.0; nv];
    let mut data = Data::new(&model);

    // f(q) = τ(q, 0) − g(q): the torque the controller adds to gravity compensation.
    let mut gdata = Data::new(&model);
    let mut f = |q: &[f64]| -> Result<DVector<f64>, Box<dyn std::error::Error>> {
        let tau = ctrl.compute(q, &zero)?.tau.clone();
        let g = gid_rbd::gravity(&model, &mut gdata, q).clone();
        Ok(tau - g)
    };
    let f0 = f(&q0)?;
    let k = stiffness(&model, &q0, &mut f)?;
    let sym = (&k - k.transpose()).norm() / k.norm();
    println!(
        "{}: nv {nv}, |τ(q₀) − g(q₀)| = {:.2e}, static stiffness asymmetry {:.2}",
        sc.dir.join(&sc.robot).display(),
        f0.norm(),
        sym
    );
    let kinv = k
        .clone()
        .try_inverse()
        .ok_or("the static stiffness is singular: some motion is held by nothing")?;

    // Frames read by the checks, and the base.
    let mut frames: Vec<String> = vec![model.body_names[1.min(model.body_names.len() - 1)].clone()];
    for c in sc.checks.values().chain(sc.metrics.values()) {
        if let Some(l) = c.link(&sc.events) {
            if !frames.iter().any(|f| f == l) {
                frames.push(l.to_string());
            }
        }
    }
    gid_rbd::compute_joint_jacobians(&model, &mut data, &q0);
    gid_rbd::update_frame_placements(&model, &mut data);
    let jac = |data: &Data, name: &str| -> Result<Matrix6xX<f64>, String> {
        let id = model
            .frame_id(name)
            .ok_or_else(|| format!("no frame '{name}' in the controller's model"))?;
        let mut j = Matrix6xX::zeros(nv);
        frame_jacobian(&model, data, id, ReferenceFrame::LocalWorldAligned, &mut j);
        Ok(j)
    };

    // Each frame's mobility: the diagonal of J H⁻¹ Jᵀ (world-aligned rows [rx ry rz x y z]), the
    // inverse of the apparent inertia a task row alone sees. A row of gain k (per unit
    // inertia, eq. 4) under a force on it alone holds with the stiffness k / mobility.
    gid_rbd::crba(&model, &mut data, &q0);
    let mut hfull = data.mass_matrix.clone();
    for r in 0..nv {
        for c in 0..r {
            hfull[(c, r)] = hfull[(r, c)];
        }
    }
    let hinv = hfull
        .try_inverse()
        .ok_or("the controller's mass matrix is singular")?;
    gid_rbd::compute_joint_jacobians(&model, &mut data, &q0);
    gid_rbd::update_frame_placements(&model, &mut data);
    println!("mobility diag(J H⁻¹ Jᵀ), rows [rx ry rz] 1/(kg m²), [x y z] 1/kg:");
    for fname in &frames {
        let jf = jac(&data, fname)?;
        let m = &jf * &hinv * jf.transpose();
        let d: Vec<String> = (0..6).map(|i| format!("{:8.3}", m[(i, i)])).collect();
        println!("  {fname:<14} {}", d.join(" "));
    }
    // Pairs of frames: the mobility of their relative position `p_a − p_b` and of their
    // midpoint `(p_a + p_b) / 2` (the rows of a points task with weights (1, −1), (½, ½)).
    println!("pairs: mobility of p_a − p_b and (p_a + p_b) / 2, rows [x y z] 1/kg:");
    for (i, a) in frames.iter().enumerate() {
        for b in &frames[i + 1..] {
            let (ja, jb) = (jac(&data, a)?, jac(&data, b)?);
            let rel = (&ja - &jb).fixed_rows::<3>(3).into_owned();
            let mean = ((&ja + &jb) * 0.5).fixed_rows::<3>(3).into_owned();
            let mr = &rel * &hinv * rel.transpose();
            let mm = &mean * &hinv * mean.transpose();
            let d: Vec<String> = (0..3)
                .map(|k| format!("{:8.3}", mr[(k, k)]))
                .chain((0..3).map(|k| format!("{:8.3}", mm[(k, k)])))
                .collect();
            println!("  {:<24} {}", format!("{a} / {b}"), d.join(" "));
        }
    }
    // Stiffness blocks: rows scaled together by their block M of J H⁻¹ Jᵀ respond to their
    // spring-dampers as the body's true dynamics does, with the block's inertia Λ_B = M⁻¹; a
    // row's inertia with the block's other rows held is (Λ_B)_rr (at least 1 / m_rr), and its
    // critical damping 2 √(K (Λ_B)_rr).
    let mut blocks: Vec<&str> = Vec::new();
    for t in &sc.controller.tasks {
        if let Some(b) = t.stiffness_block.as_deref() {
            if !blocks.contains(&b) {
                blocks.push(b);
            }
        }
    }
    for block in blocks {
        let mut rows: Vec<(String, nalgebra::RowDVector<f64>, f64)> = Vec::new();
        for t in sc.controller.tasks.iter() {
            if t.stiffness_block.as_deref() != Some(block) {
                continue;
            }
            let (first, terms): (usize, Vec<(String, f64)>) = match (t.space.as_str(), &t.points) {
                ("points", Some(p)) => (3, p.iter().map(|p| (p.frame.clone(), p.weight)).collect()),
                ("position", _) => (3, vec![(t.frame.clone().unwrap_or_default(), 1.0)]),
                ("orientation", _) => (0, vec![(t.frame.clone().unwrap_or_default(), 1.0)]),
                ("joints", _) => {
                    // One row per DOF of each joint named ("body": every joint but the first, the root).
                    let joints: Vec<&gid_rbd::Joint> = match &t.joints {
                        Some(gid_control::spec::JointsSpec::Names(n)) => model
                            .joints
                            .iter()
                            .filter(|j| n.contains(&j.name))
                            .collect(),
                        _ => model
                            .joints
                            .iter()
                            .filter(|j| j.v_index != model.joints[0].v_index)
                            .collect(),
                    };
                    let k: Vec<f64> = match &t.stiffness {
                        Some(gid_control::PerAxis::Uniform(x)) => vec![*x; nv],
                        Some(gid_control::PerAxis::Each(v)) => v.clone(),
                        None => Vec::new(),
                    };
                    let mut i = 0;
                    for j in joints {
                        for d in 0..j.nv() {
                            let mut row = nalgebra::RowDVector::zeros(nv);
                            row[j.v_index + d] = 1.0;
                            let kk = k.get(i).copied().unwrap_or(0.0);
                            rows.push((format!("{} {}", t.name, j.name), row, kk));
                            i += 1;
                        }
                    }
                    continue;
                }
                (other, _) => {
                    println!(
                        "  (block '{block}': task '{}' in space '{other}' not shown)",
                        t.name
                    );
                    continue;
                }
            };
            let dim = 3;
            let select: Vec<usize> = t.select.clone().unwrap_or_else(|| (0..dim).collect());
            let k: Vec<f64> = match &t.stiffness {
                Some(gid_control::PerAxis::Uniform(x)) => vec![*x; dim],
                Some(gid_control::PerAxis::Each(v)) => v.clone(),
                None => Vec::new(),
            };
            for &s in &select {
                let mut row = nalgebra::RowDVector::zeros(nv);
                for (frame, w) in &terms {
                    row += jac(&data, frame)?.row(first + s) * *w;
                }
                let axis = if first == 0 {
                    ["rx", "ry", "rz"]
                } else {
                    ["x", "y", "z"]
                }[s];
                rows.push((
                    format!("{} {axis}", t.name),
                    row,
                    k.get(s).copied().unwrap_or(0.0),
                ));
            }
        }
        let jb = DMatrix::from_rows(&rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>());
        let minv = &jb * &hinv * jb.transpose();
        let Some(lam) = minv.clone().try_inverse() else {
            println!("block '{block}': its rows are dependent at q₀ (no held inertia)");
            continue;
        };
        println!("block '{block}': per row 1/m_rr, (Λ_B)_rr [kg or kg m²], critical damping 2 √(K (Λ_B)_rr):");
        for (i, (name, _, k)) in rows.iter().enumerate() {
            println!(
                "  {name:<24} {:9.4} {:9.4} {:9.3}",
                1.0 / minv[(i, i)],
                lam[(i, i)],
                2.0 * (k * lam[(i, i)]).sqrt()
            );
        }
    }
    for (name, e) in &sc.events {
        // The event's generalized force at q₀: Jᵀ [m + p × f; f] for a wrench at a point.
        let id = model
            .frame_id(&e.link)
            .ok_or_else(|| format!("events.{name}: no frame '{}'", e.link))?;
        let fr = &model.frames[id];
        let at = fr
            .placement
            .compose(&gid_rbd::Se3::from_translation(Vector3::from(e.point)));
        let mut j = Matrix6xX::zeros(nv);
        gid_rbd::body_point_jacobian(
            &model,
            &data,
            fr.body,
            &at,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        );
        let (force, torque) = if e.stiffness != 0.0 {
            // A spring: its force at the offset it starts with.
            (Vector3::from(e.offset) * e.stiffness, Vector3::zeros())
        } else {
            (Vector3::from(e.force), Vector3::from(e.torque))
        };
        let mut w = DVector::zeros(6);
        w.fixed_rows_mut::<3>(0).copy_from(&torque);
        w.fixed_rows_mut::<3>(3).copy_from(&force);
        let tau_ext = j.transpose() * &w;
        let dq = &kinv * &tau_ext;
        // The nonlinear equilibrium of g(q) = f(q) + J(q)ᵀ w = 0: Newton's method with the
        // stiffness −∂g/∂q by central differences at each iterate (K(q₀) alone, chord
        // iterations, diverged under some task sets) and a step halved until |g| decreases.
        let mut g = |q: &[f64]| -> Result<DVector<f64>, Box<dyn std::error::Error>> {
            let mut d2 = Data::new(&model);
            gid_rbd::compute_joint_jacobians(&model, &mut d2, q);
            gid_rbd::update_frame_placements(&model, &mut d2);
            let mut jn = Matrix6xX::zeros(nv);
            gid_rbd::body_point_jacobian(
                &model,
                &d2,
                fr.body,
                &at,
                ReferenceFrame::LocalWorldAligned,
                &mut jn,
            );
            Ok(f(q)? + jn.transpose() * &w)
        };
        let mut qn = q0.clone();
        let mut r = g(&qn)?;
        let mut res = r.norm();
        for _ in 0..50 {
            if res < 1e-9 {
                break;
            }
            let kn = stiffness(&model, &qn, &mut g)?;
            let Some(step) = kn.lu().solve(&r) else {
                break;
            };
            let mut alpha = 1.0;
            let mut accepted = false;
            while alpha > 1e-3 {
                let mut next = qn.clone();
                integrate(&model, &qn, (&step * alpha).as_slice(), &mut next);
                let rn = g(&next)?;
                if rn.norm() < res {
                    (qn, r, res) = (next, rn.clone(), rn.norm());
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        if joints {
            // What the event alone does to each frame's rows at q₀: D = J H⁻¹ τ_e, and D / m,
            // the acceleration per unit mobility (a row of the top level holds D / (m K) per
            // row when its gains are per-row scaled).
            println!("  event '{name}': row accelerations D = J H⁻¹ τ_e and D / m at q₀:");
            let acc = &hinv * &tau_ext;
            for fname in &frames {
                let jf = jac(&data, fname)?;
                let d = &jf * &acc;
                let m = &jf * &hinv * jf.transpose();
                let row = |k: usize| {
                    if m[(k, k)] > 1e-9 {
                        format!("{:+8.2}/{:+8.2}", d[k], d[k] / m[(k, k)])
                    } else {
                        format!("{:+8.2}/       -", d[k])
                    }
                };
                let cells: Vec<String> = (0..6).map(row).collect();
                println!("    {fname:<14} {}", cells.join(" "));
            }
            println!("  event '{name}': joint displacements, linear / nonlinear:");
            for jt in &model.joints {
                if jt.kind.nv() != 1 || jt.kind.nq() != 1 {
                    continue;
                }
                println!(
                    "    {:<20} {:+8.4} / {:+8.4}",
                    jt.name,
                    dq[jt.v_index],
                    qn[jt.q_index] - q0[jt.q_index]
                );
            }
        }
        let dir = e.direction();
        let axis = e.axis();
        println!(
            "\nevent '{name}' on {}: force {:?} N, torque {:?} N m",
            e.link, e.force, e.torque
        );
        for fname in &frames {
            let jf = jac(&data, fname)?;
            let d = &jf * &dq;
            let mut dn = Data::new(&model);
            gid_rbd::compute_joint_jacobians(&model, &mut dn, &qn);
            gid_rbd::update_frame_placements(&model, &mut dn);
            let fid = model.frame_id(fname).ok_or("no frame")?;
            let p0 = data.o_m_f[fid].trans;
            let p1 = dn.o_m_f[fid].trans;
            println!(
                "    nonlinear (residual {res:.1e}): {fname} moves {:+.2} {:+.2} {:+.2} mm",
                (p1 - p0)[0] * 1e3,
                (p1 - p0)[1] * 1e3,
                (p1 - p0)[2] * 1e3
            );
            let ang = Vector3::new(d[0], d[1], d[2]);
            let lin = Vector3::new(d[3], d[4], d[5]);
            let along = dir.map(|u| lin.dot(&u));
            let about = axis.map(|a| ang.dot(&a).to_degrees());
            println!(
                "  {fname:<14} moves {:7.2} mm{}, turns {:6.2} deg{}",
                lin.norm() * 1e3,
                along.map_or(String::new(), |a| format!(
                    " ({:+.2} mm along the event)",
                    a * 1e3
                )),
                ang.norm().to_degrees(),
                about.map_or(String::new(), |a| format!(" ({a:+.2} deg about its axis)")),
            );
        }
    }

    // The stiction band: what the breakaway torque of each drive without an IJU holds alone.
    println!(
        "\nstiction band (breakaway torque of each non-IJU drive held against the controller):"
    );
    for (jname, entry) in &robot.joints {
        if entry.iju {
            continue;
        }
        let Some(class) = robot.actuators.get(&entry.actuator) else {
            continue;
        };
        let breakaway = 1.5 * class.coulomb_friction; // gid-sim: static = 1.5 × Coulomb
        let mut tau = DVector::zeros(nv);
        if let Some(w) = robot.wheels() {
            // A wheel's torque acts on the base joint through eq. 9's transpose.
            if *jname == w.left_joint || *jname == w.right_joint {
                let side = if *jname == w.left_joint { -1.0 } else { 1.0 };
                tau[0] = side * breakaway * w.half_track / w.radius; // m_z
                tau[1] = breakaway / w.radius; // f_x
            } else if let Some(j) = model.joint_id(jname) {
                tau[model.joints[j].v_index] = breakaway;
            }
        } else if let Some(j) = model.joint_id(jname) {
            tau[model.joints[j].v_index] = breakaway;
        }
        let dq = &kinv * &tau;
        let base = jac(&data, &frames[0])?;
        let d = &base * &dq;
        println!(
            "  {jname:<16} {breakaway:5.2} N m: base {:6.2} mm, {:5.2} deg",
            Vector3::new(d[3], d[4], d[5]).norm() * 1e3,
            Vector3::new(d[0], d[1], d[2]).norm().to_degrees()
        );
    }
    Ok(())
}

/// `−∂f/∂q` at `q` by central differences (steps of 1e-6 along each velocity coordinate).
fn stiffness<F>(
    model: &gid_rbd::Model,
    q: &[f64],
    f: &mut F,
) -> Result<DMatrix<f64>, Box<dyn std::error::Error>>
where
    F: FnMut(&[f64]) -> Result<DVector<f64>, Box<dyn std::error::Error>>,
{
    let (nv, h) = (model.nv, 1e-6);
    let mut k = DMatrix::zeros(nv, nv);
    let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
    for j in 0..nv {
        let mut dv = vec![0.0; nv];
        dv[j] = h;
        integrate(model, q, &dv, &mut qp);
        dv[j] = -h;
        integrate(model, q, &dv, &mut qm);
        let col = (f(&qp)? - f(&qm)?) / (2.0 * h);
        k.set_column(j, &(-col));
    }
    Ok(k)
}
