//! The live simulation of `gid serve`: a scenario's closed loop stepped at real time (or
//! slower), the user's drag spring, and the state message each page draws.
//!
//! The drag is a spring-damper from the grab point to the pointer's ray, applied by the plant
//! as one of its interactions (`drag`); the controller feels it only through its sensors, as it
//! feels the scenario's scripted events. The spring's target, the point of the ray nearest to
//! the grab point, is renewed every GID period: the plant's spring holds a fixed target, so the
//! interaction is replaced with the new offset (its ramp is zero, so the force is continuous).

use std::time::{Duration, Instant};

use gid_loop::scenario::{self, Built, Scenario};
use gid_loop::ClosedLoop;
use gid_rbd::{center_of_mass, Data, Model, Se3};
use gid_sim::plant::{Interaction, Profile, Push};
use gid_viewer::LivePage;
use nalgebra::Vector3;
use serde_json::{json, Value};

/// The drag spring's default stiffness [N/m]: a 10 cm drag pulls with 30 N, the size of the
/// scenario pushes (15-40 N).
pub const DEFAULT_STIFFNESS: f64 = 300.0;
/// The stiffness the page may set, at most [N/m]: 2000 N/m pulls with 200 N at 10 cm, more
/// than a person would on this robot.
pub const MAX_STIFFNESS: f64 = 2000.0;
/// The slow-motion factors offered (1 is real time).
pub const SPEEDS: [f64; 5] = [0.1, 0.25, 0.5, 0.75, 1.0];
/// The interaction's name in the plant.
const DRAG: &str = "drag";
/// The effective mass [kg] the drag spring's damping is critical for: about a hand's.
const HAND_MASS: f64 = 1.0;

/// A message from a page, with the id of the tab that sent it.
#[derive(Debug)]
pub enum Command {
    /// Grab `link` at the world point `point` along the pointer ray `origin + s·direction`.
    Grab {
        /// The tab.
        client: u64,
        /// The link hit.
        link: String,
        /// The hit point, world [m].
        point: [f64; 3],
        /// The pointer ray's origin, world [m].
        origin: [f64; 3],
        /// The pointer ray's direction, world.
        direction: [f64; 3],
    },
    /// The pointer moved: its new ray.
    Drag {
        /// The tab.
        client: u64,
        /// Ray origin [m].
        origin: [f64; 3],
        /// Ray direction.
        direction: [f64; 3],
    },
    /// The pointer let go (or the tab closed).
    Release {
        /// The tab.
        client: u64,
    },
    /// Pause or resume.
    Pause(bool),
    /// Start the scenario again from its initial state.
    Reset,
    /// Slow motion factor (one of [`SPEEDS`]).
    Speed(f64),
    /// The drag spring's stiffness [N/m].
    Stiffness(f64),
}

/// The state of the user's drag.
struct Grab {
    client: u64,
    link: String,
    frame: usize,
    /// The grab point in the link's frame [m].
    local: Vector3<f64>,
    origin: Vector3<f64>,
    direction: Vector3<f64>,
    /// Last target and world grab point [m], for the page.
    target: Vector3<f64>,
    point: Vector3<f64>,
}

