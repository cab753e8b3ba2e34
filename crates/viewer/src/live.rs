//! [`LivePage`]: the page of `gid serve`, the replay page in live mode.
//!
//! The page is built from a one-frame [`Replay`] that declares every track the live frames will
//! fill (arrows, targets, the centre of mass, series), plus the live settings; the server then
//! sends one state message per frame over a WebSocket (`live.ws`), whose body poses come from
//! [`LivePage::poses`] in the page's body order. The message shapes are documented in
//! `src/page.js` (`onState`).

use gid_rbd::{quaternion_from_rotation, Data, Model};
use serde_json::Value;

use crate::error::ViewerError;
use crate::render::render_page;
use crate::replay::Replay;
use crate::visuals::UrdfVisuals;

/// The live page and the bodies whose poses each live frame carries.
#[derive(Clone, Debug)]
pub struct LivePage {
    /// The page (self-contained; it opens a WebSocket to the server that served it).
    pub html: String,
    bodies: Vec<usize>,
}

impl LivePage {
    /// Renders the live page of `replay`'s first frame. `settings` goes to the page as
    /// `live`: `ws` (the WebSocket path), `speeds` (the speed menu), `stiffness` (`value`,
    /// `min`, `max` [N/m]), `scale` (`force` [N], `torque` [N·m]: the arrow drawn 0.45 m long),
    /// `window_s` (the strip chart's span [s]).
    pub fn new(
        replay: &Replay,
        model: &Model,
        visuals: &UrdfVisuals,
        settings: &Value,
    ) -> Result<LivePage, ViewerError> {
        for key in ["ws", "speeds", "stiffness", "scale", "window_s"] {
            if settings.get(key).is_none() {
                return Err(ViewerError::Replay(format!(
                    "the live settings have no '{key}'"
                )));
            }
        }
        let (html, bodies) = render_page(replay, model, visuals, Some(settings))?;
        Ok(LivePage { html, bodies })
    }

    /// The model's bodies the page draws, in its order.
    pub fn bodies(&self) -> &[usize] {
        &self.bodies
    }

    /// The world poses of the page's bodies from `data` (after forward kinematics of the
    /// page's model): positions `[x, y, z]` and quaternions `[x, y, z, w]`, body after body,
    /// written over `pos` and `quat`.
    pub fn poses(&self, data: &Data, pos: &mut Vec<f64>, quat: &mut Vec<f64>) {
        pos.clear();
        quat.clear();
        for &b in &self.bodies {
            let x = &data.o_m_i[b];
            pos.extend(x.trans.iter());
            quat.extend(quaternion_from_rotation(&x.rot).iter());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gid_rbd::{forward_kinematics, BaseKind, UrdfOptions};
    use serde_json::json;

    #[test]
    fn the_live_page_carries_its_settings_and_the_poses_are_the_bodies_kinematics() {
        let urdf =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.urdf");
        let options = UrdfOptions {
            base: BaseKind::Free,
            locked_joints: vec![],
        };
        let model = Model::from_urdf_file(&urdf, &options).expect("mobile21 loads");
        let visuals = UrdfVisuals::read(&urdf).expect("visuals");
        let mut replay = Replay::new("live test", &urdf, BaseKind::Free, &[], &model);
        let mut q = gid_rbd::neutral(&model);
        replay.frame(0.0, &q);
        let settings = json!({"ws": "/ws", "speeds": [0.1, 1.0], "window_s": 10.0,
            "stiffness": {"value": 300.0, "min": 0.0, "max": 2000.0},
            "scale": {"force": 40.0, "torque": 6.0}});
        let page = LivePage::new(&replay, &model, &visuals, &settings).expect("page");
        assert!(page.html.contains("\"live\":{"));
        assert!(page.html.contains("connect-src 'self'"));
        let replay_page = crate::render_html(&replay, &model, &visuals).expect("replay page");
        assert!(
            !replay_page.contains("connect-src"),
            "a replay may connect nowhere"
        );
        let mut no_ws = settings.clone();
        no_ws.as_object_mut().map(|o| o.remove("ws"));
        let e = LivePage::new(&replay, &model, &visuals, &no_ws).expect_err("no ws");
        assert!(e.to_string().contains("'ws'"));

        // Poses: each body's world placement, a unit quaternion whose rotation is the body's.
        q[0] = 0.3;
        q[7] = 0.4;
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &q);
        let (mut pos, mut quat) = (Vec::new(), Vec::new());
        page.poses(&data, &mut pos, &mut quat);
        let n = page.bodies().len();
        assert!(n > 10);
        assert_eq!((pos.len(), quat.len()), (3 * n, 4 * n));
        for (s, &b) in page.bodies().iter().enumerate() {
            let x = &data.o_m_i[b];
            let p = &pos[3 * s..3 * s + 3];
            // Copied from the placement: exact; 1e-12 m would allow a rounding.
            assert!((x.trans - nalgebra::Vector3::from_column_slice(p)).norm() < 1e-12);
            let u = &quat[4 * s..4 * s + 4];
            let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                u[3], u[0], u[1], u[2],
            ));
            let err = (uq.to_rotation_matrix().matrix() - x.rot).norm();
            // Rotation → quaternion → rotation: a few roundings on entries O(1) (measured 0);
            // 1e-12.
            assert!(err < 1e-12, "body {b}: rotation off by {err}");
        }
    }
}
