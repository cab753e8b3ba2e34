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