/// The live run.
pub struct Live {
    sc: Scenario,
    built: Built,
    page: LivePage,
    model: Model,
    data: Data,
    /// Each event's name, its link's frame and its point in that frame.
    events: Vec<(String, usize, Vector3<f64>)>,
    /// The checked frames, their start poses (the page's targets and the error series).
    frames: Vec<(String, usize, Se3)>,
    paused: bool,
    speed: f64,
    stiffness: f64,
    grab: Option<Grab>,
    diverged: bool,
    /// Wall clock and simulated time of the last (re)start of real-time pacing.
    anchor: (Instant, f64),
    /// Wall clock and simulated time at the start of the current rate window.
    window: (Instant, f64),
    /// Simulated seconds per wall second over the last full window (1 s).
    achieved: f64,
    /// Whether the last window ran slower than 90 % of the asked speed.
    lagging: bool,
    pos: Vec<f64>,
    quat: Vec<f64>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Live {
    /// Builds the loop as `gid run` does, and the page (from the plant model with the loop's
    /// initial state).
    pub fn new(name: &str, sc: Scenario) -> Result<Live, String> {
        let (robot, mut built) = scenario::build(&sc).map_err(|e| e.to_string())?;
        let wheeled = robot.wheels().is_some();
        let base = if wheeled {
            gid_rbd::BaseKind::Free
        } else {
            gid_rbd::BaseKind::Fixed
        };
        let urdf = robot.urdf.canonicalize().unwrap_or(robot.urdf.clone());
        let options = gid_rbd::UrdfOptions {
            base,
            locked_joints: vec![],
        };
        let model = gid_rbd::Model::from_urdf_file(&urdf, &options).map_err(|e| e.to_string())?;
        let visuals = gid_viewer::UrdfVisuals::read(&urdf).map_err(|e| e.to_string())?;
        let lp = &mut built.lp;
        let plant = lp.plant().model();
        let frame = |name: &str| {
            plant
                .frame_id(name)
                .ok_or_else(|| format!("no link '{name}' in {}", urdf.display()))
        };
        let mut events = Vec::new();
        for (name, e) in &sc.events {
            events.push((name.clone(), frame(&e.link)?, v3(e.point)));
        }
        let mut names: Vec<&str> = Vec::new();
        for c in sc.checks.values() {
            if let Some(l) = c.link(&sc.events) {
                if !names.contains(&l) {
                    names.push(l);
                }
            }
        }
        let ids = names
            .iter()
            .map(|n| frame(n))
            .collect::<Result<Vec<_>, _>>()?;
        let mut frames = Vec::new();
        for (n, f) in names.iter().zip(ids) {
            frames.push((n.to_string(), f, lp.plant().frame_pose(f)));
        }

        // A one-frame replay that declares every track the live frames fill.
        let mut replay = gid_viewer::Replay::new(name, &urdf, base, &[], &model);
        let mut data = Data::new(&model);
        let q = lp.plant().q().to_vec();
        let c = center_of_mass(&model, &mut data, &q);
        let mut fr = replay.frame(0.0, &q);
        let zero = [0.0; 3];
        for (name, e) in &sc.events {
            fr.arrow(name, &e.link, gid_viewer::ArrowKind::Force, zero, zero);
            let m = format!("{name} moment");
            fr.arrow(&m, &e.link, gid_viewer::ArrowKind::Torque, zero, zero);
        }
        fr.arrow(
            DRAG,
            "the grabbed link",
            gid_viewer::ArrowKind::Force,
            zero,
            zero,
        );
        for (n, _, p) in &frames {
            let qt = gid_rbd::quaternion_from_rotation(&p.rot);
            fr.target(n, p.trans.into(), [qt[0], qt[1], qt[2], qt[3]]);
            fr.series(&format!("{n} position error"), "m", 0.0);
        }
        fr.com([c.x, c.y, c.z]);
        let (force, torque) = sc.events.values().fold((0.0f64, 0.0f64), |(f, t), e| {
            (f.max(v3(e.force).norm()), t.max(v3(e.torque).norm()))
        });
        let settings = json!({
            "ws": "/ws",
            "speeds": SPEEDS,
            "stiffness": {"value": DEFAULT_STIFFNESS, "min": 0.0, "max": MAX_STIFFNESS},
            // Arrows: the largest scripted force or torque, or 30 N (a 10 cm drag), is 0.45 m.
            "scale": {"force": force.max(30.0), "torque": torque.max(1.0)},
            "window_s": 10.0,
        });
        let page =
            LivePage::new(&replay, &model, &visuals, &settings).map_err(|e| e.to_string())?;
        Ok(Live {
            sc,
            built,
            page,
            model,
            data,
            events,
            frames,
            paused: false,
            speed: 1.0,
            stiffness: DEFAULT_STIFFNESS,
            grab: None,
            diverged: false,
            anchor: (Instant::now(), 0.0),
            window: (Instant::now(), 0.0),
            achieved: 1.0,
            lagging: false,
            pos: Vec::new(),
            quat: Vec::new(),
        })
    }

    /// The page.
    pub fn html(&self) -> &str {
        &self.page.html
    }

    fn lp(&mut self) -> &mut ClosedLoop {
        &mut self.built.lp
    }

    /// Applies a page's command; `Err` is a message for that page (refused).
    pub fn command(&mut self, c: Command) -> Result<(), String> {
        let finite = |a: &[f64; 3]| a.iter().all(|x| x.is_finite());
        match c {
            Command::Grab {
                client,
                link,
                point,
                origin,
                direction,
            } => {
                if let Some(g) = &self.grab {
                    if g.client != client {
                        return Err(format!("another tab is dragging {}: wait for it", g.link));
                    }
                }
                if !(finite(&point) && finite(&origin) && finite(&direction)) {
                    return Err("grab: the point and ray must be finite".into());
                }
                let frame = self
                    .lp()
                    .plant()
                    .model()
                    .frame_id(&link)
                    .ok_or_else(|| format!("grab: no link '{link}' in the plant"))?;
                let pose = self.lp().plant().frame_pose(frame);
                let local = pose.inv_act_point(&v3(point));
                let d = v3(direction);
                if d.norm() <= 1e-9 || !d.norm().is_finite() {
                    return Err("grab: the ray's direction is zero".into());
                }
                self.grab = Some(Grab {
                    client,
                    link,
                    frame,
                    local,
                    origin: v3(origin),
                    direction: d.normalize(),
                    target: v3(point),
                    point: v3(point),
                });
                self.update_spring()
            }
            Command::Drag {
                client,
                origin,
                direction,
            } => {
                let Some(g) = self.grab.as_mut().filter(|g| g.client == client) else {
                    return Ok(()); // not this tab's drag: ignored
                };
                let d = v3(direction);
                if !(finite(&origin) && finite(&direction) && d.norm() > 1e-9) {
                    return Err("drag: the ray must be finite and non-zero".into());
                }
                g.origin = v3(origin);
                g.direction = d.normalize();
                self.update_spring()
            }
            Command::Release { client } => {
                if self.grab.as_ref().is_some_and(|g| g.client == client) {
                    self.grab = None;
                    self.lp().remove_interaction(DRAG);
                }
                Ok(())
            }
            Command::Pause(p) => {
                self.paused = p;
                self.reanchor();
                Ok(())
            }
            Command::Reset => {
                let (_, built) = scenario::build(&self.sc).map_err(|e| e.to_string())?;
                self.built = built;
                self.grab = None;
                self.diverged = false;
                self.reanchor();
                Ok(())
            }
            Command::Speed(s) => {
                if !SPEEDS.contains(&s) {
                    return Err(format!("speed {s}: one of {SPEEDS:?}"));
                }
                self.speed = s;
                self.reanchor();
                Ok(())
            }
            Command::Stiffness(k) => {
                if !(k.is_finite() && (0.0..=MAX_STIFFNESS).contains(&k)) {
                    return Err(format!(
                        "stiffness {k} N/m: must be in [0, {MAX_STIFFNESS}]"
                    ));
                }
                self.stiffness = k;
                self.update_spring()
            }
        }
    }

    fn reanchor(&mut self) {
        let t = self.built.lp.time();
        self.anchor = (Instant::now(), t);
        self.window = self.anchor;
        self.lagging = false;
    }

    /// Replaces the drag interaction by one whose target is the point of the ray nearest to
    /// the grab point now.
    fn update_spring(&mut self) -> Result<(), String> {
        let k = self.stiffness;
        let Some(g) = self.grab.as_mut() else {
            return Ok(());
        };
        let lp = &mut self.built.lp;
        let p = lp.plant().frame_pose(g.frame).act_point(&g.local);
        let s = g.direction.dot(&(p - g.origin)).max(0.0);
        let target = g.origin + g.direction * s;
        g.target = target;
        g.point = p;
        let spring = Interaction {
            link: g.link.clone(),
            point: g.local,
            push: Push::Spring {
                offset: target - p,
                velocity: Vector3::zeros(),
                stiffness: k,
                // Critical damping of the spring on a hand-sized mass.
                damping: 2.0 * (k * HAND_MASS).sqrt(),
            },
            // Started one board period ago, so that the plant's next step already applies it
            // (a profile is zero at its start instant).
            profile: Profile {
                start: lp.time() - lp.board_dt(),
                duration: f64::MAX / 4.0,
                ramp: 0.0,
            },
        };
        lp.remove_interaction(DRAG);
        lp.add_interaction(DRAG, &spring).map_err(|e| e.to_string())
    }

    /// Steps the loop toward real time × speed, for at most `budget` of wall time.
    pub fn advance(&mut self, budget: Duration) {
        if self.paused || self.diverged {
            return;
        }
        let start = Instant::now();
        let (w0, t0) = self.anchor;
        let want = t0 + w0.elapsed().as_secs_f64() * self.speed;
        while self.built.lp.time() < want && start.elapsed() < budget {
            if self.built.lp.gid_due() && self.grab.is_some() {
                // A failed renewal keeps the last spring: its values were checked on grab.
                let _ = self.update_spring();
            }
            self.built.tick();
            if self.built.lp.plant().has_diverged() {
                self.diverged = true;
                self.grab = None;
                return;
            }
        }
        let t = self.built.lp.time();
        let (ww, wt) = self.window;
        let wall = ww.elapsed().as_secs_f64();
        if wall >= 1.0 {
            self.achieved = (t - wt) / wall;
            self.lagging = self.achieved < 0.9 * self.speed;
            self.window = (Instant::now(), t);
        }
        // Behind by more than 0.2 s (a slow machine): pace from here rather than race to
        // catch up (the page says it is behind).
        if want - t > 0.2 {
            self.anchor = (Instant::now(), t);
        }
    }

    /// The state message every page draws (see `gid-viewer`'s page.js, `onState`).
    pub fn state(&mut self, viewers: usize) -> Value {
        let lp = &mut self.built.lp;
        let t = lp.time();
        let q = lp.plant().q().to_vec();
        let com = center_of_mass(&self.model, &mut self.data, &q); // and forward kinematics
        self.page.poses(&self.data, &mut self.pos, &mut self.quat);
        let mut arrows = Vec::new();
        for (name, frame, point) in &self.events {
            let at = lp.plant().frame_pose(*frame).act_point(point);
            let (f, m) = lp
                .interaction_wrench(name)
                .unwrap_or((Vector3::zeros(), Vector3::zeros()));
            arrows.push([at.x, at.y, at.z, f.x, f.y, f.z]);
            arrows.push([at.x, at.y, at.z, m.x, m.y, m.z]);
        }
        let drag = lp.interaction_wrench(DRAG).map(|w| w.0);
        let grab = self.grab.as_ref().map(|g| {
            let f = drag.unwrap_or_else(Vector3::zeros);
            arrows.push([g.point.x, g.point.y, g.point.z, f.x, f.y, f.z]);
            json!({"holder": g.client, "link": g.link, "point": [g.point.x, g.point.y, g.point.z],
                   "target": [g.target.x, g.target.y, g.target.z], "force": [f.x, f.y, f.z]})
        });
        if grab.is_none() {
            arrows.push([0.0; 6]);
        }
        let mut targets = Vec::new();
        let mut series = Vec::new();
        let mut links = serde_json::Map::new();
        for (name, f, start) in &self.frames {
            let p = lp.plant().frame_pose(*f).trans;
            let qt = gid_rbd::quaternion_from_rotation(&start.rot);
            let s = start.trans;
            targets.push([s.x, s.y, s.z, qt[0], qt[1], qt[2], qt[3]]);
            series.push((p - s).norm());
            links.insert(name.clone(), json!([p.x, p.y, p.z]));
        }
        if let Some(g) = &self.grab {
            let p = lp.plant().frame_pose(g.frame).trans;
            links.insert(g.link.clone(), json!([p.x, p.y, p.z]));
        }
        json!({
            "type": "state",
            "t": t,
            "paused": self.paused,
            "speed": self.speed,
            "stiffness": self.stiffness,
            "viewers": viewers,
            "achieved": self.achieved,
            "lagging": self.lagging,
            "diverged": self.diverged,
            "grab": grab,
            "p": self.pos,
            "r": self.quat,
            "arrows": arrows,
            "targets": targets,
            "com": [com.x, com.y, com.z],
            "series": series,
            "links": links,
        })
    }
}
