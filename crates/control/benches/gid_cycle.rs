//! One whole GID cycle of the 21-DOF robot with the section VI-B task set (head and both hands
//! 6D impedance on top, weak joint-space position below, gravity compensation lowest), from the
//! sensed state to joint and wheel torques, on 64 seeded states near the reaching posture.
//!
//! - `gid_cycle/mobile21_interaction`: default settings (each level first solved directly,
//!   the box LCP only when a bound binds);
//! - `gid_cycle/mobile21_interaction_always_lcp`: every level through the box LCP.
//!
//! - `gid_cycle/mobile21_rnea`, `gid_cycle/mobile21_crba`: RNEA and CRBA of the controller's
//!   own model on the same states (the yardstick of issue 16: cycle ≤ 3 × (RNEA + CRBA)).
//!
//! Then prints the time split measured by the controller's own stage timers, and the cycle's
//! ratio to RNEA + CRBA from medians of interleaved batches (robust to a shared machine: all
//! three are timed in the same seconds).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gid_control::robot::{InteractionGains, Robot};
use gid_control::{Controller, Settings};
use std::time::Instant;

use gid_rbd::{crba, rnea, Data, Rng};

fn controller(robot: &Robot, q0: &[f64], always_lcp: bool) -> Controller {
    let (mut b, _) = robot.interaction_builder(&InteractionGains::default());
    b.settings(Settings {
        always_lcp,
        ..Settings::default()
    });
    let mut c = b.build().unwrap();
    c.set_targets_from_state(q0).unwrap();
    c
}

fn bench(c: &mut Criterion) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let robot = Robot::load_default(root).expect("robots/mobile21.urdf + .toml");
    let q0 = robot.reaching_posture();
    let nv = robot.model.nv;
    // Seeded states near the reaching posture: head and hands off their targets, moving.
    let mut rng = Rng::new(42);
    let states: Vec<(Vec<f64>, Vec<f64>)> = (0..64)
        .map(|_| {
            let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
            (q, rng.vector(nv, -0.3, 0.3))
        })
        .collect();
    for (name, always) in [
        ("gid_cycle/mobile21_interaction", false),
        ("gid_cycle/mobile21_interaction_always_lcp", true),
    ] {
        let mut ctrl = controller(&robot, &q0, always);
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                let (q, v) = &states[k % states.len()];
                k += 1;
                let out = ctrl.compute(black_box(q), black_box(v)).unwrap();
                black_box(out.tau[0]);
            })
        });
        split(name, &mut ctrl, &states);
        ratio(name, &mut ctrl, &states);
    }
    let model = robot.model.clone();
    let mut data = Data::new(&model);
    let acc: Vec<Vec<f64>> = (0..states.len())
        .map(|_| rng.vector(nv, -1.0, 1.0))
        .collect();
    let mut k = 0;
    c.bench_function("gid_cycle/mobile21_rnea", |b| {
        b.iter(|| {
            let (q, v) = &states[k % states.len()];
            let a = &acc[k % states.len()];
            k += 1;
            black_box(rnea(&model, &mut data, black_box(q), black_box(v), black_box(a))[0]);
        })
    });
    c.bench_function("gid_cycle/mobile21_crba", |b| {
        b.iter(|| {
            let (q, _) = &states[k % states.len()];
            k += 1;
            black_box(crba(&model, &mut data, black_box(q))[(0, 0)]);
        })
    });
}

/// Median per-call times of the cycle, RNEA and CRBA of the controller's model, each call
/// timed alone and the three interleaved state by state (so that a busy machine slows all
/// three alike and a preemption spoils single samples, not the medians), and the cycle's ratio
/// to RNEA + CRBA.
fn ratio(name: &str, ctrl: &mut Controller, states: &[(Vec<f64>, Vec<f64>)]) {
    let model = ctrl.model().clone();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(7);
    let acc: Vec<Vec<f64>> = (0..states.len())
        .map(|_| rng.vector(model.nv, -1.0, 1.0))
        .collect();
    let rounds = 300;
    let mut t = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..rounds {
        for ((q, v), a) in states.iter().zip(&acc) {
            let t0 = Instant::now();
            black_box(ctrl.compute(black_box(q), black_box(v)).unwrap().tau[0]);
            let t1 = Instant::now();
            black_box(rnea(&model, &mut data, black_box(q), black_box(v), black_box(a))[0]);
            let t2 = Instant::now();
            black_box(crba(&model, &mut data, black_box(q))[(0, 0)]);
            let t3 = Instant::now();
            t[0].push((t1 - t0).as_nanos() as f64);
            t[1].push((t2 - t1).as_nanos() as f64);
            t[2].push((t3 - t2).as_nanos() as f64);
        }
    }
    let med = |x: &mut Vec<f64>| {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2] / 1000.0
    };
    let [mut a, mut b, mut c] = t;
    let (cy, rn, cr) = (med(&mut a), med(&mut b), med(&mut c));
    println!(
        "{name} interleaved per-call medians (µs): cycle {cy:.2} | RNEA {rn:.2} | CRBA {cr:.2} | cycle / (RNEA + CRBA) = {:.2}",
        cy / (rn + cr)
    );
}

/// Mean stage times over many cycles, from the controller's own timers.
fn split(name: &str, ctrl: &mut Controller, states: &[(Vec<f64>, Vec<f64>)]) {
    let n = 20_000;
    let mut sum = [0u64; 5];
    let mut levels = [0u64; 3];
    let mut lcp_cycles = [0usize; 3];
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
        for (l, r) in out.report.levels.iter().enumerate() {
            levels[l] += r.time_ns;
            lcp_cycles[l] += usize::from(r.iterations > 0);
        }
    }
    let us = |x: u64| x as f64 / n as f64 / 1000.0;
    let rep = &ctrl.output().report;
    let per_level: Vec<String> = rep
        .levels
        .iter()
        .enumerate()
        .map(|(l, r)| {
            format!(
                "level {} ({} rows, {} dependent, LCP in {:.0}% of cycles): {:.2}",
                r.level,
                r.rows,
                r.dependent_rows,
                100.0 * lcp_cycles[l] as f64 / n as f64,
                us(levels[l])
            )
        })
        .collect();
    println!(
        "{name} time split (mean µs over {n} cycles): kinematics + Jacobians + J̇q̇ {:.2} | dynamics (CRBA, LᵀDL, RNEA, τ₀) {:.2} | levels {:.2} [{}] | eq. 7 + limits + wheels {:.2} | total {:.2}",
        us(sum[0]),
        us(sum[1]),
        us(sum[2]),
        per_level.join("; "),
        us(sum[3]),
        us(sum[4]),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
