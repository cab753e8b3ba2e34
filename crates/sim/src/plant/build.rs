//! Building the plant from the robot file: drives, ground contacts, the scene.

use gid_rbd::{BaseKind, Data, Force, Inertia, JointKind, ModelBuilder, Se3, Shape, UrdfOptions};
use gid_solve::DenseQp;
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

use super::ground::{rows_of, Contact, SoleGeom};
use super::scene_contacts::{ObjectGeom, PadForce, PadGeom};
use super::{Drive, ImuGeom, PlantError, PlantSettings, RobotPlant, Sensors};
use crate::actuator::{Actuator, Rng, TorqueSensor};
use crate::robot::actuator_params;
use crate::scene::ContactParams;
use gid_robot::{Base, RobotFile};

impl RobotPlant {
    /// Builds the plant from the robot file (read once by the caller, e.g. the closed loop), at
    /// the posture `initial` (joint name, value; others zero). A wheeled base stands on the
    /// floor at the origin, on its wheels and casters; a fixed base is bolted to the world at
    /// its URDF root; a free base starts with its root link above the origin, level, at the
    /// height that puts the lowest corner of its `[[sole]]`s on the floor (at the origin
    /// without soles).
    pub fn new(
        rf: &RobotFile,
        settings: PlantSettings,
        initial: &[(String, f64)],
    ) -> Result<Self, PlantError> {
        let file = rf.path.display().to_string();
        let base = match &rf.base {
            Base::Wheeled(_) => BaseKind::Free,
            Base::Fixed(_) => BaseKind::Fixed,
            Base::Free(_) => BaseKind::Free,
        };
        let um = rf.urdf_model(&UrdfOptions {
            base,
            locked_joints: vec![],
        })?;
        let mut model = um.model;
        for (key, x) in [
            ("mass_scale", settings.mass_scale),
            ("friction_scale", settings.friction_scale),
            ("dt", settings.dt),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(PlantError::Setup(format!(
                    "plant {key} = {x} must be finite and > 0"
                )));
            }
        }
        for inertia in model.inertias.iter_mut() {
            inertia.mass *= settings.mass_scale;
            inertia.rot *= settings.mass_scale;
        }
        // Drives for every movable joint but the base.
        let mut drives = Vec::new();
        for (k, j) in model.joints.iter().enumerate().skip(1) {
            if matches!(j.kind, JointKind::Free | JointKind::Planar) {
                continue;
            }
            let class = rf.actuator_of(&j.name).ok_or_else(|| {
                PlantError::Setup(format!(
                    "{file}: joint '{}' has no entry in [joints]",
                    j.name
                ))
            })?;
            let params = actuator_params(class, settings.friction_scale);
            let actuator = Actuator::new(params).map_err(|source| PlantError::Actuator {
                joint: j.name.clone(),
                source,
            })?;
            let sensor = class.torque_sensor.then(|| {
                TorqueSensor::new(
                    &params,
                    settings.seed.wrapping_mul(7919).wrapping_add(k as u64),
                )
            });
            drives.push(Drive {
                name: j.name.clone(),
                q_index: j.q_index,
                v_index: j.v_index,
                actuator,
                sensor,
                tau: 0.0,
            });
        }
        // Contacts from the collision primitives: the wheels' cylinders, the casters' spheres.
        let mut contacts = Vec::new();
        let mut casters = Vec::new();
        if let Some(w) = rf.wheels() {
            for wheel in [&w.left_joint, &w.right_joint] {
                let body = model.joint_id(wheel).ok_or_else(|| {
                    PlantError::Setup(format!("wheel joint '{wheel}' is not in the URDF"))
                })?;
                let radius = um
                    .collisions
                    .iter()
                    .find_map(|c| match (c.link == model.body_names[body], &c.shape) {
                        (true, Shape::Cylinder { radius, .. }) => Some(*radius),
                        _ => None,
                    })
                    .unwrap_or(w.radius);
                contacts.push(Contact::Wheel { body, radius });
            }
            for name in &w.casters {
                let radius = um
                    .collisions
                    .iter()
                    .find_map(|c| match (&c.shape, c.link == *name) {
                        (Shape::Sphere { radius }, true) => Some(*radius),
                        _ => None,
                    })
                    .ok_or_else(|| {
                        PlantError::Setup(format!("caster '{name}' has no collision sphere"))
                    })?;
                let frame = model
                    .frame_id(name)
                    .ok_or_else(|| PlantError::Setup(format!("caster '{name}' has no frame")))?;
                casters.push((frame, radius));
            }
        }
        let wheel_rows: usize = contacts.iter().map(rows_of).sum();
        let wheels = contacts
            .iter()
            .filter(|c| matches!(c, Contact::Wheel { .. }))
            .count();
        let wheel_in = contacts.len() + 4 * wheels;
        // The scene: the object appended on its own free joint, pads resolved on their links.
        let mut object = None;
        let mut supports = Vec::new();
        let mut pads = Vec::new();
        let mut contact_params = ContactParams::default();
        if let Some(scene) = &settings.scene {
            let o = &scene.object;
            contact_params = scene.contact;
            contact_params.validate().map_err(PlantError::Setup)?;
            if !(o.mass.is_finite()
                && o.mass > 0.0
                && o.size.iter().all(|x| x.is_finite() && *x > 0.0))
            {
                return Err(PlantError::Setup(format!(
                    "object '{}': mass {} and size {:?} must be positive",
                    o.name,
                    o.mass,
                    o.size.as_slice()
                )));
            }
            for p in &scene.pads {
                let f = model.require_frame(&p.link)?;
                let frame = &model.frames[f];
                let n = p.normal.try_normalize(1e-9);
                let u = n.map(|n| p.axis - n * n.dot(&p.axis));
                let (n, u) = match (n, u.and_then(|u| u.try_normalize(1e-9))) {
                    (Some(n), Some(u)) => (n, u),
                    _ => {
                        return Err(PlantError::Setup(format!(
                        "pad on '{}': normal {:?} and axis {:?} must be non-zero and not parallel",
                        p.link,
                        p.normal.as_slice(),
                        p.axis.as_slice()
                    )))
                    }
                };
                if !(p.half_side.is_finite() && p.half_side > 0.0) {
                    return Err(PlantError::Setup(format!(
                        "pad on '{}': half side {} must be positive",
                        p.link, p.half_side
                    )));
                }
                let w = n.cross(&u);
                let mut points = [Vector3::zeros(); 4];
                for (k, pt) in points.iter_mut().enumerate() {
                    let (a, b) = (
                        if k & 1 == 1 { 1.0 } else { -1.0 },
                        if k & 2 == 2 { 1.0 } else { -1.0 },
                    );
                    let local = p.centre + (u * a + w * b) * p.half_side;
                    *pt = frame.placement.act_point(&local);
                }
                pads.push(PadGeom {
                    body: frame.body,
                    points,
                    centre: frame.placement.act_point(&p.centre),
                });
            }
            for s in &scene.supports {
                if !s.size.iter().all(|x| x.is_finite() && *x > 0.0) {
                    return Err(PlantError::Setup(format!(
                        "support '{}': size {:?} must be positive",
                        s.name,
                        s.size.as_slice()
                    )));
                }
                supports.push((s.centre, s.size * 0.5));
            }
            let inertia = Inertia::solid_box(o.mass, [o.size.x, o.size.y, o.size.z]);
            let mut mb = ModelBuilder::from_model(model);
            let body = mb.add_body(
                0,
                &format!("{}_joint", o.name),
                JointKind::Free,
                Se3::identity(),
                &o.name,
                inertia,
            )?;
            model = mb.build()?;
            let j = &model.joints[body];
            object = Some(ObjectGeom {
                body,
                q_index: j.q_index,
                v_index: j.v_index,
                half: o.size * 0.5,
            });
        }
        let (soles, imu) = resolve_soles_and_imu(rf, &model, settings.seed)?;
        let max_points = 4 * soles.len()
            + 4 * pads.len()
            + if object.is_some() {
                8 * supports.len()
            } else {
                0
            };
        let rows = wheel_rows + 2 * max_points;
        let n_in = wheel_in + 8 * max_points;
        let data = Data::new(&model);
        let mut q = gid_rbd::neutral(&model);
        if let Some(w) = rf.wheels() {
            q[2] = w.radius;
        }
        for (name, angle) in initial {
            let j = model.require_joint(name)?;
            q[model.joints[j].q_index] = *angle;
        }
        if matches!(rf.base, Base::Free(_)) && !soles.is_empty() {
            let mut data = Data::new(&model);
            gid_rbd::forward_kinematics(&model, &mut data, &q);
            let lowest = soles
                .iter()
                .flat_map(|s| s.corners.iter().map(|c| data.o_m_i[s.body].act_point(c).z))
                .fold(f64::INFINITY, f64::min);
            q[2] -= lowest;
        }
        if let (Some(o), Some(scene)) = (&object, &settings.scene) {
            let pose = &scene.object.pose;
            let quat = gid_rbd::quaternion_from_rotation(&pose.rot);
            q[o.q_index..o.q_index + 3].copy_from_slice(pose.trans.as_slice());
            q[o.q_index + 3..o.q_index + 7].copy_from_slice(quat.as_slice());
        }
        let nv = model.nv;
        let nb = model.nbodies();
        let casters_n = casters.len();
        let mut plant = RobotPlant {
            data,
            settings,
            v: vec![0.0; nv],
            q,
            t: 0.0,
            drives,
            contacts,
            casters,
            interactions: Vec::new(),
            fext: vec![Force::zero(); nb],
            tau: vec![0.0; nv],
            object,
            supports,
            active: Vec::with_capacity(max_points),
            pad_forces: vec![PadForce::default(); pads.len()],
            pads,
            contact_params,
            support_force: Vector3::zeros(),
            wheel_rows,
            wheel_in,
            jc: DMatrix::zeros(rows, nv),
            j6: Matrix6xX::zeros(nv),
            j6b: Matrix6xX::zeros(nv),
            os_cache: vec![None; rows + 1],
            g: DMatrix::zeros(rows, rows),
            b: DVector::zeros(rows),
            cin: DMatrix::zeros(n_in, rows),
            din: DVector::zeros(n_in),
            qp: DenseQp::new(rows, 0, n_in),
            lambda: DVector::zeros(rows),
            x: vec![0.0; nv],
            zero: vec![0.0; nv],
            q_prev: vec![0.0; 0],
            v_prev: vec![0.0; nv],
            acc: vec![0.0; nv],
            contact_forces: vec![Vector3::zeros(); 4],
            contact_list: Vec::with_capacity(wheel_rows / 3 + casters_n + max_points),
            wheel_geom: vec![(0, Vector3::zeros(), [Vector3::zeros(); 3]); wheel_rows / 3],
            caster_points: vec![(0, Vector3::zeros(), Vector3::zeros()); casters_n],
            sole_names: rf.soles.iter().map(|s| s.name.clone()).collect(),
            soles,
            imu,
            contact_failures: 0,
            sensors: Sensors::default(),
            model,
        };
        plant.q_prev = plant.q.clone();
        plant.build_friction_rows();
        plant.preload_drives();
        plant.read_sensors();
        Ok(plant)
    }

    /// Winds each drive's spring to hold its link against gravity at the initial posture, so the
    /// run starts at rest instead of with a jolt.
    fn preload_drives(&mut self) {
        let g = gid_rbd::gravity(&self.model, &mut self.data, &self.q).clone();
        for d in &mut self.drives {
            let k = d.actuator.params().sensor_stiffness;
            let q = self.q[d.q_index];
            d.actuator
                .set_state(q + g[d.v_index] / k, 0.0, g[d.v_index]);
        }
    }
}

