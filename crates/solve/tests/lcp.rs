//! The box LCP of eq. 2: known answers, random SPD and rank-deficient PSD problems with mixed
//! finite and infinite bounds checked against the complementarity conditions themselves and
//! against Clarabel on the equivalent box QP, warm start, regularization, and input errors.

mod common;

use common::{check_lcp, clarabel_box, Rng};
use gid_solve::{ActiveBound, BoxLcp, LcpProblem, LcpSettings, LcpStatus, Shape, SolveError};
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

const INF: f64 = f64::INFINITY;

/// Solves and copies the answer out: (status, iterations, f, w, active).
fn run(
    lcp: &mut BoxLcp,
    a: &DMatrix<f64>,
    c: &DVector<f64>,
    xdd: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
) -> (
    LcpStatus,
    usize,
    DVector<f64>,
    DVector<f64>,
    Vec<ActiveBound>,
) {
    let sol = lcp
        .solve(&LcpProblem::new(a, c, xdd).with_bounds(lower, upper))
        .expect("valid input");
    (
        sol.status,
        sol.iterations,
        sol.f.clone_owned(),
        sol.w.clone_owned(),
        sol.active.to_vec(),
    )
}

fn delta_of(status: LcpStatus) -> f64 {
    match status {
        LcpStatus::SolvedRegularized { delta } => delta,
        _ => 0.0,
    }
}

/// Diagonal `A` decouples eq. 2: each `f_i` is `(ẍ_i − c_i)/A_ii` clipped to its box, and `w_i`
/// follows. Both signs of saturation and a free variable.
#[test]
fn diagonal_problem_is_clipped_per_axis() {
    let a = dmatrix![2.0, 0.0, 0.0; 0.0, 0.5, 0.0; 0.0, 0.0, 1.0];
    let c = dvector![1.0, 0.0, -1.0];
    let xdd = dvector![7.0, -3.0, 0.0];
    let lower = dvector![-1.0, -2.0, -INF];
    let upper = dvector![2.0, 4.0, INF];
    let mut lcp = BoxLcp::new(3);
    let (status, _, f, w, active) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::Solved);
    // Unbounded answers would be 3, -6, 1.
    assert_eq!(
        active,
        [ActiveBound::Upper, ActiveBound::Lower, ActiveBound::Free]
    );
    assert_eq!(f[0], 2.0);
    assert_eq!(f[1], -2.0);
    // A 3x3 problem with small-integer data: the answer is exact up to a rounding or two.
    assert!((f[2] - 1.0).abs() < 1e-15);
    // w = A f + c − ẍ: short of the target on the saturated axes, in the right direction; all
    // small-integer data, so each is exact up to a rounding or two.
    assert!((w[0] - (4.0 + 1.0 - 7.0)).abs() < 1e-15); // −2 < 0 at the upper bound
    assert!((w[1] - (-1.0 + 3.0)).abs() < 1e-15); // 2 > 0 at the lower bound
    assert!(w[2].abs() < 1e-15);
}

/// A coupled 2×2 case worked by hand: `A = [[2, 1], [1, 2]]`, `b = c − ẍ = (−3, 0)`,
/// `f₀ ≤ 1`. Unbounded, `f = A⁻¹(3, 0) = (2, −1)`; with `f₀ = 1` held, `2 f₁ + 1 = 0` gives
/// `f₁ = −½` and `w₀ = 2 − ½ − 3 = −1.5 < 0`, as eq. 2 requires at an upper bound.
#[test]
fn coupled_problem_with_one_binding_bound() {
    let a = dmatrix![2.0, 1.0; 1.0, 2.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![3.0, 0.0];
    let lower = dvector![-INF, -INF];
    let upper = dvector![1.0, INF];
    let mut lcp = BoxLcp::new(2);
    let (status, iterations, f, w, active) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::Solved);
    assert_eq!(iterations, 2, "all free first, then f0 at its bound");
    assert_eq!(active, [ActiveBound::Upper, ActiveBound::Free]);
    // Small-integer data as above: a rounding or two.
    assert!((f[0] - 1.0).abs() < 1e-15 && (f[1] + 0.5).abs() < 1e-15);
    assert!((w[0] + 1.5).abs() < 1e-15 && w[1].abs() < 1e-15);
}

