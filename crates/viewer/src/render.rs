//! [`render_html`]: one self-contained page from a [`Replay`], its [`Model`] and its
//! [`UrdfVisuals`].
//!
//! Every link pose is computed here, with gid-rbd's forward kinematics, so the page only plays
//! poses back. Poses are stored per body (links merged by fixed joints ride on their body, each
//! visual keeps its constant pose in the body): position as `f32`, orientation as a unit
//! quaternion in `i16` (×32767, signs chosen continuous from frame to frame so the page can
//! interpolate), base64 encoded. The page is the HTML below with three.js (vendored, see
//! `vendor/three/README.md`), the page's script and style inlined: it makes no network
//! request.

use gid_rbd::{forward_kinematics, quaternion_from_rotation, Data, Model, Se3};
use serde_json::{json, Value};

use crate::error::ViewerError;
use crate::replay::{model_joint_names, Replay};
use crate::visuals::{Geometry, UrdfVisuals};

/// The vendored three.js release inlined into every page.
pub const THREE_VERSION: &str = "0.183.0";

const THREE_JS: &str = include_str!("../vendor/three/three.cjs");
const PAGE_JS: &str = include_str!("page.js");
const PAGE_CSS: &str = include_str!("page.css");

/// Most bytes of per-frame data (before base64) one page embeds: beyond it the frames are
/// thinned to every k-th, and the page says so. With three.js (2.1 MB) and base64 this keeps a
/// page under 5 MB.
pub const FRAME_BUDGET_BYTES: usize = 1_800_000;

/// Renders the replay page.
///
/// Errors when the replay does not fit the model (joint names, `nq`, track lengths, non-finite
/// values) or a visual's link is not in the model.
pub fn render_html(
    replay: &Replay,
    model: &Model,
    visuals: &UrdfVisuals,
) -> Result<String, ViewerError> {
    render_page(replay, model, visuals, None).map(|(html, _)| html)
}

type Placed = (Vec<(usize, Se3)>, Vec<usize>, usize);

fn placed_visuals(model: &Model, visuals: &UrdfVisuals) -> Result<Placed, ViewerError> {
    let mut placed = Vec::with_capacity(visuals.visuals.len());
    for v in &visuals.visuals {
        let f = model.frame_id(&v.link).ok_or_else(|| {
            ViewerError::Replay(format!(
                "a visual belongs to link '{}', which the model has no frame for",
                v.link
            ))
        })?;
        let frame = &model.frames[f];
        placed.push((frame.body, frame.placement.compose(&v.origin)));
    }
    let root = usize::from(model.nbodies() > 1);
    let mut bodies: Vec<usize> = placed.iter().map(|p| p.0).chain([root]).collect();
    bodies.sort_unstable();
    bodies.dedup();
    Ok((placed, bodies, root))
}

