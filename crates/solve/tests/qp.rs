//! The dense QP of eq. 6: known answers, many random feasible problems compared with Clarabel
//! and checked against the KKT conditions directly, infeasible problems (a status, never NaN),
//! semidefinite and indefinite `G`, dependent rows, and input errors.

mod common;

use clarabel::solver::SolverStatus;
use common::{clarabel_qp, kkt, Rng};
use gid_solve::{DenseQp, QpProblem, QpSettings, QpStatus, Shape, SolveError};
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

/// Owned copy of an answer: (status, x, objective, λ_eq, λ_in, active inequalities).
struct Answer {
    status: QpStatus,
    x: DVector<f64>,
    objective: f64,
    lambda_eq: DVector<f64>,
    lambda_in: DVector<f64>,
    active: Vec<usize>,
    regularization: f64,
    iterations: usize,
}

fn run(
    qp: &mut DenseQp,
    g: &DMatrix<f64>,
    a: &DVector<f64>,
    c_eq: &DMatrix<f64>,
    d_eq: &DVector<f64>,
    c_in: &DMatrix<f64>,
    d_in: &DVector<f64>,
) -> Answer {
    let problem = QpProblem::new(g, a)
        .with_equalities(c_eq, d_eq)
        .with_inequalities(c_in, d_in);
    let sol = qp.solve(&problem).expect("valid input");
    Answer {
        status: sol.status,
        x: sol.x.clone_owned(),
        objective: sol.objective,
        lambda_eq: sol.lambda_eq.clone_owned(),
        lambda_in: sol.lambda_in.clone_owned(),
        active: sol.active_inequalities.to_vec(),
        regularization: sol.regularization,
        iterations: sol.iterations,
    }
}

fn no_rows(n: usize) -> (DMatrix<f64>, DVector<f64>) {
    (DMatrix::zeros(0, n), DVector::zeros(0))
}

fn all_finite(ans: &Answer) -> bool {
    ans.x.iter().all(|v| v.is_finite())
        && ans.objective.is_finite()
        && ans.lambda_eq.iter().all(|v| v.is_finite())
        && ans.lambda_in.iter().all(|v| v.is_finite())
}

/// No rows: the minimizer of `½ xᵀGx + aᵀx` solves `G x = −a`.
#[test]
fn unconstrained_minimum_solves_the_linear_system() {
    let g = dmatrix![4.0, 1.0; 1.0, 3.0];
    let a = dvector![1.0, 2.0];
    let mut qp = DenseQp::new(2, 0, 0);
    let sol = qp.solve(&QpProblem::new(&g, &a)).expect("valid");
    assert_eq!(sol.status, QpStatus::Solved);
    // G⁻¹ = [[3, −1], [−1, 4]] / 11, so x = −(1, 7)/11.
    assert!((sol.x[0] + 1.0 / 11.0).abs() < 1e-15 && (sol.x[1] + 7.0 / 11.0).abs() < 1e-15);
    // Small-integer data: a rounding or two.
    assert!((sol.objective - 0.5 * (-1.0 - 14.0) / 11.0).abs() < 1e-15);
    assert_eq!(sol.iterations, 0);
}

/// `min ½|x|²  s.t.  x₀ + x₁ = 1`: `x = (½, ½)`, and `x = λ (1, 1)` gives `λ = ½`.
#[test]
fn equality_constrained_projection() {
    let g = DMatrix::identity(2, 2);
    let a = dvector![0.0, 0.0];
    let c_eq = dmatrix![1.0, 1.0];
    let d_eq = dvector![1.0];
    let (c_in, d_in) = no_rows(2);
    let mut qp = DenseQp::new(2, 1, 0);
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::Solved);
    // Small-integer data, answers exact in binary: a rounding or two.
    assert!((ans.x[0] - 0.5).abs() < 1e-15 && (ans.x[1] - 0.5).abs() < 1e-15);
    assert!((ans.lambda_eq[0] - 0.5).abs() < 1e-15);
}

