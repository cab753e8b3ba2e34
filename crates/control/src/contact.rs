//! Contacts: the external forces `f_e` of eq. 5 and the inequalities of eq. 6 that bound them:
//! unilateral contact, friction pyramids, maximum normal force and the rectangular support
//! polygon of eq. 10.
//!
//! A contact frame has its z axis along the contact normal, pointing into the body that the
//! contact force acts on (so the normal force `F_z ≥ 0` pushes that body). Its wrench variables
//! are written in the contact frame, `[M_x, M_y, M_z, F_x, F_y, F_z]` about the contact origin for
//! a surface contact and `[F_x, F_y, F_z]` for a point contact. Each builder writes rows
//! `C ξ ≥ d` into a caller's matrix at a given row and column, and returns the rows written.

use gid_rbd::Se3;
use nalgebra::{DMatrix, DVector};

/// How a contact transmits force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactModel {
    /// A point: force only, unilateral, friction pyramid `|F_x|, |F_y| ≤ μ F_z`. 3 variables.
    Point {
        /// Friction coefficient `μ`.
        mu: f64,
    },
    /// A rectangular patch: the full wrench under eq. 10. 6 variables.
    Surface {
        /// Translational friction `μ_t`.
        mu_t: f64,
        /// Rotational friction `μ_r` \[m\]: `|M_z| ≤ μ_r F_z`.
        mu_r: f64,
        /// `d_x` \[m\]: half the patch length along x, `|M_y| ≤ d_x F_z`.
        dx: f64,
        /// `d_y` \[m\]: half the patch width along y, `|M_x| ≤ d_y F_z`.
        dy: f64,
    },
}

impl ContactModel {
    /// Number of force variables (3 or 6).
    pub fn dim(&self) -> usize {
        match self {
            ContactModel::Point { .. } => 3,
            ContactModel::Surface { .. } => 6,
        }
    }
    pub(crate) fn validate(&self, owner: &str) -> Result<(), crate::ConfigError> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        let good = match *self {
            ContactModel::Point { mu } => ok(mu),
            ContactModel::Surface { mu_t, mu_r, dx, dy } => {
                ok(mu_t) && ok(mu_r) && ok(dx) && ok(dy)
            }
        };
        if good {
            Ok(())
        } else {
            Err(crate::ConfigError::invalid(
                owner,
                format!("contact parameters {self:?} must be finite and non-negative"),
            ))
        }
    }
}

/// A contact on a model frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Name, for reports and errors.
    pub name: String,
    /// The frame (link) it is attached to.
    pub frame: String,
    /// The contact frame in `frame`'s coordinates (z along the normal, into the body).
    pub placement: Se3,
    /// Point or surface.
    pub model: ContactModel,
    /// Largest normal force \[N\], if bounded.
    pub max_normal_force: Option<f64>,
    /// Smallest normal force \[N\] (default 0: unilateral). A positive value keeps a grasp
    /// squeezing with a margin beyond the friction limit.
    pub min_normal_force: f64,
}

impl Contact {
    /// A contact at `frame`'s origin with its axes.
    pub fn new(name: &str, frame: &str, model: ContactModel) -> Contact {
        Contact {
            name: name.into(),
            frame: frame.into(),
            placement: Se3::identity(),
            model,
            max_normal_force: None,
            min_normal_force: 0.0,
        }
    }
    /// Number of inequality rows the contact adds to the QP.
    pub fn rows(&self) -> usize {
        constraint_rows(&self.model, self.max_normal_force.is_some())
    }
}

/// Number of rows [`write_contact_rows`] writes.
pub fn constraint_rows(model: &ContactModel, max_normal: bool) -> usize {
    let base = match model {
        ContactModel::Point { .. } => 5,
        ContactModel::Surface { .. } => 11,
    };
    base + usize::from(max_normal)
}

/// Writes `row ≥ 0` with `coeffs` on the variables starting at `col`.
fn put(
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
    coeffs: &[(usize, f64)],
) {
    for &(k, v) in coeffs {
        c[(row, col + k)] = v;
    }
    d[row] = 0.0;
}

/// Unilateral contact `F_z ≥ F_min` (`F_min = 0` for plain unilateral contact), with the
/// normal force at variable `col + fz`. Returns 1.
pub fn unilateral_rows(
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
    fz: usize,
    min: f64,
) -> usize {
    put(c, d, row, col, &[(fz, 1.0)]);
    d[row] = min;
    1
}

/// Friction pyramid `|F_x| ≤ μ F_z`, `|F_y| ≤ μ F_z` (4 rows) with the force `[F_x, F_y, F_z]`
/// at variables `col + f .. col + f + 3`. Returns 4.
pub fn friction_pyramid_rows(
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
    f: usize,
    mu: f64,
) -> usize {
    let (fx, fy, fz) = (f, f + 1, f + 2);
    put(c, d, row, col, &[(fz, mu), (fx, -1.0)]);
    put(c, d, row + 1, col, &[(fz, mu), (fx, 1.0)]);
    put(c, d, row + 2, col, &[(fz, mu), (fy, -1.0)]);
    put(c, d, row + 3, col, &[(fz, mu), (fy, 1.0)]);
    4
}

/// Maximum normal force `F_z ≤ F_max` (written `−F_z ≥ −F_max`), normal force at `col + fz`.
/// Returns 1.
pub fn max_force_rows(
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
    fz: usize,
    max: f64,
) -> usize {
    put(c, d, row, col, &[(fz, -1.0)]);
    d[row] = -max;
    1
}

