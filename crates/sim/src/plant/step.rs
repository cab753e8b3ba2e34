//! One step of the plant: actuation, smooth dynamics, contacts, positions (the order of the
//! module documentation of [`super`]).

use gid_rbd::{
    crba, factorize_mass_matrix, integrate, normalize, rnea_with_forces, solve_mass_matrix,
    update_frame_placements, OperationalSpace,
};
use gid_solve::{QpProblem, QpStatus};

use super::RobotPlant;
use crate::scene::{OCTAGON, OCTAGON_APOTHEM};

impl RobotPlant {
    /// Advances the plant by one step.
    pub fn step(&mut self) {
        let h = self.settings.dt;
        // 1. Drives against their links held at the step's start.
        self.tau.iter_mut().for_each(|t| *t = 0.0);
        for d in &mut self.drives {
            let (q, qd) = (self.q[d.q_index], self.v[d.v_index]);
            let sub = d.actuator.params().substep;
            let n = (h / sub).round().max(1.0) as usize;
            let mut acc = 0.0;
            for _ in 0..n {
                acc += d.actuator.substep(q, qd, h / n as f64);
            }
            d.tau = acc / n as f64;
            self.tau[d.v_index] = d.tau;
        }
        self.apply_interactions();
        self.caster_forces();
        self.scene_contacts();
        self.sole_contacts();
        let m = &self.model;
        self.v_prev.copy_from_slice(&self.v);
        // 2. Smooth dynamics. Each drive's spring-damper acts on its link implicitly in the
        // step's velocity change: `(H + h c + h² k) Δv = h (τ̄ − b)`, with τ̄ the spring torque
        // the drive delivered with the link held (the link receives `τ̄ − (c + h k) Δv`).
        // Explicitly (`H Δv`), a mode of tiny inertia on stiff springs is unstable once
        // `h² k / m > 4` (or `h c / m > 2`), and the body makes such modes itself: with an arm
        // stretched, shoulder yaw and elbow yaw turn nearly the same axis, and their difference
        // moves only the upper arm about its length. Implicitly every mode is stable. Within one
        // step a light link then answers a force as if heavier by `h c + h² k` (at 250 µs up to
        // 2.8× for an elbow yaw link at the reaching posture, a few % for the wrists), which
        // is still small against the rotor inertia its spring ties it to over a few steps:
        // the interaction checks move by under 0.5 mm.
        crba(m, &mut self.data, &self.q);
        for d in &self.drives {
            let p = d.actuator.params();
            self.data.mass_matrix[(d.v_index, d.v_index)] +=
                h * p.sensor_damping + h * h * p.sensor_stiffness;
        }
        factorize_mass_matrix(m, &mut self.data);
        let b = rnea_with_forces(m, &mut self.data, &self.q, &self.v, &self.zero, &self.fext);
        for k in 0..m.nv {
            self.x[k] = self.tau[k] - b[k];
        }
        solve_mass_matrix(m, &self.data, &mut self.x);
        for k in 0..m.nv {
            self.v[k] += h * self.x[k];
        }
        // 3. Contacts.
        self.solve_contacts();
        // 4. Positions.
        for k in 0..self.model.nv {
            self.x[k] = self.v[k] * h;
        }
        self.q_prev.copy_from_slice(&self.q);
        integrate(&self.model, &self.q_prev, &self.x, &mut self.q);
        normalize(&self.model, &mut self.q);
        for k in 0..self.model.nv {
            self.acc[k] = (self.v[k] - self.v_prev[k]) / h;
        }
        self.t += h;
        self.read_sensors();
    }

    fn solve_contacts(&mut self) {
        let h = self.settings.dt;
        self.contact_list.clear();
        gid_rbd::fill_joint_jacobians(&self.model, &mut self.data);
        update_frame_placements(&self.model, &mut self.data);
        let row = self.wheel_rows();
        let row = self.scene_rows(row);
        let m = &self.model;
        let n = row;
        if n == 0 {
            // Nothing touches (a fixed base with no scene): v* stands.
            return;
        }
        // Inequalities: the wheels' rows are fixed; each point's octagon bounds its impulse by
        // its normal force, `|d · λ_t| ≤ μ f_n h cos(π/8)`.
        let mut r_in = self.wheel_in;
        for (i, c) in self.active.iter().enumerate() {
            let col = self.wheel_rows + 2 * i;
            let bound = c.mu * c.f_n * h * OCTAGON_APOTHEM;
            for &(dx, dy) in &OCTAGON {
                for s in [1.0, -1.0] {
                    for k in 0..n {
                        self.cin[(r_in, k)] = 0.0;
                    }
                    self.cin[(r_in, col)] = -s * dx;
                    self.cin[(r_in, col + 1)] = -s * dy;
                    self.din[r_in] = -bound;
                    r_in += 1;
                }
            }
        }
        // b += J_c v*.
        for r in 0..n {
            let mut acc = 0.0;
            for col in 0..m.nv {
                acc += self.jc[(r, col)] * self.v[col];
            }
            self.b[r] += acc;
        }
        let os = self.os_cache[n].get_or_insert_with(|| OperationalSpace::new(m, n));
        os.compute_inverse_inertia(m, &self.data, &self.jc);
        for i in 0..n {
            for k in 0..n {
                self.g[(i, k)] = os.lambda_inv[(i, k)];
            }
            self.g[(i, i)] += self.settings.softness;
        }
        let problem = QpProblem::new(self.g.view((0, 0), (n, n)), self.b.rows(0, n))
            .with_inequalities(self.cin.view((0, 0), (r_in, n)), self.din.rows(0, r_in));
        let ok = match self.qp.solve(&problem) {
            Ok(sol) if sol.status == QpStatus::Solved => {
                self.lambda.rows_mut(0, n).copy_from(&sol.x);
                true
            }
            _ => false,
        };
        if !ok {
            self.contact_failures += 1;
            self.lambda.fill(0.0);
        }
        // v += H⁻¹ J_cᵀ λ.
        for col in 0..m.nv {
            let mut acc = 0.0;
            for r in 0..n {
                acc += self.jc[(r, col)] * self.lambda[r];
            }
            self.x[col] = acc;
        }
        solve_mass_matrix(m, &self.data, &mut self.x);
        for k in 0..m.nv {
            self.v[k] += self.x[k];
        }
        // Contact forces for the record.
        let r = self.record_wheel_forces();
        self.record_scene_forces(r);
    }
}