/// `min ½(x − 3)²  s.t.  x ≤ 1`: the bound binds, `x = 1`, and `x − 3 = −λ` gives `λ = 2`;
/// a second, slack row `x ≥ −5` stays inactive with `λ = 0`.
#[test]
fn one_binding_inequality_among_two() {
    let g = dmatrix![1.0];
    let a = dvector![-3.0];
    let (c_eq, d_eq) = no_rows(1);
    let c_in = dmatrix![-1.0; 1.0];
    let d_in = dvector![-1.0, -5.0];
    let mut qp = DenseQp::new(1, 0, 2);
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::Solved);
    // As above.
    assert!((ans.x[0] - 1.0).abs() < 1e-15);
    assert!((ans.lambda_in[0] - 2.0).abs() < 1e-15 && ans.lambda_in[1] == 0.0);
    assert_eq!(ans.active, [0]);
    assert!((ans.objective - (0.5 - 3.0)).abs() < 1e-15);
}

/// Two violated rows, one active at the end: `min ½|x − (2, 2)|²` s.t. `x₀ ≤ 1`, `x₀ + x₁ ≤ 1`.
/// Projecting onto `x₀ + x₁ = 1` gives `(½, ½)`, which also meets `x₀ ≤ 1`; `x − (2, 2) = −λ(1, 1)`
/// gives `λ = 1.5`.
#[test]
fn two_inequalities_one_active_at_the_end() {
    let g = DMatrix::identity(2, 2);
    let a = dvector![-2.0, -2.0];
    let (c_eq, d_eq) = no_rows(2);
    let c_in = dmatrix![-1.0, 0.0; -1.0, -1.0];
    let d_in = dvector![-1.0, -1.0];
    let mut qp = DenseQp::new(2, 0, 2);
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::Solved);
    // As above.
    assert!((ans.x[0] - 0.5).abs() < 1e-15 && (ans.x[1] - 0.5).abs() < 1e-15);
    assert_eq!(ans.active, [1]);
    assert!((ans.lambda_in[1] - 1.5).abs() < 1e-15 && ans.lambda_in[0] == 0.0);
}

/// `x ≥ 1` and `x ≤ 0` cannot both hold: Infeasible, with finite outputs.
#[test]
fn contradictory_bounds_are_infeasible_never_nan() {
    let g = dmatrix![1.0];
    let a = dvector![0.0];
    let (c_eq, d_eq) = no_rows(1);
    let c_in = dmatrix![1.0; -1.0];
    let d_in = dvector![1.0, 0.0];
    let mut qp = DenseQp::new(1, 0, 2);
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::Infeasible);
    assert!(all_finite(&ans));
    assert!(ans.active.is_empty());
}

/// Infeasibility that involves equalities: `x₀ + x₁ = 2` with `x₀ ≤ 0`, `x₁ ≤ 0`; and two
/// parallel equalities with different right-hand sides.
#[test]
fn infeasible_with_equalities() {
    let g = DMatrix::identity(2, 2);
    let a = dvector![0.3, -0.1];
    let mut qp = DenseQp::new(2, 2, 2);
    let ans = run(
        &mut qp,
        &g,
        &a,
        &dmatrix![1.0, 1.0],
        &dvector![2.0],
        &dmatrix![-1.0, 0.0; 0.0, -1.0],
        &dvector![0.0, 0.0],
    );
    assert_eq!(ans.status, QpStatus::Infeasible);
    assert!(all_finite(&ans));

    let (c_in, d_in) = no_rows(2);
    let ans = run(
        &mut qp,
        &g,
        &a,
        &dmatrix![1.0, 1.0; 2.0, 2.0],
        &dvector![1.0, 3.0],
        &c_in,
        &d_in,
    );
    assert_eq!(ans.status, QpStatus::Infeasible);
    assert!(all_finite(&ans));
}

/// Repeated and linearly dependent but consistent equality rows (as redundant contact
/// constraints give) are accepted; the KKT conditions hold.
#[test]
fn redundant_consistent_equalities_are_solved() {
    let g = dmatrix![2.0, 0.0, 0.0; 0.0, 1.0, 0.0; 0.0, 0.0, 1.0];
    let a = dvector![1.0, -1.0, 0.5];
    let c_eq = dmatrix![1.0, 1.0, 0.0; 2.0, 2.0, 0.0; 1.0, 1.0, 0.0; 0.0, 1.0, 1.0];
    let d_eq = dvector![1.0, 2.0, 1.0, 0.0];
    let c_in = dmatrix![1.0, 0.0, 0.0];
    let d_in = dvector![0.8];
    let mut qp = DenseQp::new(3, 4, 1);
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::Solved);
    let res = kkt(
        &g,
        &a,
        &c_eq,
        &d_eq,
        &c_in,
        &d_in,
        &ans.x,
        &ans.lambda_eq,
        &ans.lambda_in,
    );
    // KKT residuals of a well-conditioned problem solved by factorization: round-off (~1e-14).
    assert!(res.iter().all(|r| *r < 1e-12), "KKT residuals {res:?}");
    let reference = clarabel_qp(&g, &a, &c_eq, &d_eq, &c_in, &d_in);
    // Clarabel (stopped at 1e-11 gaps) is good to ~1e-9 here; 1e-7 bounds it.
    assert!((&ans.x - &reference.x).amax() < 1e-7);
}

