//! `gid-viewer`: a run seen in 3D, as one self-contained HTML page that opens offline.
//!
//! A runner fills a [`Replay`] frame by frame (the true configuration, and overlays: external
//! forces and torques, task targets, the centre of mass, contacts, scene boxes, strip-chart
//! series, the checks) and calls [`write_replay`], which writes `replay.json` (the replay
//! itself) and `replay.html` (the page) into the run directory. `gid replay DIR` rebuilds the
//! page from `replay.json` with [`rebuild_replay`].
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use gid_rbd::{BaseKind, Model, UrdfOptions};
//! use gid_viewer::{ArrowKind, Replay};
//! let urdf = std::path::Path::new("robots/mobile21.urdf").canonicalize()?;
//! let locked = ["l_wheel_joint", "r_wheel_joint"];
//! let options = UrdfOptions {
//!     base: BaseKind::Planar,
//!     locked_joints: locked.iter().map(|s| s.to_string()).collect(),
//! };
//! let model = Model::from_urdf_file(&urdf, &options)?;
//! let mut replay = Replay::new("interaction", &urdf, BaseKind::Planar, &locked, &model);
//! replay.add_box("table", [0.6, 1.0, 0.7], [0.6, 0.45, 0.3, 1.0], [0.8, 0.0, 0.35], [0.0, 0.0, 0.0, 1.0]);
//! let q = gid_rbd::neutral(&model);
//! for k in 0..100 {
//!     let t = k as f64 * 0.01;
//!     replay
//!         .frame(t, q.as_slice())
//!         .arrow("push", "r_palm", ArrowKind::Force, [0.3, -0.2, 0.6], [0.0, 10.0, 0.0])
//!         .series("r_palm error", "m", 0.01 * t);
//! }
//! replay.add_check("r_palm returns", 0.004, 0.01, true, Some([0.5, 1.0]));
//! gid_viewer::write_replay("out".as_ref(), &replay)?;
//! # Ok(()) }
//! ```
//!
//! The page: floor grid and world axes, the robot from its URDF visuals (boxes, cylinders,
//! spheres, STL meshes; a mesh it cannot read is drawn as its link's translucent inertia box,
//! with a note), play/pause, scrub, 0.25×–4× speed, follow camera, orbit/pan/zoom, labelled
//! arrows, ghost targets, the centre of mass and its ground projection, contact forces, a strip
//! chart with a cursor, and the checks (click one to jump to its window). Its test hook,
//! `window.gidReplay`, is documented in `src/page.js`. [`LivePage`] is the same page in live
//! mode, for `gid serve`: frames from a WebSocket, and a spring the user drags.
#![warn(missing_docs)]

mod error;
mod live;
mod render;
mod replay;
mod visuals;

use std::io::Write;
use std::path::{Path, PathBuf};

use gid_rbd::{Model, UrdfOptions};

pub use error::ViewerError;
pub use live::LivePage;
pub use render::{base64, render_html, FRAME_BUDGET_BYTES, THREE_VERSION};
pub use replay::{
    model_joint_names, Arrow, ArrowKind, Base, CheckMark, Contact, Frame, Replay, SceneBox, Series,
    Target,
};
pub use visuals::{parse_stl, Geometry, UrdfVisuals, Visual, DEFAULT_COLOR, MAX_MESH_TRIANGLES};

/// The replay file in a run directory.
pub const REPLAY_JSON: &str = "replay.json";
/// The page in a run directory.
pub const REPLAY_HTML: &str = "replay.html";

/// Where the replay's URDF is: its path if absolute; else relative to the run directory `dir`
/// if a file is there, else relative to the working directory.
pub fn resolve_urdf(replay: &Replay, dir: &Path) -> Result<PathBuf, ViewerError> {
    let p = &replay.urdf;
    let tried: Vec<PathBuf> = if p.is_absolute() {
        vec![p.clone()]
    } else {
        vec![dir.join(p), p.clone()]
    };
    tried
        .iter()
        .find(|c| c.is_file())
        .cloned()
        .ok_or_else(|| ViewerError::UrdfNotFound {
            urdf: p.clone(),
            tried,
        })
}

/// The model (with the replay's base and locked joints) and the visuals of the replay's URDF.
pub fn load_robot(replay: &Replay, dir: &Path) -> Result<(Model, UrdfVisuals), ViewerError> {
    let urdf = resolve_urdf(replay, dir)?;
    let options = UrdfOptions {
        base: replay.base.into(),
        locked_joints: replay.locked_joints.clone(),
    };
    let model = Model::from_urdf_file(&urdf, &options)?;
    let visuals = UrdfVisuals::read(&urdf)?;
    Ok((model, visuals))
}

/// Reads a `replay.json`.
pub fn read_replay(path: &Path) -> Result<Replay, ViewerError> {
    let text = std::fs::read_to_string(path).map_err(|cause| ViewerError::Io {
        file: path.into(),
        cause,
    })?;
    serde_json::from_str(&text).map_err(|e| ViewerError::Json {
        file: path.into(),
        message: e.to_string(),
    })
}

/// Writes `dir/replay.json` and `dir/replay.html` (creating `dir`). The JSON is written first,
/// so a replay that does not render is still there to inspect.
pub fn write_replay(dir: &Path, replay: &Replay) -> Result<(), ViewerError> {
    std::fs::create_dir_all(dir).map_err(|cause| ViewerError::Io {
        file: dir.into(),
        cause,
    })?;
    let json_path = dir.join(REPLAY_JSON);
    let json = serde_json::to_vec(replay).map_err(|e| ViewerError::Json {
        file: json_path.clone(),
        message: e.to_string(),
    })?;
    write_file(&json_path, &json)?;
    render_to(dir, replay).map(|_| ())
}

/// Rebuilds `dir/replay.html` from `dir/replay.json` (what `gid replay DIR` does); returns the
/// page's path.
pub fn rebuild_replay(dir: &Path) -> Result<PathBuf, ViewerError> {
    let replay = read_replay(&dir.join(REPLAY_JSON))?;
    render_to(dir, &replay)
}

fn render_to(dir: &Path, replay: &Replay) -> Result<PathBuf, ViewerError> {
    let (model, visuals) = load_robot(replay, dir)?;
    let html = render_html(replay, &model, &visuals)?;
    let path = dir.join(REPLAY_HTML);
    write_file(&path, html.as_bytes())?;
    Ok(path)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ViewerError> {
    let io = |cause| ViewerError::Io {
        file: path.into(),
        cause,
    };
    let mut f = std::fs::File::create(path).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    Ok(())
}
