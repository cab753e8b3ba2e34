//! Per-cycle cost of the solvers at the sizes of the 21-DOF robot: LCPs of size 6 (one 6D task),
//! 18 (head and both hands, the top level of section VI-B) and 21 (joint space), and a QP of 30
//! variables with 6 equality and 40 inequality rows (eq. 6 with contact wrenches under eq. 10),
//! plus the largest sizes the controller is specified for. Fixed seeded inputs.
//!
//! Run: `cargo bench -p gid-solve --bench solvers`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use gid_solve::{BoxLcp, DenseQp, LcpProblem, LcpSettings, QpProblem, QpSettings};
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;

/// SplitMix64, for reproducible inputs.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.uniform(-1.0, 1.0))
    }
    fn vector(&mut self, n: usize, s: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(-s, s))
    }
    fn spd(&mut self, n: usize) -> DMatrix<f64> {
        let m = self.matrix(n, n);
        let mut a = &m * m.transpose() / n as f64;
        for i in 0..n {
            a[(i, i)] += 0.2;
        }
        (&a + a.transpose()) * 0.5
    }
}

fn lcp(c: &mut Criterion) {
    let mut group = c.benchmark_group("lcp");
    let mut rng = Rng(1);
    for n in [6usize, 18, 21] {
        let a = rng.spd(n);
        let cv = rng.vector(n, 1.0);
        let xdd = rng.vector(n, 3.0);
        // Bounds that bind on about a third of the axes.
        let unconstrained = a.clone().cholesky().expect("SPD").solve(&(&xdd - &cv));
        let mut sorted: Vec<f64> = unconstrained.iter().map(|v| v.abs()).collect();
        sorted.sort_by(f64::total_cmp);
        let limit = sorted[2 * n / 3];
        let lower = DVector::from_element(n, -limit);
        let upper = DVector::from_element(n, limit);
        let free = LcpProblem::new(&a, &cv, &xdd);
        let bounded = LcpProblem::new(&a, &cv, &xdd).with_bounds(&lower, &upper);

        let mut solver = BoxLcp::new(40);
        let binding = {
            let sol = solver.solve(&bounded).expect("valid");
            assert!(sol.status.is_solved());
            sol.active
                .iter()
                .filter(|s| **s != gid_solve::ActiveBound::Free)
                .count()
        };
        assert!(binding > 0);

        group.bench_with_input(BenchmarkId::new("unbounded", n), &free, |b, p| {
            b.iter(|| black_box(solver.solve(black_box(p)).expect("valid").f[0]))
        });
        group.bench_with_input(BenchmarkId::new("bounded_warm", n), &bounded, |b, p| {
            b.iter(|| black_box(solver.solve(black_box(p)).expect("valid").f[0]))
        });
        let mut cold = BoxLcp::with_settings(
            40,
            LcpSettings {
                warm_start: false,
                ..LcpSettings::default()
            },
        )
        .expect("valid settings");
        group.bench_with_input(BenchmarkId::new("bounded_cold", n), &bounded, |b, p| {
            b.iter(|| black_box(cold.solve(black_box(p)).expect("valid").f[0]))
        });
    }
    group.finish();
}

fn qp(c: &mut Criterion) {
    let mut group = c.benchmark_group("qp");
    let mut rng = Rng(2);
    for (n, meq, min) in [(30usize, 6usize, 40usize), (60, 12, 120)] {
        let g = rng.spd(n);
        let a = rng.vector(n, 5.0);
        let x0 = rng.vector(n, 1.0);
        let c_eq = rng.matrix(meq, n);
        let d_eq = &c_eq * &x0;
        let c_in = rng.matrix(min, n);
        let d_in = &c_in * &x0 - DVector::from_fn(min, |_, _| rng.uniform(0.0, 0.3));
        let problem = QpProblem::new(&g, &a)
            .with_equalities(&c_eq, &d_eq)
            .with_inequalities(&c_in, &d_in);
        let mut solver = DenseQp::new(60, 12, 120);
        let active = {
            let sol = solver.solve(&problem).expect("valid");
            assert_eq!(sol.status, gid_solve::QpStatus::Solved);
            sol.active_inequalities.len()
        };
        // Warm: the same problem again, as in a control loop whose active set persists.
        let id = format!("n{n}_eq{meq}_in{min}_active{active}");
        group.bench_function(BenchmarkId::new("warm", &id), |b| {
            b.iter(|| black_box(solver.solve(black_box(&problem)).expect("valid").objective))
        });
        let mut cold = DenseQp::with_settings(
            60,
            12,
            120,
            QpSettings {
                warm_start: false,
                ..QpSettings::default()
            },
        )
        .expect("valid settings");
        group.bench_function(BenchmarkId::new("cold", &id), |b| {
            b.iter(|| black_box(cold.solve(black_box(&problem)).expect("valid").objective))
        });
    }
    group.finish();
}

criterion_group!(benches, lcp, qp);
criterion_main!(benches);
