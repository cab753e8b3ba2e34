//! `BoxLcp::solve` and `DenseQp::solve` never touch the heap once the solvers are built.
//!
//! A global allocator wraps the system one and counts every allocation and reallocation of the
//! counting thread (gid-rbd's tests/common/counting_alloc.rs). All problem data is built before
//! counting; inside the counted regions there are only `solve` calls and reads of their borrowed
//! answers, over every code path: cold and warm starts, binding bounds, the primal fallback on a
//! rank-deficient matrix, regularization, NotConvex, iteration limit, input errors; for the QP,
//! equalities, inequalities with drops, warm start, infeasibility, semidefinite and indefinite
//! `G`.

mod common;
#[path = "../../rbd/tests/common/counting_alloc.rs"]
mod counting_alloc;

use common::Rng;
use counting_alloc::{assert_counter_counts, count};
use gid_solve::{BoxLcp, DenseQp, LcpProblem, LcpSettings, QpProblem, QpSettings};
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

struct LcpCase {
    a: DMatrix<f64>,
    c: DVector<f64>,
    xdd: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
}

struct QpCase {
    g: DMatrix<f64>,
    a: DVector<f64>,
    c_eq: DMatrix<f64>,
    d_eq: DVector<f64>,
    c_in: DMatrix<f64>,
    d_in: DVector<f64>,
}