/// Without bounds eq. 2 is the linear system `A f = ẍ − c`: compare with nalgebra's Cholesky.
#[test]
fn unconstrained_equals_the_linear_solve() {
    let mut rng = Rng::new(11);
    let mut lcp = BoxLcp::new(40);
    for trial in 0..50 {
        let n = rng.int(1, 40);
        let a = rng.spd(n);
        let c = rng.vector(n, 1.0);
        let xdd = rng.vector(n, 2.0);
        let sol = lcp.solve(&LcpProblem::new(&a, &c, &xdd)).expect("valid");
        assert_eq!(sol.status, LcpStatus::Solved, "trial {trial}");
        assert_eq!(sol.iterations, 1);
        assert!(sol.active.iter().all(|s| *s == ActiveBound::Free));
        let expected = a.clone().cholesky().expect("SPD").solve(&(&xdd - &c));
        let err = (sol.f - &expected).amax() / (1.0 + expected.amax());
        // Both are one Cholesky solve of a well-conditioned SPD matrix: round-off (~1e-14) only.
        assert!(err < 1e-12, "trial {trial}: relative error {err}");
        // w is A f + c − ẍ at the solution: the same round-off as f.
        assert!(sol.w.amax() < 1e-12 * (1.0 + expected.amax()));
    }
}

/// Random bounds: each side finite (of either size, so that some bind) or infinite.
fn random_bounds(rng: &mut Rng, n: usize) -> (DVector<f64>, DVector<f64>) {
    let mut lower = DVector::zeros(n);
    let mut upper = DVector::zeros(n);
    for i in 0..n {
        lower[i] = match rng.int(0, 3) {
            0 => -INF,
            1 => 0.0,
            _ => -rng.uniform(0.0, 1.0),
        };
        upper[i] = match rng.int(0, 3) {
            0 => INF,
            1 => 0.0,
            _ => rng.uniform(0.0, 1.0),
        };
        if rng.int(0, 30) == 0 {
            upper[i] = lower[i].max(-1.0);
            lower[i] = upper[i];
        }
    }
    (lower, upper)
}

/// Many random SPD problems with mixed bounds: eq. 2 holds to 1e-9 (scaled), the answer is
/// exact (`Solved`), and it equals Clarabel's minimizer of the box QP (unique for SPD `A`).
#[test]
fn random_spd_problems_satisfy_complementarity_and_match_clarabel() {
    let mut rng = Rng::new(2024);
    let mut lcp = BoxLcp::new(40);
    let mut bound_hits = 0;
    for trial in 0..300 {
        let n = rng.int(1, 40);
        let a = rng.spd(n);
        let c = rng.vector(n, 1.0);
        let xdd = rng.vector(n, 3.0);
        let (lower, upper) = random_bounds(&mut rng, n);
        let (status, _, f, w, active) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
        assert_eq!(status, LcpStatus::Solved, "trial {trial}");
        let b = &c - &xdd;
        // Complementarity to 1e-9 of the problem's scale: the pivoting solver's round-off on random
        // SPD matrices of condition up to ~1e4 is ~1e-12.
        check_lcp(&a, &b, &lower, &upper, &f, &w, 0.0, 1e-9)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        bound_hits += active.iter().filter(|s| **s != ActiveBound::Free).count();
        if trial % 3 == 0 {
            let reference = clarabel_box(&a, &b, &lower, &upper);
            let err = (&f - &reference.x).amax() / (1.0 + f.amax());
            // Clarabel (an interior point method, stopped at 1e-11 gaps) is good to ~1e-9; 1e-6
            // leaves room for its ill-conditioned trials.
            assert!(err < 1e-6, "trial {trial}: differs from Clarabel by {err}");
        }
    }
    assert!(
        bound_hits > 1000,
        "the bounds must bind often: {bound_hits}"
    );
}

