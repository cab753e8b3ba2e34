//! `[[sole]]`, `[imu]` and `[base] stance` of a robot file: read, and refused with the key and
//! the frame at fault named.

use gid_robot::RobotFile;

const URDF: &str = r#"<robot name="biped"><link name="pelvis"><inertial><mass value="5"/>
<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

fn read(extra: &str) -> Result<RobotFile, String> {
    // One directory per call: the tests run in parallel.
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("gid-robot-contacts-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("biped.urdf"), URDF).map_err(|e| e.to_string())?;
    let text = format!("urdf = \"biped.urdf\"\n{extra}");
    RobotFile::from_toml_str(&text, "biped.toml".as_ref(), &dir).map_err(|e| e.to_string())
}

const SOLE: &str = r#"
[[sole]]
name = "foot"
link = "pelvis"
size = [0.2, 0.1]
friction = 0.5
stiffness = 1e5
damping = 100.0
"#;

#[test]
fn soles_and_an_imu_are_read() {
    let rf = read(&format!(
        "[base]\nkind = \"free\"\nstance = [\"pelvis\"]\n[joints]\n{SOLE}\n[imu]\nlink = \"pelvis\"\ngyro_noise = 0.001\n"
    ))
    .unwrap();
    assert_eq!(rf.soles.len(), 1);
    let c = rf.soles[0].corners();
    // A 0.2 × 0.1 rectangle about the frame's origin.
    assert_eq!(c[0], nalgebra::Vector3::new(-0.1, -0.05, 0.0));
    assert_eq!(c[2], nalgebra::Vector3::new(0.1, 0.05, 0.0));
    assert_eq!(rf.imu.as_ref().map(|i| i.gyro_noise), Some(0.001));
}

#[test]
fn a_sole_on_a_missing_link_is_refused_naming_it() {
    let text = SOLE.replace("link = \"pelvis\"", "link = \"heel\"");
    let e = read(&format!("[base]\nkind = \"free\"\n[joints]\n{text}")).unwrap_err();
    assert!(
        e.contains("biped.toml") && e.contains("'foot'") && e.contains("'heel'"),
        "{e}"
    );
}

#[test]
fn unphysical_sole_values_are_refused_naming_the_key() {
    let text = SOLE.replace("friction = 0.5", "friction = -0.5");
    let e = read(&format!("[base]\nkind = \"free\"\n[joints]\n{text}")).unwrap_err();
    assert!(e.contains("friction") && e.contains("-0.5"), "{e}");
}

#[test]
fn a_stance_estimate_without_an_imu_is_refused() {
    let e = read(&format!(
        "[base]\nkind = \"free\"\nstance = [\"pelvis\"]\n[joints]\n{SOLE}"
    ))
    .unwrap_err();
    assert!(e.contains("stance") && e.contains("[imu]"), "{e}");
}

#[test]
fn soles_on_a_fixed_base_are_refused() {
    let e = read(&format!("[base]\nkind = \"fixed\"\n[joints]\n{SOLE}")).unwrap_err();
    assert!(e.contains("[[sole]]") && e.contains("free"), "{e}");
}