#[test]
fn solve_does_not_allocate() {
    let mut rng = Rng::new(31);

    // ---- LCP cases, all built up front.
    let mut lcp_cases = Vec::new();
    for &n in &[21usize, 18, 6, 40, 1] {
        let a = rng.spd(n);
        lcp_cases.push(LcpCase {
            c: rng.vector(n, 1.0),
            xdd: rng.vector(n, 3.0),
            lower: DVector::from_element(n, -0.4),
            upper: DVector::from_element(n, 0.4),
            a,
        });
    }
    // Rank-deficient, with a right-hand side that drives many forces to their bounds (this
    // seed exercises the primal fallback and the regularization).
    for _ in 0..10 {
        let n = 27;
        lcp_cases.push(LcpCase {
            a: rng.psd(n, 3),
            c: DVector::zeros(n),
            xdd: rng.vector(n, 1.0),
            lower: DVector::from_fn(n, |_, _| -rng.uniform(0.0, 1.0)),
            upper: DVector::from_fn(n, |_, _| rng.uniform(0.0, 1.0)),
        });
    }
    // Redundant rows without bounds: stays regularized.
    lcp_cases.push(LcpCase {
        a: dmatrix![1.0, 1.0; 1.0, 1.0],
        c: dvector![0.0, 0.0],
        xdd: dvector![1.0, 1.0],
        lower: DVector::from_element(2, f64::NEG_INFINITY),
        upper: DVector::from_element(2, f64::INFINITY),
    });
    // Indefinite.
    lcp_cases.push(LcpCase {
        a: dmatrix![1.0, 0.0; 0.0, -1.0],
        c: dvector![0.0, 0.0],
        xdd: dvector![1.0, 1.0],
        lower: dvector![-1.0, -1.0],
        upper: dvector![1.0, 1.0],
    });
    let bad_xdd = dvector![f64::NAN, 0.0];
    let wrong_len = dvector![0.0, 0.0, 0.0];

    let mut lcp = BoxLcp::new(40);
    let mut lcp_limited = BoxLcp::with_settings(
        40,
        LcpSettings {
            max_iterations: 2,
            ..LcpSettings::default()
        },
    )
    .expect("valid settings");

    // ---- QP cases.
    let mut qp_cases = Vec::new();
    for &(n, meq, min) in &[
        (30usize, 6usize, 40usize),
        (60, 12, 120),
        (5, 0, 8),
        (12, 3, 0),
    ] {
        let g = rng.spd(n);
        let x0 = rng.vector(n, 1.0);
        let c_eq = rng.matrix(meq, n);
        let d_eq = &c_eq * &x0;
        let c_in = rng.matrix(min, n);
        let d_in = &c_in * &x0 - DVector::from_fn(min, |_, _| rng.uniform(0.0, 0.3));
        qp_cases.push(QpCase {
            a: rng.vector(n, 5.0),
            g,
            c_eq,
            d_eq,
            c_in,
            d_in,
        });
    }
    // Infeasible, semidefinite, indefinite.
    qp_cases.push(QpCase {
        g: dmatrix![1.0],
        a: dvector![0.0],
        c_eq: DMatrix::zeros(0, 1),
        d_eq: DVector::zeros(0),
        c_in: dmatrix![1.0; -1.0],
        d_in: dvector![1.0, 0.0],
    });
    qp_cases.push(QpCase {
        g: dmatrix![1.0, 0.0; 0.0, 0.0],
        a: dvector![0.0, 1.0],
        c_eq: DMatrix::zeros(0, 2),
        d_eq: DVector::zeros(0),
        c_in: dmatrix![0.0, -1.0],
        d_in: dvector![-3.0],
    });
    qp_cases.push(QpCase {
        g: dmatrix![1.0, 0.0; 0.0, -1.0],
        a: dvector![0.0, 0.0],
        c_eq: DMatrix::zeros(0, 2),
        d_eq: DVector::zeros(0),
        c_in: DMatrix::zeros(0, 2),
        d_in: DVector::zeros(0),
    });
    let mut qp = DenseQp::new(60, 12, 120);
    let mut qp_limited = DenseQp::with_settings(
        60,
        12,
        120,
        QpSettings {
            max_iterations: 3,
            ..QpSettings::default()
        },
    )
    .expect("valid settings");

    // The counter sees allocations (else the zero below would prove nothing).
    assert_counter_counts();

    // ---- Counted region.
    let mut checksum = 0.0;
    let mut statuses = [0usize; 8];
    let counted = count(|| {
        for _round in 0..3 {
            for case in &lcp_cases {
                let problem = LcpProblem::new(&case.a, &case.c, &case.xdd)
                    .with_bounds(&case.lower, &case.upper);
                for solver in [&mut lcp, &mut lcp_limited] {
                    let sol = solver.solve(&problem).expect("valid");
                    checksum += sol.f.sum() + sol.w.sum() + sol.iterations as f64;
                    statuses[match sol.status {
                        gid_solve::LcpStatus::Solved => 0,
                        gid_solve::LcpStatus::SolvedRegularized { .. } => 1,
                        gid_solve::LcpStatus::MaxIterations => 2,
                        gid_solve::LcpStatus::NotConvex | gid_solve::LcpStatus::NumericalError => 3,
                    }] += 1;
                }
            }
            lcp.reset_warm_start();
            let a2 = &lcp_cases[lcp_cases.len() - 1].a;
            let c2 = &lcp_cases[lcp_cases.len() - 1].c;
            assert!(lcp.solve(&LcpProblem::new(a2, c2, &bad_xdd)).is_err());
            assert!(lcp.solve(&LcpProblem::new(a2, c2, &wrong_len)).is_err());

            for case in &qp_cases {
                let problem = QpProblem::new(&case.g, &case.a)
                    .with_equalities(&case.c_eq, &case.d_eq)
                    .with_inequalities(&case.c_in, &case.d_in);
                // `qp` twice in a row: the second solve takes the warm-start path.
                for k in 0..3 {
                    let solver = if k == 1 { &mut qp_limited } else { &mut qp };
                    let sol = solver.solve(&problem).expect("valid");
                    checksum += sol.x.sum() + sol.objective + sol.lambda_in.sum();
                    statuses[4 + match sol.status {
                        gid_solve::QpStatus::Solved => 0,
                        gid_solve::QpStatus::Infeasible => 1,
                        gid_solve::QpStatus::MaxIterations => 2,
                        _ => 3,
                    }] += 1;
                }
            }
            let case = &qp_cases[0];
            assert!(qp
                .solve(&QpProblem::new(&case.g, &case.a).with_inequalities(&case.c_eq, &case.d_in))
                .is_err());
        }
    });

    assert!(checksum.is_finite());
    assert_eq!(counted, 0, "solve() allocated {counted} times");
    // Every outcome was exercised inside the counted region.
    assert!(
        statuses.iter().all(|&k| k > 0),
        "outcomes seen: {statuses:?}"
    );
}