/// Rank-deficient PSD `A` (as conflicting or redundant tasks in one level make `Λ⁻¹`).
/// Case 1: `b` in the range of `A`, so the box QP is bounded whatever the bounds. Case 2: any
/// `b` with every bound finite. Either way a minimizer exists; eq. 2 must hold for `A + δI` with
/// the reported `δ` (0 when solved exactly), and the objective must match Clarabel's optimum.
#[test]
fn random_psd_problems_satisfy_complementarity_and_match_clarabel() {
    let mut rng = Rng::new(77);
    let mut lcp = BoxLcp::new(30);
    let mut regularized = 0;
    let mut exact_on_singular = 0;
    for trial in 0..300 {
        let n = rng.int(2, 30);
        let rank = rng.int(1, n - 1);
        let a = rng.psd(n, rank);
        let in_range = trial % 2 == 0;
        let (lower, upper, b) = if in_range {
            let (lower, upper) = random_bounds(&mut rng, n);
            let b = &a * rng.vector(n, 2.0);
            (lower, upper, b)
        } else {
            let lower = DVector::from_fn(n, |_, _| -rng.uniform(0.0, 1.0));
            let upper = DVector::from_fn(n, |_, _| rng.uniform(0.0, 1.0));
            (lower, upper, rng.vector(n, 1.0))
        };
        let c = DVector::zeros(n);
        let xdd = -&b;
        let (status, _, f, w, _) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
        assert!(status.is_solved(), "trial {trial}: {status:?}");
        let delta = delta_of(status);
        if status == LcpStatus::Solved && rank < n {
            exact_on_singular += 1;
        }
        if delta > 0.0 {
            regularized += 1;
            // The regularization is exactly 1e-9 times the largest diagonal entry: one product's
            // rounding (1e-24 on entries O(1e-15..1e-14)).
            assert!((delta - 1e-9 * a.diagonal().max()).abs() < 1e-24);
        }
        // As above, for the regularized problem (A + δI).
        check_lcp(&a, &b, &lower, &upper, &f, &w, delta, 1e-9)
            .unwrap_or_else(|e| panic!("trial {trial} ({status:?}): {e}"));
        if trial % 3 == 0 {
            let reference = clarabel_box(&a, &b, &lower, &upper);
            let objective = 0.5 * f.dot(&(&a * &f)) + b.dot(&f);
            let gap = (objective - reference.objective) / (1.0 + reference.objective.abs());
            // Against Clarabel's objective, as above: 1e-6 relative.
            assert!(
                gap < 1e-6,
                "trial {trial}: objective above Clarabel's by {gap}"
            );
        }
    }
    // Both outcomes occur: a singular final free block (regularized), and an exact answer for
    // the singular A (its final free block regular).
    assert!(regularized >= 20, "regularized answers: {regularized}");
    assert!(
        exact_on_singular >= 20,
        "exact answers: {exact_on_singular}"
    );
}