/// The robot file's soles and IMU on the plant's model (their frames resolved on bodies); the
/// IMU's gyro bias drawn from `seed`.
fn resolve_soles_and_imu(
    rf: &RobotFile,
    model: &gid_rbd::Model,
    seed: u64,
) -> Result<(Vec<SoleGeom>, Option<ImuGeom>), PlantError> {
    let mut soles = Vec::new();
    for s in &rf.soles {
        let f = model.frame_id(&s.link).ok_or_else(|| {
            PlantError::Setup(format!("[[sole]] '{}': no link '{}'", s.name, s.link))
        })?;
        let frame = &model.frames[f];
        soles.push(SoleGeom {
            body: frame.body,
            corners: s.corners().map(|c| frame.placement.act_point(&c)),
            mu: s.friction,
            stiffness: s.stiffness,
            damping: s.damping,
        });
    }
    let imu = match &rf.imu {
        None => None,
        Some(i) => {
            let f = model
                .frame_id(&i.link)
                .ok_or_else(|| PlantError::Setup(format!("[imu]: no link '{}'", i.link)))?;
            let frame = &model.frames[f];
            let mut rng = Rng::new(seed.wrapping_mul(104_729).wrapping_add(17));
            let mut bias = Vector3::zeros();
            for b in bias.iter_mut() {
                *b = i.gyro_bias * (2.0 * rng.uniform() - 1.0);
            }
            Some(ImuGeom {
                body: frame.body,
                rot: frame.placement.rot,
                gyro_noise: i.gyro_noise,
                orientation_noise: i.orientation_noise,
                bias,
                rng,
            })
        }
    };
    Ok((soles, imu))
}
