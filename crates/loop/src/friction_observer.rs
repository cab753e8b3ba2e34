//! A friction observer for drives without a torque sensor (a waist on a plain current drive),
//! from what the control PC has: the estimated joint state, the torques it commanded and the
//! controller's model. Never the plant.
//!
//! Over one control period the model's residual
//! `r = H(q_{k−1}) (v_k − v_{k−1}) / Δt + b(q_{k−1}, v_{k−1}) − τ_{k−1}`, low-passed at
//! `bandwidth`, is what acted on the body besides the commanded torques `τ`: the drives'
//! friction and the external forces (the discrete form of a generalized-momentum observer).
//! At a drive without a torque sensor the commanded torque is its motor's, so its residual is
//! its friction plus its share `Jᵀ F` of the forces on the body. A person's forces on the
//! hands are also seen by the arms' joints, whose commanded torques are their links' (IJUs
//! with torque sensors): a least-squares force per hand from its arm's residuals,
//! `J_armᵀ F = r_arm` (the hand's linear rows), gives the hands' share at the observed joint,
//! and the rest is taken as its friction and cancelled on its next command, within a limit.
//! A force on the base has no `Jᵀ F` share at a joint above it, so a push on the base is not
//! mistaken for friction there (it still reaches the residual through the model's coupling
//! with the base's estimated acceleration, which lags the joints'). What the observer cancels
//! is everything the model does not explain at the joint: its friction, the slow part of the
//! board's own friction feed-forward (which the residual sees too: the two act as a fast and a
//! slow complement), model errors, and a load on the body that is not at a hand (a person
//! leaning on the torso), up to the limit.

use gid_rbd::{frame_jacobian, Data, Model, ReferenceFrame};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3};

/// The smallest ratio of the arm's `J Jᵀ` eigenvalues at which a hand's force is estimated
/// (a condition number of 10⁶; an arm straighter than that holds the compensation).
const SINGULAR: f64 = 1e-6;

/// See the module doc.
pub(crate) struct FrictionObserver {
    /// Velocity index and compensation limit [N·m] of each observed joint.
    joints: Vec<(usize, f64)>,
    /// Per hand frame: its frame id and the DOFs of its chain that have torque sensors.
    hands: Vec<(usize, Vec<usize>)>,
    /// The rows of the residual that are read: the observed joints' and the arms'.
    rows: Vec<usize>,
    /// `1 − exp(−bandwidth Δt)`.
    alpha: f64,
    dt: f64,
    h_prev: DMatrix<f64>,
    b_prev: DVector<f64>,
    v_prev: DVector<f64>,
    residual: DVector<f64>,
    jac: Matrix6xX<f64>,
    started: bool,
    /// Per observed joint: the hands' share of its residual, then its compensation [N·m].
    share: Vec<f64>,
    compensation: Vec<f64>,
}

impl FrictionObserver {
    /// An observer of `joints` (velocity index, compensation limit), the hands' forces taken
    /// from `hands` (frame id, torque-sensed DOFs of its chain), at `bandwidth` [rad/s] with a
    /// control period `dt` [s].
    pub(crate) fn new(
        model: &Model,
        joints: Vec<(usize, f64)>,
        hands: Vec<(usize, Vec<usize>)>,
        bandwidth: f64,
        dt: f64,
    ) -> FrictionObserver {
        let nv = model.nv;
        let mut rows: Vec<usize> = joints
            .iter()
            .map(|&(w, _)| w)
            .chain(hands.iter().flat_map(|(_, arm)| arm.iter().copied()))
            .collect();
        rows.sort_unstable();
        rows.dedup();
        FrictionObserver {
            rows,
            share: vec![0.0; joints.len()],
            compensation: vec![0.0; joints.len()],
            joints,
            hands,
            alpha: 1.0 - (-bandwidth * dt).exp(),
            dt,
            h_prev: DMatrix::zeros(nv, nv),
            b_prev: DVector::zeros(nv),
            v_prev: DVector::zeros(nv),
            residual: DVector::zeros(nv),
            jac: Matrix6xX::zeros(nv),
            started: false,
        }
    }