/// Warm start: the same problem again takes one linear solve and gives the same answer; a slowly
/// drifting sequence, as in a control loop, takes fewer solves in total than cold starts.
#[test]
fn warm_start_gives_the_same_answer_with_fewer_iterations() {
    let mut rng = Rng::new(5);
    let mut warm = BoxLcp::new(21);
    let mut cold = BoxLcp::with_settings(
        21,
        LcpSettings {
            warm_start: false,
            ..LcpSettings::default()
        },
    )
    .expect("valid settings");
    let n = 21;
    let a = rng.spd(n);
    let c = rng.vector(n, 1.0);
    let lower = DVector::from_element(n, -0.3);
    let upper = DVector::from_element(n, 0.3);
    let mut xdd = rng.vector(n, 3.0);

    let (s0, it_first, f_first, _, _) = run(&mut warm, &a, &c, &xdd, &lower, &upper);
    assert_eq!(s0, LcpStatus::Solved);
    assert!(
        it_first >= 3,
        "bounds must bind for the test to mean anything"
    );
    let (s1, it_again, f_again, _, _) = run(&mut warm, &a, &c, &xdd, &lower, &upper);
    assert_eq!(s1, LcpStatus::Solved);
    assert_eq!(it_again, 1);
    // The warm start repeats the same final factorization: a rounding or two.
    assert!((&f_first - &f_again).amax() < 1e-14);

    // After a reset the first solve is cold again.
    warm.reset_warm_start();
    let (_, it_reset, _, _, _) = run(&mut warm, &a, &c, &xdd, &lower, &upper);
    assert_eq!(it_reset, it_first);

    let (mut total_warm, mut total_cold) = (0, 0);
    for step in 0..100 {
        for v in xdd.iter_mut() {
            *v += rng.uniform(-0.05, 0.05);
        }
        let (sw, iw, fw, _, _) = run(&mut warm, &a, &c, &xdd, &lower, &upper);
        let (sc, ic, fc, _, _) = run(&mut cold, &a, &c, &xdd, &lower, &upper);
        assert_eq!(sw, LcpStatus::Solved);
        assert_eq!(sc, LcpStatus::Solved);
        // Warm and cold reach the same active set, then solve the same system: round-off (~1e-14)
        // only.
        assert!((&fw - &fc).amax() < 1e-12, "step {step}");
        total_warm += iw;
        total_cold += ic;
    }
    assert!(
        2 * total_warm < total_cold,
        "warm {total_warm} vs cold {total_cold} linear solves"
    );
}

/// A size change makes the warm start cold (the remembered partition belongs to another
/// problem), and the answer is still right.
#[test]
fn size_change_between_calls_is_handled() {
    let mut rng = Rng::new(9);
    let mut lcp = BoxLcp::new(12);
    for n in [12, 3, 12, 7, 1, 7] {
        let a = rng.spd(n);
        let c = rng.vector(n, 1.0);
        let xdd = rng.vector(n, 3.0);
        let (lower, upper) = random_bounds(&mut rng, n);
        let (status, _, f, w, _) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
        assert_eq!(status, LcpStatus::Solved);
        // As above.
        check_lcp(&a, &(&c - &xdd), &lower, &upper, &f, &w, 0.0, 1e-9).expect("eq. 2");
    }
}

/// Two tasks on the same axis with opposite targets (`A = [[1,1],[1,1]]`, `ẍ = (1, −1)`) and
/// force bounds ±2. The exact LCP has a solution: both forces saturate against each other,
/// `f = (2, −2)`, the achieved acceleration is 0 and `w = (−1, 1)` has the signs eq. 2 asks
/// for. The free block is singular on the way, yet the final answer needs no regularization.
#[test]
fn conflicting_tasks_with_finite_bounds_saturate_exactly() {
    let a = dmatrix![1.0, 1.0; 1.0, 1.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![1.0, -1.0];
    let lower = dvector![-2.0, -2.0];
    let upper = dvector![2.0, 2.0];
    let mut lcp = BoxLcp::new(2);
    let (status, _, f, w, active) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::Solved);
    assert_eq!(active, [ActiveBound::Upper, ActiveBound::Lower]);
    assert_eq!((f[0], f[1]), (2.0, -2.0));
    assert_eq!((w[0], w[1]), (-1.0, 1.0));
}

