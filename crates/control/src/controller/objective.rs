//! Eq. 3-4: a task's force bounds as its rows' LCP bounds, and its motion objective as the
//! target accelerations of its rows.

use crate::state::{LevelState, ObjKind, TaskState};

/// Eq. 3-4: the motion objective as target accelerations of the selected rows.
pub(super) fn target_acceleration(t: &TaskState, lvl: &mut LevelState) {
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        lvl.xdd_per_mobility[r] = match t.objective {
            ObjKind::Stiffness => t.kp[s] * t.err[s] + t.kd[s] * (t.target_vel[s] - t.xd[s]),
            _ => 0.0,
        };
        lvl.xdd[r] = match t.objective {
            ObjKind::None | ObjKind::Spring => 0.0,
            ObjKind::Acceleration | ObjKind::Stiffness => t.target_acc[s],
            ObjKind::Velocity => t.target_acc[s] + t.kd[s] * (t.target_vel[s] - t.xd[s]),
            ObjKind::Gains => {
                t.target_acc[s] + t.kp[s] * t.err[s] + t.kd[s] * (t.target_vel[s] - t.xd[s])
            }
        };
    }
}

/// The force objective of a task's selected row `s` this cycle: the force set on it, plus the
/// spring-damper's `K e + D (v̄ − ẋ)` for a spring.
pub(super) fn force_objective(t: &TaskState, s: usize) -> f64 {
    match t.objective {
        ObjKind::Spring => t.force[s] + t.kp[s] * t.err[s] + t.kd[s] * (t.target_vel[s] - t.xd[s]),
        _ => t.force[s],
    }
}

/// A `Stiffness` row's target: `ẍ = ā + m K e + m D (v̄ − ẋ)`, with the row's mobility `m`, the
/// diagonal of the level's `Λ⁻¹` (once it is computed this cycle); for the rows of a stiffness
/// block, `ẍ_B = ā_B + M (K e + D (v̄ − ẋ))_B` with `M` the block's rows and columns of `Λ⁻¹`.
pub(super) fn scale_by_mobility(lvl: &mut LevelState) {
    if !lvl.stiffness_rows {
        return;
    }
    for r in 0..lvl.rows {
        if !lvl.in_block[r] {
            lvl.xdd[r] += lvl.os.lambda_inv[(r, r)] * lvl.xdd_per_mobility[r];
        }
    }
    for block in &lvl.blocks {
        for &r in block {
            let mut acc = 0.0;
            // A disabled task's rows carry no force: their springs act on nothing, not even
            // through the block's other rows.
            for &s in block.iter().filter(|&&s| lvl.motion[s]) {
                acc += lvl.os.lambda_inv[(r, s)] * lvl.xdd_per_mobility[s];
            }
            lvl.xdd[r] += acc;
        }
    }
}

/// Eq. 3: the bounds of a task's rows in its level: the task's force bounds while it has a
/// motion objective and is enabled, else `L = U = 0` (no force acts on the row: a task with no
/// objective or a spring carries only its force objective).
pub(super) fn set_row_bounds(t: &TaskState, lvl: &mut LevelState) {
    let moving = !matches!(t.objective, ObjKind::None | ObjKind::Spring) && t.enabled;
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        lvl.motion[r] = moving;
        lvl.lower[r] = if moving { t.lower[s] } else { 0.0 };
        lvl.upper[r] = if moving { t.upper[s] } else { 0.0 };
    }
}

/// Whether any moving row of the level has a finite bound (else the direct solve is final).
pub(super) fn update_finite_bounds(lvl: &mut LevelState) {
    lvl.finite_bounds = (0..lvl.rows)
        .any(|r| lvl.motion[r] && (lvl.lower[r].is_finite() || lvl.upper[r].is_finite()));
}