    /// One control period: the state `q`, `v` now, `data` with gid-rbd's rigid-body terms at
    /// that same state (the controller's, [`gid_control::Controller::data`]: `H` in `mass_matrix`, `b` in
    /// `nle`, the placements and joint Jacobians), and `tau`, the torques applied over the
    /// period that ended (with the compensation of the last call). A state or torque that is
    /// not finite restarts the observer with no compensation (nothing non-finite is kept).
    /// `hold`: the arms' commands were not their links' torques over the period (an IJU
    /// saturated), so the compensation is held where it was.
    pub(crate) fn update(
        &mut self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        hold: bool,
    ) {
        let finite = |x: &[f64]| x.iter().all(|x| x.is_finite());
        if !(finite(q) && finite(v) && finite(tau)) {
            self.reset();
            return;
        }
        if self.started {
            for &i in &self.rows {
                let hdv: f64 = v
                    .iter()
                    .zip(self.v_prev.iter())
                    .enumerate()
                    .map(|(j, (vj, pj))| self.h_prev[(i, j)] * (vj - pj))
                    .sum();
                let raw = hdv / self.dt + self.b_prev[i] - tau[i];
                self.residual[i] += self.alpha * (raw - self.residual[i]);
            }
        }
        self.b_prev.copy_from(&data.nle);
        self.h_prev.copy_from(&data.mass_matrix);
        self.v_prev.copy_from_slice(v);
        self.started = true;
        if hold {
            return;
        }
        self.share.fill(0.0);
        for (frame, arm) in &self.hands {
            frame_jacobian(
                model,
                data,
                *frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jac,
            );
            let lin = |jac: &Matrix6xX<f64>, k: usize| {
                Vector3::new(jac[(3, k)], jac[(4, k)], jac[(5, k)])
            };
            // (J Jᵀ) F = J r over the arm's DOFs.
            let mut a = Matrix3::zeros();
            let mut rhs = Vector3::zeros();
            for &k in arm {
                let c = lin(&self.jac, k);
                a += c * c.transpose();
                rhs += c * self.residual[k];
            }
            // An arm near a singularity cannot see a force along its stretched direction, which
            // would be taken for friction: hold the compensation while it is.
            let eig = a.symmetric_eigenvalues();
            let (lo, hi) = (eig.min(), eig.max());
            let Some(ai) = a.try_inverse().filter(|_| lo > SINGULAR * hi) else {
                return;
            };
            let f = ai * rhs;
            for (n, &(w, _)) in self.joints.iter().enumerate() {
                self.share[n] += lin(&self.jac, w).dot(&f);
            }
        }
        for (n, &(w, limit)) in self.joints.iter().enumerate() {
            let friction = self.residual[w] - self.share[n];
            self.compensation[n] = (-friction).clamp(-limit, limit);
        }
    }

    /// Forgets the state: no compensation until two periods have passed.
    pub(crate) fn reset(&mut self) {
        self.started = false;
        self.residual.fill(0.0);
        self.compensation.fill(0.0);
    }

    /// Adds the compensation to the commanded torques `tau` (controller velocity order).
    pub(crate) fn apply(&self, tau: &mut [f64]) {
        for (n, &(w, _)) in self.joints.iter().enumerate() {
            tau[w] += self.compensation[n];
        }
    }

    /// The observed joints' compensation [N·m], in their order.
    #[cfg(test)]
    pub(crate) fn compensation(&self) -> &[f64] {
        &self.compensation
    }
}