/// The page, live or not: `live` is the settings of `gid serve`'s page (the page then takes
/// its frames from a WebSocket), `None` for a replay. Also returns the body slots.
pub(crate) fn render_page(
    replay: &Replay,
    model: &Model,
    visuals: &UrdfVisuals,
    live: Option<&Value>,
) -> Result<(String, Vec<usize>), ViewerError> {
    replay.validate(Some(model.nq))?;
    let names = model_joint_names(model);
    if names != replay.joint_names {
        let k = names
            .iter()
            .zip(&replay.joint_names)
            .position(|(a, b)| a != b)
            .unwrap_or(names.len().min(replay.joint_names.len()));
        return Err(ViewerError::Replay(format!(
            "the replay's joints do not match the model's: {} joints against {}, first difference at joint {k} ('{}' against '{}')",
            replay.joint_names.len(),
            names.len(),
            replay.joint_names.get(k).map_or("none", |s| s.as_str()),
            names.get(k).map_or("none", |s| s.as_str()),
        )));
    }

    // Bodies that carry a visual, plus the root for the follow camera.
    let (placed, bodies, root) = placed_visuals(model, visuals)?;
    let slot = |b: usize| bodies.iter().position(|&x| x == b).unwrap_or(0);

    // Thin the frames to the budget.
    let n = replay.len();
    let moving_boxes = replay.scene.iter().filter(|b| b.centre.len() > 1).count();
    let per_frame = 4
        + bodies.len() * 20
        + replay.arrows.len() * 24
        + replay.targets.len() * 28
        + if replay.com.is_empty() { 0 } else { 12 }
        + replay.contacts.len() * 24
        + moving_boxes * 28
        + replay.series.len() * 4;
    let mesh_bytes: usize = visuals
        .visuals
        .iter()
        .map(|v| match &v.geometry {
            Geometry::Mesh { triangles, .. } => triangles.len() * 36,
            _ => 0,
        })
        .sum();
    let budget = FRAME_BUDGET_BYTES.saturating_sub(mesh_bytes).max(200_000);
    let stride = (n * per_frame).div_ceil(budget).max(1);
    let mut frames: Vec<usize> = (0..n).step_by(stride).collect();
    if frames.last() != Some(&(n - 1)) {
        frames.push(n - 1);
    }
    let m = frames.len();

    // Poses of the bodies, frame by frame.
    let mut data = Data::new(model);
    let mut pos = Vec::with_capacity(m * bodies.len() * 3);
    let mut rot: Vec<i16> = Vec::with_capacity(m * bodies.len() * 4);
    let mut prev = vec![[0.0f64, 0.0, 0.0, 1.0]; bodies.len()];
    for &k in &frames {
        forward_kinematics(model, &mut data, &replay.q[k]);
        for (s, &b) in bodies.iter().enumerate() {
            let x = &data.o_m_i[b];
            pos.extend(x.trans.iter().map(|&v| v as f32));
            let mut qv = quaternion_from_rotation(&x.rot);
            let dot: f64 = (0..4).map(|i| qv[i] * prev[s][i]).sum();
            if dot < 0.0 {
                qv = -qv;
            }
            prev[s] = [qv[0], qv[1], qv[2], qv[3]];
            rot.extend(
                qv.iter()
                    .map(|&v| (v * 32767.0).round().clamp(-32767.0, 32767.0) as i16),
            );
        }
    }

    let visual_json: Vec<Value> = visuals
        .visuals
        .iter()
        .zip(&placed)
        .map(|(v, (body, local))| {
            let mut o = json!({
                "link": v.link,
                "body": slot(*body),
                "p": vec3(local),
                "q": quat(local),
                "color": v.color,
            });
            let g = match &v.geometry {
                Geometry::Box { size } => json!({"type": "box", "size": size}),
                Geometry::Cylinder { radius, length } => {
                    json!({"type": "cylinder", "radius": radius, "length": length})
                }
                Geometry::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
                Geometry::Mesh { triangles, .. } => json!({
                    "type": "mesh",
                    "triangles": b64_f32(triangles.iter().flatten().copied()),
                }),
                Geometry::InertiaBox { size, reason } => {
                    json!({"type": "inertia", "size": size, "reason": reason})
                }
            };
            if let (Value::Object(o), Value::Object(g)) = (&mut o, g) {
                o.extend(g);
            }
            o
        })
        .collect();

    let arrows: Vec<Value> = replay
        .arrows
        .iter()
        .map(|a| {
            let data = frames
                .iter()
                .flat_map(|&k| a.point[k].into_iter().chain(a.vector[k]))
                .map(|x| x as f32);
            json!({"name": a.name, "link": a.link, "kind": a.kind, "unit": a.kind.unit(),
                   "data": b64_f32(data)})
        })
        .collect();
    let targets: Vec<Value> = replay
        .targets
        .iter()
        .map(|g| {
            let data = frames.iter().flat_map(|&k| {
                let p = g.position[k].unwrap_or([f64::NAN; 3]);
                p.into_iter().chain(g.quaternion[k])
            });
            json!({"name": g.name, "data": b64_f32(data.map(|x| x as f32))})
        })
        .collect();
    let contacts: Vec<Value> = replay
        .contacts
        .iter()
        .map(|c| {
            let data = frames
                .iter()
                .flat_map(|&k| c.point[k].into_iter().chain(c.force[k]))
                .map(|x| x as f32);
            json!({"name": c.name, "data": b64_f32(data)})
        })
        .collect();
    let scene: Vec<Value> = replay
        .scene
        .iter()
        .map(|b| {
            let moving = b.centre.len() > 1;
            let data = frames.iter().flat_map(|&k| {
                let k = if moving { k } else { 0 };
                b.centre[k].into_iter().chain(b.rotation[k])
            });
            let data: Vec<f32> = if moving {
                data.map(|x| x as f32).collect()
            } else {
                data.take(7).map(|x| x as f32).collect()
            };
            json!({"name": b.name, "size": b.size, "color": b.color, "moving": moving,
                   "data": b64_f32(data)})
        })
        .collect();
    let series: Vec<Value> = replay
        .series
        .iter()
        .map(|s| {
            let data = frames.iter().map(|&k| s.values[k] as f32);
            json!({"name": s.name, "unit": s.unit, "data": b64_f32(data)})
        })
        .collect();
    let checks: Vec<Value> = replay
        .checks
        .iter()
        .map(|c| {
            json!({"name": c.name, "value": finite(c.value), "threshold": finite(c.threshold),
                   "pass": c.pass, "window": c.window})
        })
        .collect();
    let com = if replay.com.is_empty() {
        Value::Null
    } else {
        let data = frames
            .iter()
            .flat_map(|&k| replay.com[k].unwrap_or([f64::NAN; 3]))
            .map(|x| x as f32);
        Value::String(b64_f32(data))
    };
    let mut notes = visuals.notes.clone();
    if stride > 1 {
        notes.push(format!(
            "every {stride}th of the run's {n} frames is shown (page size budget)"
        ));
    }
    let mut payload = json!({
        "scenario": replay.scenario,
        "robot": model.name,
        "three": THREE_VERSION,
        "frames": m,
        "frame_stride": stride,
        "bodies": bodies.len(),
        "root": slot(root),
        "times": b64_f32(frames.iter().map(|&k| replay.times[k] as f32)),
        "positions": b64_f32(pos.iter().copied()),
        "rotations": b64_i16(&rot),
        "visuals": visual_json,
        "arrows": arrows,
        "targets": targets,
        "com": com,
        "contacts": contacts,
        "scene": scene,
        "series": series,
        "checks": checks,
        "notes": notes,
    });
    if let (Some(live), Value::Object(o)) = (live, &mut payload) {
        o.insert("live".into(), live.clone());
    }
    // Inside <script>, "</" would end the element; "<\/" is the same JSON string.
    let data = payload.to_string().replace("</", "<\\/");

    let what = if live.is_some() {
        "gid serve"
    } else {
        "gid replay"
    };
    let title = escape_html(&format!("{} — {what}", replay.scenario));
    let mut html = String::with_capacity(THREE_JS.len() + data.len() + PAGE_JS.len() + 4096);
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    html.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    // Nothing may be fetched: the policy forbids every origin, inline code and data URLs only;
    // the live page may also open its WebSocket to the server that served it.
    html.push_str(&format!(
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:{}\">\n",
        if live.is_some() {
            "; connect-src 'self'"
        } else {
            ""
        }
    ));
    html.push_str(&format!("<title>{title}</title>\n<style>\n"));
    html.push_str(PAGE_CSS);
    html.push_str("</style>\n</head>\n<body>\n");
    html.push_str("<script type=\"application/json\" id=\"gid-data\">");
    html.push_str(&data);
    html.push_str("</script>\n");
    html.push_str(&format!(
        "<script>\n/* three.js {THREE_VERSION} (MIT, see crates/viewer/vendor/three/LICENSE), build/three.cjs */\nvar THREE = {{}};\n(function (exports) {{\n'use strict';\n"
    ));
    html.push_str(THREE_JS);
    html.push_str("\n})(THREE);\n</script>\n<script>\n");
    html.push_str(PAGE_JS);
    html.push_str("\n</script>\n</body>\n</html>\n");
    Ok((html, bodies))
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn vec3(x: &Se3) -> [f64; 3] {
    [x.trans.x, x.trans.y, x.trans.z]
}

fn quat(x: &Se3) -> [f64; 4] {
    let q = quaternion_from_rotation(&x.rot);
    [q[0], q[1], q[2], q[3]]
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn b64_f32(v: impl IntoIterator<Item = f32>) -> String {
    let bytes: Vec<u8> = v.into_iter().flat_map(f32::to_le_bytes).collect();
    base64(&bytes)
}

fn b64_i16(v: &[i16]) -> String {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    base64(&bytes)
}

/// Standard base64 with padding (RFC 4648 section 4), what the page's `atob` reads.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(A[(n >> 18) as usize & 63] as char);
        out.push(A[(n >> 12) as usize & 63] as char);
        out.push(if c.len() > 1 {
            A[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if c.len() > 2 {
            A[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn three_js_cannot_close_its_script_element() {
        assert!(!THREE_JS.contains("</script"));
        assert!(!PAGE_JS.contains("</script"));
        assert!(THREE_JS.contains(&format!("REVISION = '{}'", &THREE_VERSION[2..5])));
    }
}