/// A random problem that is feasible by construction: rows are built around a point `x₀`,
/// about a third of them tight there.
#[allow(clippy::type_complexity)]
fn random_feasible(
    rng: &mut Rng,
    n: usize,
    meq: usize,
    min: usize,
) -> (
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
    DVector<f64>,
) {
    let g = rng.spd(n);
    let a = rng.vector(n, 3.0);
    let x0 = rng.vector(n, 1.0);
    let c_eq = rng.matrix(meq, n);
    let d_eq = &c_eq * &x0;
    let c_in = rng.matrix(min, n);
    let slack = DVector::from_fn(min, |_, _| {
        if rng.int(0, 2) == 0 {
            0.0
        } else {
            rng.uniform(0.0, 1.0)
        }
    });
    let d_in = &c_in * &x0 - slack;
    (g, a, c_eq, d_eq, c_in, d_in)
}

/// Many random feasible problems up to the controller's sizes: the status is Solved, the KKT
/// conditions hold to 1e-9 (scaled), and the solution and objective agree with Clarabel's to
/// 1e-6. One solver is reused for all sizes.
#[test]
fn random_feasible_problems_match_clarabel_and_satisfy_kkt() {
    let mut rng = Rng::new(42);
    let mut qp = DenseQp::new(60, 12, 120);
    let mut active_rows = 0;
    let mut drops = 0;
    for trial in 0..200 {
        let n = rng.int(1, 60);
        let meq = rng.int(0, (n / 2).min(12));
        let min = rng.int(0, 120);
        let (g, a, c_eq, d_eq, c_in, d_in) = random_feasible(&mut rng, n, meq, min);
        let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
        assert_eq!(
            ans.status,
            QpStatus::Solved,
            "trial {trial} (n {n}, {meq}, {min})"
        );
        assert_eq!(ans.regularization, 0.0);
        let res = kkt(
            &g,
            &a,
            &c_eq,
            &d_eq,
            &c_in,
            &d_in,
            &ans.x,
            &ans.lambda_eq,
            &ans.lambda_in,
        );
        // Random problems (n up to ~20, G's condition up to ~1e4): residuals ~1e-16 · cond · scale
        // ≈ 1e-11; 1e-9 bounds them.
        assert!(
            res.iter().all(|r| *r < 1e-9),
            "trial {trial}: KKT residuals {res:?}"
        );
        for (k, l) in ans.lambda_in.iter().enumerate() {
            if !ans.active.contains(&k) {
                assert_eq!(*l, 0.0, "trial {trial}: inactive row {k} has a multiplier");
            }
        }
        active_rows += ans.active.len();
        // Additions minus drops leave the active set; equalities (independent here) are added
        // once each.
        drops += (ans.iterations - meq - ans.active.len()) / 2;

        let reference = clarabel_qp(&g, &a, &c_eq, &d_eq, &c_in, &d_in);
        assert_eq!(reference.status, SolverStatus::Solved, "trial {trial}");
        let scale = 1.0 + reference.x.amax();
        let dx = (&ans.x - &reference.x).amax() / scale;
        let dobj = (ans.objective - reference.objective).abs() / (1.0 + reference.objective.abs());
        // Clarabel is good to ~1e-9; 1e-6 leaves room for its ill-conditioned trials.
        assert!(dx < 1e-6, "trial {trial}: x differs from Clarabel by {dx}");
        // Clarabel's objective is good to ~1e-9 relative: 1e-6 leaves room.
        assert!(dobj < 1e-6, "trial {trial}: objective differs by {dobj}");
    }
    assert!(active_rows > 500, "rows must bind often: {active_rows}");
    assert!(drops > 50, "the drop step must be exercised: {drops}");
}

