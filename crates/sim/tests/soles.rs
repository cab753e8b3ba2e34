//! Soles on the floor (`[[sole]]` of the robot file): a 10 kg box on a free base standing on
//! the four corners of its bottom face. At rest the floor carries exactly its weight, a quarter
//! on each corner, and the corners sink by `m g / (4 k)`; pushed sideways by less than the
//! friction cone holds it sticks, pushed by more it slides with the acceleration Coulomb's law
//! leaves, `F / m − μ' g`. The cone is the octagon inscribed in the circle of radius `μ f_n`
//! (`gid_sim::scene`), so along a sole's x axis (one of its facet normals) the friction bound is
//! `μ' = μ cos(π/8)`: the box sticks below `μ' m g` and slides above it.

use gid_sim::plant::{ContactKind, Interaction, PlantSettings, Profile, Push, RobotPlant};
use nalgebra::Vector3;

const MASS: f64 = 10.0;
const MU: f64 = 0.5;
const K: f64 = 1e5;
const G: f64 = 9.81;

fn box_plant(imu: &str) -> RobotPlant {
    let dir = std::env::temp_dir().join(format!("gid-soles-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A uniform box 0.3 × 0.2 × 0.1 m, its origin at its centre.
    let (a, b, c) = (0.3f64, 0.2f64, 0.1f64);
    let i = |x: f64, y: f64| MASS * (x * x + y * y) / 12.0;
    let urdf = format!(
        r#"<robot name="box"><link name="box"><inertial><mass value="{MASS}"/>
        <inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#,
        i(b, c),
        i(a, c),
        i(a, b)
    );
    std::fs::write(dir.join("box.urdf"), urdf).unwrap();
    // Damping 1000 N s/m per corner: the box bounces at sqrt(4 k / m) = 200 rad/s with a
    // damping ratio of 4 c / (2 sqrt(4 k m)) = 0.5.
    let text = format!(
        r#"urdf = "box.urdf"
[base]
kind = "free"
[joints]
[[sole]]
name = "bottom"
link = "box"
centre = [0.0, 0.0, -0.05]
size = [0.3, 0.2]
friction = {MU}
stiffness = {K}
damping = 1000.0
{imu}
"#
    );
    let rf = gid_robot::RobotFile::from_toml_str(&text, "box.toml".as_ref(), &dir).unwrap();
    RobotPlant::new(&rf, PlantSettings::default(), &[]).unwrap()
}

fn run(p: &mut RobotPlant, seconds: f64) {
    for _ in 0..(seconds / p.dt()).round() as usize {
        p.step();
    }
}

fn sole_forces(p: &RobotPlant) -> Vec<Vector3<f64>> {
    p.contacts()
        .iter()
        .filter(|c| c.kind == ContactKind::Sole)
        .map(|c| c.force)
        .collect()
}

#[test]
fn a_box_at_rest_on_its_four_corners_carries_its_weight() {
    let mut p = box_plant("");
    // Placed with its lowest corner on the floor: the half height from the sole's geometry,
    // round-off.
    assert!((p.q()[2] - 0.05).abs() < 1e-12, "start height {}", p.q()[2]);
    run(&mut p, 1.0);
    let f = sole_forces(&p);
    assert_eq!(f.len(), 4, "corners touching");
    let total: Vector3<f64> = f.iter().sum();
    let w = MASS * G;
    // The bounce (200 rad/s at ζ = 0.5) is down by e^{−100} after 1 s: Newton's law at rest,
    // to round-off; 1e-6 of the weight is well above it.
    assert!(
        (total.z - w).abs() < 1e-6 * w,
        "floor carries {} N of {w} N",
        total.z
    );
    // Nothing pushes sideways: round-off of the friction rows.
    assert!(total.xy().norm() < 1e-9 * w, "tangential {:?}", total.xy());
    // The centre of mass over the sole's centre: a quarter each by symmetry, as above.
    for c in &f {
        assert!((c.z - w / 4.0).abs() < 1e-6 * w, "corner carries {} N", c.z);
    }
    let sink = 0.05 - p.q()[2];
    // m g / 4k = 0.25 mm, the bounce gone as above: round-off on positions O(0.05 m).
    assert!((sink - w / (4.0 * K)).abs() < 1e-8, "sank {sink} m");
    assert_eq!(p.contact_name(&p.contacts()[0]), "bottom");
    assert_eq!(p.contact_link(&p.contacts()[0]), "box");
    assert_eq!(p.contact_failures(), 0);
}

/// Pushes the settled box along x with `ratio · μ' m g` at its centre from 0.5 s and returns
/// its velocity at 1.0 s and at 1.5 s [m/s] and the distance it moved [m].
fn push(ratio: f64) -> (f64, f64, f64) {
    let mut p = box_plant("");
    run(&mut p, 0.5);
    let x0 = p.q()[0];
    let mu_eff = MU * (std::f64::consts::PI / 8.0).cos();
    let force = Vector3::new(ratio * mu_eff * MASS * G, 0.0, 0.0);
    p.add_interaction(&Interaction {
        link: "box".into(),
        point: Vector3::zeros(),
        push: Push::Wrench {
            force,
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: 0.5,
            duration: 10.0,
            ramp: 0.05,
        },
    })
    .unwrap();
    run(&mut p, 0.5);
    let v1 = p.v()[3];
    run(&mut p, 0.5);
    let v2 = p.v()[3];
    (v1, v2, p.q()[0] - x0)
}

#[test]
fn a_box_pushed_below_the_friction_bound_sticks() {
    let ratio = 0.95;
    let (_, v, dx) = push(ratio);
    // The push at the centre, 5 cm above the friction at the bottom face, tips the box on its
    // corner springs by θ = F · 0.05 / (4 k 0.15²) (pitch, corners at x = ±0.15 m): its centre
    // moves θ · 0.05 forward while the corners hold. The QP's softness lets a held contact
    // creep at ε λ / h (≈ 0.3 µm/s here) on top of that: measured 0.30 µm beyond the rocking's
    // 12 µm after the push's first second, at 0.30 µm/s; 1 µm and 1 µm/s.
    let mu_eff = MU * (std::f64::consts::PI / 8.0).cos();
    let theta = ratio * mu_eff * MASS * G * 0.05 / (4.0 * K * 0.15 * 0.15);
    let rocking = theta * 0.05;
    assert!(
        (dx - rocking).abs() < 1e-6 && v.abs() < 1e-6,
        "moved {dx} m (rocking alone {rocking} m), at {v} m/s"
    );
}

#[test]
fn a_box_pushed_above_the_friction_bound_slides_as_coulomb_says() {
    let ratio = 1.2;
    let (v1, v2, dx) = push(ratio);
    let mu_eff = MU * (std::f64::consts::PI / 8.0).cos();
    let expected = (ratio - 1.0) * mu_eff * G;
    let a = (v2 - v1) / 0.5;
    // Sliding at `expected` (0.91 m/s²) for the second after the push's 0.05 s ramp: about
    // ½ a t² = 0.43 m; 5 cm is a slide, not the rocking's micrometres.
    assert!(dx > 0.05, "moved only {dx} m");
    // Between 1.0 s and 1.5 s force and friction are constant: the velocity grows linearly,
    // up to the QP's softness (the creep ε λ / h above); 1 %.
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "acceleration {a} m/s², Coulomb {expected}"
    );
}

#[test]
fn the_imu_reads_the_link_with_its_bias_and_noise() {
    let imu =
        "[imu]\nlink = \"box\"\ngyro_bias = 0.01\ngyro_noise = 0.002\norientation_noise = 0.001";
    let mut p = box_plant(imu);
    run(&mut p, 0.5);
    // At rest: the gyro's mean over many samples is its bias (within ±0.01 per axis), the
    // spread its noise; the orientation is level within the noise.
    let n = 2000;
    let mut mean = Vector3::zeros();
    let mut sq = 0.0;
    let mut tilt: f64 = 0.0;
    for _ in 0..n {
        p.step();
        let r = p.sensors().imu.unwrap();
        mean += r.angular_velocity / n as f64;
        sq += r.angular_velocity.norm_squared() / n as f64;
        tilt = tilt.max((r.orientation * Vector3::z() - Vector3::z()).norm());
    }
    // The bias is drawn within ±0.01; the mean of 2000 samples of 0.002 noise is off it by
    // σ / √n = 4.5e-5 (seeded: the draw is fixed): 1e-4.
    assert!(mean.iter().all(|b| b.abs() <= 0.01 + 1e-4), "bias {mean:?}");
    // A drawn bias: a norm under 1e-3 from three uniform ±0.01 axes is a 5e-4 chance, and
    // the seed fixes the draw.
    assert!(mean.norm() > 1e-3, "no bias drawn: {mean:?}");
    let spread = (sq - mean.norm_squared()).max(0.0).sqrt() / 3f64.sqrt();
    // The spread of 3 × 2000 samples has a relative standard error 1 / √(2 · 6000) = 0.9 %;
    // 15 % (3e-4) is loose.
    assert!((spread - 0.002).abs() < 0.0003, "gyro noise {spread}");
    // Two tilt axes of 1 mrad noise each: 6 σ of their norm over the 2000 samples.
    assert!(tilt < 6.0 * 0.001 * 2f64.sqrt(), "tilt {tilt}");
}

#[test]
fn the_centre_of_mass_of_the_box_is_its_centre() {
    let mut p = box_plant("");
    run(&mut p, 0.2);
    let c = p.center_of_mass();
    let q = p.q().to_vec();
    // A uniform box's centre of mass at its origin: round-off of the placement.
    assert!(
        (c - Vector3::new(q[0], q[1], q[2])).norm() < 1e-12,
        "{c:?} vs {:?}",
        &q[..3]
    );
}
