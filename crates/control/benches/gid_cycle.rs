//! One whole GID cycle of the 21-DOF robot with the section VI-B task set (head and both hands
//! 6D impedance on top, weak joint-space position below, gravity compensation lowest), from the
//! sensed state to joint and wheel torques. Also prints the time split measured by the
//! controller's own stage timers, averaged over the run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gid_control::robot::Robot;
use gid_rbd::Rng;

fn robot() -> Robot {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    Robot::load_default(root).expect("robots/mobile21.urdf + .toml")
}

fn bench(c: &mut Criterion) {
    let robot = robot();
    let q0 = robot.reaching_posture();
    let (mut ctrl, _tasks) = robot.interaction_controller(&q0).unwrap();
    let nv = robot.model.nv;
    // Seeded states near the reaching posture: the hands and head off their targets, moving.
    let mut rng = Rng::new(42);
    let states: Vec<(Vec<f64>, Vec<f64>)> = (0..64)
        .map(|_| {
            let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
            (q, rng.vector(nv, -0.3, 0.3))
        })
        .collect();
    let mut k = 0;
    c.bench_function("gid_cycle/mobile21_interaction", |b| {
        b.iter(|| {
            let (q, v) = &states[k % states.len()];
            k += 1;
            let out = ctrl.compute(black_box(q), black_box(v)).unwrap();
            black_box(out.tau[0]);
        })
    });

    // Time split, from the controller's own stage timers.
    let n = 20_000;
    let mut sum = [0u64; 5];
    let mut levels = [0u64; 3];
    for i in 0..n {
        let (q, v) = &states[i % states.len()];
        let out = ctrl.compute(q, v).unwrap();
        let t = &out.report.timings;
        for (s, x) in sum.iter_mut().zip([
            t.kinematics_ns,
            t.dynamics_ns,
            t.levels_ns,
            t.real_force_ns,
            t.total_ns,
        ]) {
            *s += x;
        }
        for (l, r) in levels.iter_mut().zip(&out.report.levels) {
            *l += r.time_ns;
        }
    }
    let us = |x: u64| x as f64 / n as f64 / 1000.0;
    println!(
        "time split (mean µs): kinematics+Jacobians {:.2}, dynamics (CRBA, LTDL, RNEA) {:.2}, levels {:.2} [{}], real force + limits + wheels {:.2}, total {:.2}",
        us(sum[0]),
        us(sum[1]),
        us(sum[2]),
        levels
            .iter()
            .zip(&ctrl.output().report.levels)
            .map(|(t, r)| format!("level {} ({} rows): {:.2}", r.level, r.rows, us(*t)))
            .collect::<Vec<_>>()
            .join(", "),
        us(sum[3]),
        us(sum[4]),
    );
    let rep = &ctrl.output().report;
    println!(
        "last cycle: status {:?}, dependent rows per level {:?}, LCP iterations {:?}",
        rep.status,
        rep.levels
            .iter()
            .map(|l| l.dependent_rows)
            .collect::<Vec<_>>(),
        rep.levels.iter().map(|l| l.iterations).collect::<Vec<_>>()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