/// Random infeasible problems: a feasible random set plus two rows that contradict each other
/// (`cᵀx ≥ 1` and `cᵀx ≤ 0`) or a third row contradicting an equality. Clarabel agrees that they
/// are infeasible; the status is Infeasible and nothing is NaN.
#[test]
fn random_infeasible_problems_are_reported() {
    let mut rng = Rng::new(7);
    let mut qp = DenseQp::new(30, 6, 42);
    for trial in 0..100 {
        let n = rng.int(2, 30);
        let meq = rng.int(0, 6.min(n - 1));
        let min = rng.int(0, 40);
        let (g, a, mut c_eq, mut d_eq, c_in, d_in) = random_feasible(&mut rng, n, meq, min);
        let c = rng.vector(n, 1.0);
        let mut c_bad = DMatrix::zeros(min + 2, n);
        let mut d_bad = DVector::zeros(min + 2);
        c_bad.rows_mut(0, min).copy_from(&c_in);
        d_bad.rows_mut(0, min).copy_from(&d_in);
        c_bad.set_row(min, &c.transpose());
        d_bad[min] = 1.0;
        if trial % 2 == 0 || meq == 0 {
            c_bad.set_row(min + 1, &(-c.transpose()));
            d_bad[min + 1] = 0.0;
        } else {
            // cᵀx = 0.5 as an equality, and cᵀx ≥ 1: contradiction through an equality.
            c_eq = c_eq.insert_row(meq, 0.0);
            c_eq.set_row(meq, &c.transpose());
            d_eq = d_eq.insert_row(meq, 0.5);
            c_bad.set_row(min + 1, &c.transpose());
            d_bad[min + 1] = 0.9;
            if c_eq.nrows() > 6 {
                continue;
            }
        }
        let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_bad, &d_bad);
        assert_eq!(ans.status, QpStatus::Infeasible, "trial {trial}");
        assert!(all_finite(&ans), "trial {trial}");
        let reference = clarabel_qp(&g, &a, &c_eq, &d_eq, &c_bad, &d_bad);
        assert!(
            matches!(
                reference.status,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
            ),
            "trial {trial}: Clarabel says {:?}",
            reference.status
        );
    }
}

/// A semidefinite `G` (some variables carry no cost, as unweighted contact forces would) is
/// regularized with `δ = 1e-9 max G_ii`, reported; the answer matches Clarabel's objective on
/// the original problem, which the rows keep bounded.
#[test]
fn semidefinite_hessian_is_regularized_and_reported() {
    let mut rng = Rng::new(99);
    let mut qp = DenseQp::new(12, 2, 30);
    for trial in 0..30 {
        let n = 12;
        let g = rng.psd(n, 7);
        let a = &g * rng.vector(n, 1.0);
        // Box rows |x_i| ≤ 2 keep every direction bounded, plus random feasible rows.
        let mut c_in = DMatrix::zeros(2 * n + 6, n);
        let mut d_in = DVector::from_element(2 * n + 6, -2.0);
        for i in 0..n {
            c_in[(2 * i, i)] = 1.0;
            c_in[(2 * i + 1, i)] = -1.0;
        }
        let x0 = rng.vector(n, 0.5);
        for k in 0..6 {
            let row = rng.vector(n, 1.0);
            c_in.set_row(2 * n + k, &row.transpose());
            d_in[2 * n + k] = row.dot(&x0) - rng.uniform(0.0, 0.5);
        }
        let c_eq = rng.matrix(2, n);
        let d_eq = &c_eq * &x0;
        let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
        assert_eq!(ans.status, QpStatus::Solved, "trial {trial}");
        // The regularization is exactly 1e-9 times the largest diagonal entry: one product's
        // rounding.
        assert!((ans.regularization - 1e-9 * g.diagonal().max()).abs() < 1e-24);
        let reference = clarabel_qp(&g, &a, &c_eq, &d_eq, &c_in, &d_in);
        let gap = (ans.objective - reference.objective) / (1.0 + reference.objective.abs());
        // Regularized by 1e-9 of G's scale: the objective moves by O(1e-9) relative; Clarabel adds
        // ~1e-9: 1e-6 bounds both.
        assert!(gap.abs() < 1e-6, "trial {trial}: objective gap {gap}");
        let feas = (&c_in * &ans.x - &d_in).min();
        // Constraint residuals: round-off of the regularized KKT solve (~1e-12); 1e-9 bounds it.
        assert!(feas > -1e-9 && (&c_eq * &ans.x - &d_eq).amax() < 1e-9);
    }
}