#[cfg(test)]
mod tests {
    use super::FrictionObserver;
    use gid_rbd::{aba, crba, frame_jacobian, gravity, integrate, nonlinear_effects};
    use gid_rbd::{Data, Model, ReferenceFrame};
    use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};

    /// What the controller's cycle leaves in its `Data` at `q`, `v` (`Controller::data`): `b`,
    /// then `H` with the placements and joint Jacobians.
    fn at<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> &'d Data {
        nonlinear_effects(model, data, q, v);
        crba(model, data, q);
        data
    }

    /// The two-armed robot's controller model.
    fn mobile21() -> gid_rbd::Model {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/mobile21.toml");
        gid_robot::RobotFile::load(root)
            .unwrap()
            .controller_model()
            .unwrap()
            .model
    }

    /// The two-armed robot's model driven through its own dynamics (explicit Euler at 1 kHz,
    /// the observer's discrete model, exact states) with gravity compensation, a constant
    /// friction torque on the waist, a force on the right palm and a push on the base (which
    /// reaches the waist's row only through the model's coupling with the base's
    /// acceleration): the observer's compensation converges to minus the waist's friction
    /// alone. Without the hand's share taken off, the palm's force would be read as waist
    /// friction. (Encoder quantisation, velocity filters and stiction are the closed loop's.)
    #[test]
    fn the_waist_s_friction_is_told_from_a_force_on_a_hand_and_a_push_on_the_base() {
        let model = mobile21();
        let nv = model.nv;
        let dof = |name: &str| model.joints[model.joint_id(name).unwrap()].v_index;
        let waist = dof("waist_pitch");
        let arm: Vec<usize> = [
            "r_shoulder_pitch",
            "r_shoulder_roll",
            "r_shoulder_yaw",
            "r_elbow_pitch",
            "r_elbow_yaw",
            "r_wrist_roll",
            "r_wrist_pitch",
        ]
        .iter()
        .map(|j| dof(j))
        .collect();
        let palm = model.frame_id("r_palm").unwrap();
        let base = model.frame_id("base_link").unwrap();
        let dt = 1e-3;
        let (friction, hand_force, push) = (
            0.4,
            Vector3::new(6.0, -3.0, 2.0),
            Vector3::new(20.0, 0.0, 0.0),
        );
        let run = |hands: Vec<(usize, Vec<usize>)>| {
            let mut obs = FrictionObserver::new(&model, vec![(waist, 2.0)], hands, 40.0, dt);
            let mut q = gid_rbd::neutral(&model);
            for (j, x) in [("r_shoulder_pitch", -0.6), ("r_elbow_pitch", -1.1)] {
                q[model.joints[model.joint_id(j).unwrap()].q_index] = x;
            }
            let mut v = DVector::zeros(nv);
            let mut tau = DVector::zeros(nv);
            let mut data = Data::new(&model);
            let mut ctrl_data = Data::new(&model);
            let mut jac = Matrix6xX::zeros(nv);
            for _ in 0..300 {
                let d = at(&model, &mut ctrl_data, &q, v.as_slice());
                obs.update(&model, d, &q, v.as_slice(), tau.as_slice(), false);
                // The command over the next period: gravity compensation plus the
                // compensation, as the loop applies it.
                tau.copy_from(gravity(&model, &mut data, &q));
                obs.apply(tau.as_mut_slice());
                // The plant: the command, the waist's friction, the palm's force and the push.
                let mut ext = DVector::zeros(nv);
                ext[waist] -= friction;
                gid_rbd::compute_joint_jacobians(&model, &mut data, &q);
                for (frame, f) in [(palm, hand_force), (base, push)] {
                    frame_jacobian(
                        &model,
                        &data,
                        frame,
                        ReferenceFrame::LocalWorldAligned,
                        &mut jac,
                    );
                    let w = Vector6::new(0.0, 0.0, 0.0, f.x, f.y, f.z);
                    ext += jac.transpose() * w;
                }
                let total = &tau + &ext;
                let qdd = aba(&model, &mut data, &q, v.as_slice(), total.as_slice(), None).clone();
                v += dt * qdd;
                let mut next = q.clone();
                integrate(&model, &q, (dt * &v).as_slice(), &mut next);
                q = next;
            }
            obs.compensation()[0]
        };
        // The friction acts as −0.4 N m on the waist: cancelled by +0.4.
        let with_hands = run(vec![(palm, arm)]);
        assert!(
            (with_hands - friction).abs() < 0.02,
            "compensation {with_hands} N m for a friction of {friction}"
        );
        // Without the arm's view of the palm's force, its share is taken for friction.
        let without = run(Vec::new());
        assert!(
            (without - friction).abs() > 0.2,
            "the palm's force did not reach the waist: {without}"
        );
    }

    /// A state that is not finite (an estimator fault) restarts the observer: no compensation,
    /// and nothing non-finite kept for the periods after it.
    #[test]
    fn a_non_finite_state_restarts_the_observer() {
        let model = mobile21();
        let waist = model.joints[model.joint_id("waist_pitch").unwrap()].v_index;
        let mut obs = FrictionObserver::new(&model, vec![(waist, 2.0)], Vec::new(), 40.0, 1e-3);
        let q = gid_rbd::neutral(&model);
        let v = vec![0.0; model.nv];
        // A torque the model does not explain: the observer cancels it (within the limit).
        let mut tau = gravity(&model, &mut Data::new(&model), &q).clone();
        tau[waist] += 1.0;
        let mut data = Data::new(&model);
        at(&model, &mut data, &q, &v);
        for _ in 0..50 {
            obs.update(&model, &data, &q, &v, tau.as_slice(), false);
        }
        assert!(obs.compensation()[0] > 0.5, "{:?}", obs.compensation());
        let mut bad = v.clone();
        bad[waist] = f64::NAN;
        obs.update(&model, &data, &q, &bad, tau.as_slice(), false);
        assert_eq!(obs.compensation(), &[0.0]);
        for _ in 0..3 {
            obs.update(&model, &data, &q, &v, tau.as_slice(), false);
            assert!(obs.compensation()[0].is_finite());
        }
    }
}