/// Two consistent copies of one task (`ẍ = (1, 1)`), no bounds: infinitely many solutions
/// `f₀ + f₁ = 1`. The regularized answer shares the force equally (the minimum-norm solution)
/// and the status reports `δ = 1e-9 · max A_ii`.
#[test]
fn redundant_tasks_share_the_force_under_regularization() {
    let a = dmatrix![1.0, 1.0; 1.0, 1.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![1.0, 1.0];
    let mut lcp = BoxLcp::new(2);
    let sol = lcp.solve(&LcpProblem::new(&a, &c, &xdd)).expect("valid");
    assert_eq!(sol.status, LcpStatus::SolvedRegularized { delta: 1e-9 });
    // Regularized by δ = 1e-9: the answer moves by O(δ) from the least-norm one, (0.5, 0.5).
    assert!((sol.f[0] - 0.5).abs() < 1e-8 && (sol.f[1] - 0.5).abs() < 1e-8);
    // The target is met up to the regularization: w = −δ f.
    assert!(sol.w.amax() < 1e-9);
}

/// Opposite targets on one axis and no bounds: the box QP is unbounded and eq. 2 has no
/// solution. The regularized answer is finite, its null-space force pair (which gives no joint
/// torque in GID) is of size `1/δ`, and the achieved acceleration is the least-squares
/// compromise (the mean target, 0), so `w = (−1, 1)`.
#[test]
fn conflicting_tasks_without_bounds_give_the_least_squares_compromise() {
    let a = dmatrix![1.0, 1.0; 1.0, 1.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![1.0, -1.0];
    let mut lcp = BoxLcp::new(2);
    let sol = lcp.solve(&LcpProblem::new(&a, &c, &xdd)).expect("valid");
    let LcpStatus::SolvedRegularized { delta } = sol.status else {
        panic!("expected a regularized status, got {:?}", sol.status);
    };
    assert!(sol.f.iter().all(|v| v.is_finite()));
    // f = ±1/δ exactly, computed through a matrix of condition ~1/δ = 1e9: round-off 1e-16 · 1e9 ≈
    // 1e-7 relative, bounded by 1e-6.
    assert!((sol.f[0] * delta - 1.0).abs() < 1e-6 && (sol.f[1] * delta + 1.0).abs() < 1e-6);
    // As f above: round-off through a condition number 1/δ.
    assert!((sol.w[0] + 1.0).abs() < 1e-6 && (sol.w[1] - 1.0).abs() < 1e-6);
}

/// `L_i = U_i` fixes the force whatever the sign of `w_i`; the other variable sees it as a
/// known force.
#[test]
fn fixed_variables_stay_put() {
    let a = dmatrix![2.0, 1.0; 1.0, 2.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![3.0, 0.0];
    let lower = dvector![0.5, -INF];
    let upper = dvector![0.5, INF];
    let mut lcp = BoxLcp::new(2);
    let (status, _, f, w, active) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::Solved);
    assert_eq!(active, [ActiveBound::Fixed, ActiveBound::Free]);
    assert_eq!(f[0], 0.5);
    // Small-integer data: a rounding or two.
    assert!((f[1] + 0.25).abs() < 1e-15 && w[1].abs() < 1e-15);
    assert!((w[0] - (1.0 - 0.25 - 3.0)).abs() < 1e-15);
}

/// An empty problem is solved trivially.
#[test]
fn empty_problem() {
    let a = DMatrix::<f64>::zeros(0, 0);
    let v = DVector::<f64>::zeros(0);
    let mut lcp = BoxLcp::new(4);
    let sol = lcp.solve(&LcpProblem::new(&a, &v, &v)).expect("valid");
    assert_eq!(sol.status, LcpStatus::Solved);
    assert_eq!(sol.f.len(), 0);
}

/// An indefinite `A` is no LCP of eq. 2: the status says so and `f` is 0, inside the bounds.
#[test]
fn indefinite_matrix_is_reported_not_convex() {
    let a = dmatrix![1.0, 0.0; 0.0, -1.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![1.0, 1.0];
    let lower = dvector![-1.0, -1.0];
    let upper = dvector![1.0, 1.0];
    let mut lcp = BoxLcp::new(2);
    let (status, _, f, w, _) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::NotConvex);
    assert_eq!((f[0], f[1]), (0.0, 0.0));
    assert_eq!((w[0], w[1]), (-1.0, -1.0));
}

/// With an iteration budget too small the status says so, and `f` is still inside its box.
#[test]
fn iteration_limit_is_reported_with_a_safe_answer() {
    let a = dmatrix![2.0, 1.0; 1.0, 2.0];
    let c = dvector![0.0, 0.0];
    let xdd = dvector![30.0, 0.0];
    let lower = dvector![-1.0, -1.0];
    let upper = dvector![1.0, 1.0];
    let settings = LcpSettings {
        max_iterations: 1,
        ..LcpSettings::default()
    };
    let mut lcp = BoxLcp::with_settings(2, settings).expect("valid settings");
    let (status, iterations, f, w, _) = run(&mut lcp, &a, &c, &xdd, &lower, &upper);
    assert_eq!(status, LcpStatus::MaxIterations);
    assert_eq!(iterations, 1);
    assert!(f
        .iter()
        .zip(lower.iter().zip(upper.iter()))
        .all(|(f, (l, u))| l <= f && f <= u));
    // w as reported vs recomputed from the same products: round-off only.
    assert!(((&a * &f + &c - &xdd) - w).amax() < 1e-14);
}

/// Data so badly scaled that the answer overflows (`f = 10²⁰⁰ / 10⁻²⁰⁰`): a status, and a
/// finite `f` (0) rather than infinity or NaN.
#[test]
fn overflow_is_a_numerical_error_not_an_infinite_force() {
    let a = dmatrix![1e-200];
    let c = dvector![0.0];
    let xdd = dvector![1e200];
    let mut lcp = BoxLcp::new(1);
    let sol = lcp
        .solve(&LcpProblem::new(&a, &c, &xdd))
        .expect("finite input");
    assert_eq!(sol.status, LcpStatus::NumericalError);
    assert_eq!(sol.f[0], 0.0);
    assert_eq!(sol.w[0], -1e200);
}

#[test]
fn input_errors_are_typed() {
    let mut lcp = BoxLcp::new(2);
    let a2 = dmatrix![1.0, 0.0; 0.0, 1.0];
    let v2 = dvector![0.0, 0.0];
    let v3 = dvector![0.0, 0.0, 0.0];
    let a3 = DMatrix::<f64>::identity(3, 3);

    let err = lcp.solve(&LcpProblem::new(&a3, &v3, &v3)).unwrap_err();
    assert_eq!(
        err,
        SolveError::TooLarge {
            what: "n",
            capacity: 2,
            found: 3
        }
    );
    let err = lcp.solve(&LcpProblem::new(&a2, &v3, &v2)).unwrap_err();
    assert_eq!(
        err,
        SolveError::DimensionMismatch {
            what: "c",
            expected: Shape::new(2, 1),
            found: Shape::new(3, 1)
        }
    );
    let err = lcp
        .solve(&LcpProblem::new(&a2, &v2, &v2).with_upper(&v3))
        .unwrap_err();
    assert!(matches!(
        err,
        SolveError::DimensionMismatch { what: "upper", .. }
    ));
    let rect = DMatrix::<f64>::zeros(2, 3);
    let err = lcp.solve(&LcpProblem::new(&rect, &v2, &v2)).unwrap_err();
    assert!(matches!(
        err,
        SolveError::DimensionMismatch { what: "A", .. }
    ));

    let mut nan_a = a2.clone();
    nan_a[(1, 0)] = f64::NAN;
    let err = lcp.solve(&LcpProblem::new(&nan_a, &v2, &v2)).unwrap_err();
    assert!(matches!(
        err,
        SolveError::NotFinite {
            what: "A",
            row: 1,
            col: 0,
            ..
        }
    ));
    let inf_xdd = dvector![0.0, f64::INFINITY];
    let err = lcp.solve(&LcpProblem::new(&a2, &v2, &inf_xdd)).unwrap_err();
    assert!(matches!(
        err,
        SolveError::NotFinite {
            what: "xdd",
            row: 1,
            ..
        }
    ));

    let crossed = lcp
        .solve(
            &LcpProblem::new(&a2, &v2, &v2).with_bounds(&dvector![0.0, 1.0], &dvector![1.0, 0.5]),
        )
        .unwrap_err();
    assert_eq!(
        crossed,
        SolveError::InvalidBounds {
            index: 1,
            lower: 1.0,
            upper: 0.5
        }
    );
    let nan_bound = lcp
        .solve(&LcpProblem::new(&a2, &v2, &v2).with_lower(&dvector![f64::NAN, 0.0]))
        .unwrap_err();
    assert!(matches!(
        nan_bound,
        SolveError::InvalidBounds { index: 0, .. }
    ));
    let plus_inf_lower = lcp
        .solve(&LcpProblem::new(&a2, &v2, &v2).with_lower(&dvector![0.0, INF]))
        .unwrap_err();
    assert!(matches!(
        plus_inf_lower,
        SolveError::InvalidBounds { index: 1, .. }
    ));

    let asym = dmatrix![1.0, 0.5; 0.0, 1.0];
    let err = lcp.solve(&LcpProblem::new(&asym, &v2, &v2)).unwrap_err();
    assert!(matches!(err, SolveError::NotSymmetric { what: "A", .. }));

    for bad in [
        LcpSettings {
            max_iterations: 0,
            ..LcpSettings::default()
        },
        LcpSettings {
            regularization: 0.0,
            ..LcpSettings::default()
        },
        LcpSettings {
            tolerance: f64::NAN,
            ..LcpSettings::default()
        },
    ] {
        assert!(matches!(
            BoxLcp::with_settings(2, bad),
            Err(SolveError::InvalidSettings { .. })
        ));
    }
    // The messages name the culprit.
    assert_eq!(
        SolveError::DimensionMismatch {
            what: "c",
            expected: Shape::new(2, 1),
            found: Shape::new(3, 1)
        }
        .to_string(),
        "c has shape 3x1, expected 2x1"
    );

    // After all these errors the solver still works.
    let sol = lcp
        .solve(&LcpProblem::new(&a2, &v2, &dvector![1.0, 2.0]))
        .expect("valid");
    assert_eq!(sol.status, LcpStatus::Solved);
    assert_eq!(sol.f.as_slice(), &[1.0, 2.0]);
}

/// A sub-matrix view of a larger preallocated buffer is accepted (the controller's usual case).
#[test]
fn views_into_larger_buffers_are_accepted() {
    let mut rng = Rng::new(3);
    let big = rng.spd(10);
    let buffer_c = rng.vector(10, 1.0);
    let buffer_x = rng.vector(10, 1.0);
    let n = 6;
    let a = big.view((0, 0), (n, n));
    let mut lcp = BoxLcp::new(10);
    let sol = lcp
        .solve(&LcpProblem::new(
            a,
            buffer_c.rows(0, n),
            buffer_x.rows(0, n),
        ))
        .expect("valid");
    assert_eq!(sol.status, LcpStatus::Solved);
    let owned = a.clone_owned();
    let expected = owned
        .cholesky()
        .expect("SPD")
        .solve(&(buffer_x.rows(0, n) - buffer_c.rows(0, n)));
    // Both are one Cholesky solve of the same SPD matrix: round-off only.
    assert!((sol.f - expected).amax() < 1e-12);
}

/// Fixed-size nalgebra types (as a 6D task gives) convert into the views directly.
#[test]
fn fixed_size_matrices_are_accepted() {
    let a = nalgebra::Matrix3::new(2.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.0);
    let c = nalgebra::Vector3::new(0.0, 0.0, 1.0);
    let xdd = nalgebra::Vector3::new(2.0, 2.0, 1.0);
    let upper = nalgebra::Vector3::new(0.25, 10.0, 10.0);
    let mut lcp = BoxLcp::new(3);
    let sol = lcp
        .solve(&LcpProblem::new(&a, &c, &xdd).with_upper(&upper))
        .expect("valid");
    assert_eq!(sol.status, LcpStatus::Solved);
    assert_eq!(sol.f.as_slice(), &[0.25, 0.5, 0.0]);
    assert_eq!(
        sol.active,
        [ActiveBound::Upper, ActiveBound::Free, ActiveBound::Free]
    );
}