/// The rectangular support polygon and rotational friction of eq. 10 for the wrench
/// `[M_x, M_y, M_z, F_x, F_y, F_z]` at variables `col .. col + 6`: `|M_x| ≤ d_y F_z`,
/// `|M_y| ≤ d_x F_z`, `|M_z| ≤ μ_r F_z` (6 rows). Returns 6.
#[allow(clippy::too_many_arguments)]
pub fn support_polygon_rows(
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
    dx: f64,
    dy: f64,
    mu_r: f64,
) -> usize {
    let fz = 5;
    put(c, d, row, col, &[(fz, dy), (0, -1.0)]);
    put(c, d, row + 1, col, &[(fz, dy), (0, 1.0)]);
    put(c, d, row + 2, col, &[(fz, dx), (1, -1.0)]);
    put(c, d, row + 3, col, &[(fz, dx), (1, 1.0)]);
    put(c, d, row + 4, col, &[(fz, mu_r), (2, -1.0)]);
    put(c, d, row + 5, col, &[(fz, mu_r), (2, 1.0)]);
    6
}

/// Every row of a contact (eq. 10 in full for a surface: unilateral `F_z ≥ min_normal`, friction
/// pyramid, support polygon, rotational friction; then the maximum normal force if given), for
/// its variables at `col`. The rows touched must be zero on entry outside the contact's columns.
/// Returns the number of rows written ([`constraint_rows`]).
pub fn write_contact_rows(
    model: &ContactModel,
    min_normal: f64,
    max_normal: Option<f64>,
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
    row: usize,
    col: usize,
) -> usize {
    let mut r = row;
    match *model {
        ContactModel::Point { mu } => {
            r += unilateral_rows(c, d, r, col, 2, min_normal);
            r += friction_pyramid_rows(c, d, r, col, 0, mu);
            if let Some(m) = max_normal {
                r += max_force_rows(c, d, r, col, 2, m);
            }
        }
        ContactModel::Surface { mu_t, mu_r, dx, dy } => {
            r += unilateral_rows(c, d, r, col, 5, min_normal);
            r += friction_pyramid_rows(c, d, r, col, 3, mu_t);
            r += support_polygon_rows(c, d, r, col, dx, dy, mu_r);
            if let Some(m) = max_normal {
                r += max_force_rows(c, d, r, col, 5, m);
            }
        }
    }
    r - row
}

/// Largest violation of eq. 10 (or the point-contact rows) by the wrench `w` (contact frame,
/// `[M; F]` for a surface, `[F]` for a point): `max(0, −(C w − d))` over the rows. Zero when the
/// wrench is admissible; for checks and reports.
pub fn contact_violation(
    model: &ContactModel,
    min_normal: f64,
    max_normal: Option<f64>,
    w: &[f64],
) -> f64 {
    let rows = constraint_rows(model, max_normal.is_some());
    let n = model.dim();
    let mut c = DMatrix::zeros(rows, n);
    let mut d = DVector::zeros(rows);
    write_contact_rows(model, min_normal, max_normal, &mut c, &mut d, 0, 0);
    let mut worst = 0.0f64;
    for r in 0..rows {
        let s: f64 = (0..n).map(|k| c[(r, k)] * w[k]).sum::<f64>() - d[r];
        worst = worst.max(-s);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: ContactModel = ContactModel::Surface {
        mu_t: 0.5,
        mu_r: 0.02,
        dx: 0.1,
        dy: 0.05,
    };

    /// Eq. 10 row by row: a wrench on every boundary at once is admissible; stepping past any
    /// one inequality is caught by exactly that amount.
    #[test]
    fn eq10_rows_are_the_paper_inequalities() {
        let fz = 10.0;
        // [Mx, My, Mz, Fx, Fy, Fz] with |Mx| = dy Fz, |My| = dx Fz, |Mz| = μr Fz, |Fx| = |Fy| = μ Fz.
        let edge = [0.5, -1.0, 0.2, -5.0, 5.0, fz];
        // Every violation below is a product of decimal data and a difference on values ≤ 11:
        // a rounding or two, at most ~1e-15 (measured ≤ 8e-17).
        assert!(contact_violation(&S, 0.0, None, &edge) < 1e-15);
        for k in 0..5 {
            let mut w = edge;
            w[k] *= 1.1;
            let v = contact_violation(&S, 0.0, None, &w);
            assert!(
                (v - 0.1 * edge[k].abs()).abs() < 1e-15,
                "component {k}: {v}"
            );
        }
        assert!(
            (contact_violation(&S, 0.0, None, &[0.0, 0.0, 0.0, 0.0, 0.0, -1.0]) - 1.0).abs()
                < 1e-15
        );
        // Normal force bounds.
        assert!(
            (contact_violation(&S, 2.0, None, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.5]) - 0.5).abs() < 1e-15
        );
        assert!((contact_violation(&S, 0.0, Some(8.0), &edge) - 2.0).abs() < 1e-15);
        assert_eq!(constraint_rows(&S, true), 12);
        let p = ContactModel::Point { mu: 0.3 };
        assert_eq!(constraint_rows(&p, false), 5);
        assert!(contact_violation(&p, 0.0, None, &[3.0, -3.0, 10.0]) < 1e-15);
        assert!((contact_violation(&p, 0.0, None, &[3.5, 0.0, 10.0]) - 0.5).abs() < 1e-15);
    }
}