/// Warm start in a control loop: a slowly drifting linear term, solved by a warm and a cold
/// solver. Same answers; the warm one needs fewer active-set changes in total. A size change
/// or `reset_warm_start` makes it cold again.
#[test]
fn warm_start_gives_the_same_answer_with_fewer_iterations() {
    let mut rng = Rng::new(2);
    let (g, mut a, c_eq, d_eq, c_in, d_in) = random_feasible(&mut rng, 30, 6, 40);
    let mut warm = DenseQp::new(30, 6, 40);
    let mut cold = DenseQp::with_settings(
        30,
        6,
        40,
        QpSettings {
            warm_start: false,
            ..QpSettings::default()
        },
    )
    .expect("valid settings");
    let (mut total_warm, mut total_cold) = (0, 0);
    for step in 0..200 {
        for v in a.iter_mut() {
            *v += rng.uniform(-0.05, 0.05);
        }
        let w = run(&mut warm, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
        let c = run(&mut cold, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
        assert_eq!(w.status, QpStatus::Solved, "step {step}");
        assert_eq!(c.status, QpStatus::Solved, "step {step}");
        // Warm and cold reach the same active set, then the same KKT system; a different factor
        // order gives round-off ~1e-12.
        assert!((&w.x - &c.x).amax() < 1e-9, "step {step}");
        assert_eq!(w.active, c.active, "step {step}");
        total_warm += w.iterations;
        total_cold += c.iterations;
    }
    assert!(
        total_warm < total_cold,
        "warm {total_warm} vs cold {total_cold}"
    );

    // After a reset, or for another size, the next solve is a cold one.
    let first_cold = run(&mut cold, &g, &a, &c_eq, &d_eq, &c_in, &d_in).iterations;
    warm.reset_warm_start();
    assert_eq!(
        run(&mut warm, &g, &a, &c_eq, &d_eq, &c_in, &d_in).iterations,
        first_cold
    );
    let (g2, a2, ce2, de2, ci2, di2) = random_feasible(&mut rng, 20, 6, 40);
    let w = run(&mut warm, &g2, &a2, &ce2, &de2, &ci2, &di2);
    let c = run(&mut cold, &g2, &a2, &ce2, &de2, &ci2, &di2);
    assert_eq!(w.iterations, c.iterations);
    // The same path and iteration count: identical arithmetic up to a rounding or two.
    assert!((&w.x - &c.x).amax() < 1e-12);
}

/// An indefinite `G` is no convex QP: NotConvex, `x = 0`.
#[test]
fn indefinite_hessian_is_not_convex() {
    let g = dmatrix![1.0, 0.0; 0.0, -2.0];
    let a = dvector![1.0, 1.0];
    let mut qp = DenseQp::new(2, 0, 0);
    let sol = qp.solve(&QpProblem::new(&g, &a)).expect("valid");
    assert_eq!(sol.status, QpStatus::NotConvex);
    assert_eq!(sol.x.as_slice(), &[0.0, 0.0]);
}

/// Data so badly scaled that the minimizer overflows: NumericalError, `x = 0`, no NaN.
#[test]
fn overflow_is_a_numerical_error() {
    let g = dmatrix![1e-200];
    let a = dvector![-1e200];
    let mut qp = DenseQp::new(1, 0, 0);
    let sol = qp.solve(&QpProblem::new(&g, &a)).expect("finite input");
    assert_eq!(sol.status, QpStatus::NumericalError);
    assert_eq!(sol.x[0], 0.0);
    assert!(sol.objective.is_finite());
}

/// No variables: feasible rows `0 ≥ −1` give Solved; `0 ≥ 1` gives Infeasible.
#[test]
fn empty_problem() {
    let g = DMatrix::<f64>::zeros(0, 0);
    let a = DVector::<f64>::zeros(0);
    let c_in = DMatrix::<f64>::zeros(1, 0);
    let mut qp = DenseQp::new(0, 0, 1);
    let sol = qp
        .solve(&QpProblem::new(&g, &a).with_inequalities(&c_in, &dvector![-1.0]))
        .expect("valid");
    assert_eq!(sol.status, QpStatus::Solved);
    let sol = qp
        .solve(&QpProblem::new(&g, &a).with_inequalities(&c_in, &dvector![1.0]))
        .expect("valid");
    assert_eq!(sol.status, QpStatus::Infeasible);
}

/// A tiny iteration budget gives MaxIterations and finite output.
#[test]
fn iteration_limit_is_reported() {
    let mut rng = Rng::new(1);
    let (g, a, c_eq, d_eq, c_in, d_in) = random_feasible(&mut rng, 10, 0, 30);
    let settings = QpSettings {
        max_iterations: 1,
        ..QpSettings::default()
    };
    let mut qp = DenseQp::with_settings(10, 0, 30, settings).expect("valid settings");
    let ans = run(&mut qp, &g, &a, &c_eq, &d_eq, &c_in, &d_in);
    assert_eq!(ans.status, QpStatus::MaxIterations);
    assert!(all_finite(&ans));
}

#[test]
fn input_errors_are_typed() {
    let mut qp = DenseQp::new(3, 1, 2);
    let g = DMatrix::<f64>::identity(3, 3);
    let a = DVector::<f64>::zeros(3);

    let g4 = DMatrix::<f64>::identity(4, 4);
    let a4 = DVector::<f64>::zeros(4);
    assert_eq!(
        qp.solve(&QpProblem::new(&g4, &a4)).unwrap_err(),
        SolveError::TooLarge {
            what: "n",
            capacity: 3,
            found: 4
        }
    );
    let err = qp.solve(&QpProblem::new(&g, &a4)).unwrap_err();
    assert_eq!(
        err,
        SolveError::DimensionMismatch {
            what: "a",
            expected: Shape::new(3, 1),
            found: Shape::new(4, 1)
        }
    );
    let c_wrong = DMatrix::<f64>::zeros(2, 2);
    let d2 = DVector::<f64>::zeros(2);
    let err = qp
        .solve(&QpProblem::new(&g, &a).with_inequalities(&c_wrong, &d2))
        .unwrap_err();
    assert_eq!(
        err,
        SolveError::DimensionMismatch {
            what: "C_in",
            expected: Shape::new(2, 3),
            found: Shape::new(2, 2)
        }
    );
    let c_in = DMatrix::<f64>::zeros(2, 3);
    let d3 = DVector::<f64>::zeros(3);
    let err = qp
        .solve(&QpProblem::new(&g, &a).with_inequalities(&c_in, &d3))
        .unwrap_err();
    assert!(matches!(
        err,
        SolveError::DimensionMismatch { what: "d_in", .. }
    ));
    let c_in3 = DMatrix::<f64>::zeros(3, 3);
    let err = qp
        .solve(&QpProblem::new(&g, &a).with_inequalities(&c_in3, &d3))
        .unwrap_err();
    assert!(matches!(
        err,
        SolveError::TooLarge {
            what: "inequality rows",
            ..
        }
    ));
    let c_eq = DMatrix::<f64>::zeros(1, 3);
    let mut d_eq = DVector::<f64>::zeros(1);
    d_eq[0] = f64::NAN;
    let err = qp
        .solve(&QpProblem::new(&g, &a).with_equalities(&c_eq, &d_eq))
        .unwrap_err();
    assert!(matches!(
        err,
        SolveError::NotFinite {
            what: "d_eq",
            row: 0,
            ..
        }
    ));
    let mut g_nan = g.clone();
    g_nan[(2, 1)] = f64::INFINITY;
    let err = qp.solve(&QpProblem::new(&g_nan, &a)).unwrap_err();
    assert!(matches!(
        err,
        SolveError::NotFinite {
            what: "G",
            row: 2,
            col: 1,
            ..
        }
    ));
    let mut g_asym = g.clone();
    g_asym[(0, 2)] = 0.1;
    let err = qp.solve(&QpProblem::new(&g_asym, &a)).unwrap_err();
    assert!(matches!(err, SolveError::NotSymmetric { what: "G", .. }));
    assert!(matches!(
        DenseQp::with_settings(
            3,
            0,
            0,
            QpSettings {
                tolerance: 0.0,
                ..QpSettings::default()
            }
        ),
        Err(SolveError::InvalidSettings {
            field: "tolerance",
            ..
        })
    ));
    // Still usable afterwards.
    let sol = qp.solve(&QpProblem::new(&g, &a)).expect("valid");
    assert_eq!(sol.status, QpStatus::Solved);
}
