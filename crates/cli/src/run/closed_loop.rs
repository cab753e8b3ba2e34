//! The scenarios that are data: any robot, any task set, declared checks (`gid-loop`'s
//! [`Scenario`]). A scenario file with no `kind`, or `kind = "closed_loop"`, is one.

use gid_loop::scenario::{self, Comparison, Scenario};
use toml::Table;

use super::error::RunError;
use super::output::{Check, Log, Metrics};
use super::plot::{Legend, Plot, Series};
use super::progress::Progress;
use super::{Context, Outcome};

/// The kind's name.
pub const KIND: &str = "closed_loop";

pub use gid_loop::scenario::with_defaults;

/// Runs a resolved closed-loop scenario.
pub fn run(table: &Table, ctx: &Context) -> Result<Outcome, RunError> {
    let sc = Scenario::from_table(table.clone(), &ctx.name, &ctx.dir)
        .map_err(|e| RunError::invalid("scenario", e))?;
    let mut progress = Progress::new(&ctx.name, sc.duration);
    let mut last = 0.0;
    let result = scenario::run_with(&sc, &mut |t| {
        progress.advance(t - last);
        last = t;
        !ctx.interrupted()
    })
    .map_err(|e| RunError::invalid("scenario", e))?;
    progress.finish();
    let mut log = Log::new(result.log.headers.iter().cloned());
    for row in result.log.rows() {
        log.push(row)?;
    }
    let mut metrics = Metrics::default();
    for (k, v) in &result.metrics {
        metrics.set_value(k, v.clone());
    }
    let checks = result
        .checks
        .iter()
        .map(|c| {
            let value = c.value.unwrap_or(f64::NAN);
            let mut check = match c.comparison {
                Comparison::AtMost => Check::at_most(&c.name, value, c.threshold),
                Comparison::AtLeast => Check::at_least(&c.name, value, c.threshold),
            };
            if let (None, Some(note)) = (c.value, &c.note) {
                check.not_exercised(note);
            }
            check.link = c.link.clone();
            check
        })
        .collect();
    write_replay(&result, ctx)?;
    let mut plots = Vec::new();
    for p in &sc.plots {
        let mut series = Vec::new();
        for c in &p.columns {
            let points = result.log.column(c).ok_or_else(|| {
                RunError::invalid(
                    format!("plot {}", p.file),
                    format!(
                        "the log has no column '{c}' (its columns: {:?})",
                        result.log.headers
                    ),
                )
            })?;
            series.push(Series::solid(c.as_str(), points));
        }
        plots.push(Plot {
            file: p.file.clone(),
            title: p.title.clone(),
            x_label: "t [s]".into(),
            y_label: p.y_label.clone(),
            series,
            y_range: None,
            legend: Legend::UpperLeft,
        });
    }
    Ok(Outcome {
        metrics,
        checks,
        log,
        plots,
        simulated_s: result.simulated_s,
        time_reached_s: result.simulated_s,
        interrupted: result.interrupted,
    })
}

/// Writes `replay.json` and `replay.html`: the plant's true motion at the log rate, the events
/// as arrows at their points, the checked frames' targets as ghost frames, the true centre of
/// mass (and its ground projection, which the page draws), the checked frames' position errors
/// as the strip chart, and the checks with their windows.
fn write_replay(r: &scenario::RunResult, ctx: &Context) -> Result<(), RunError> {
    let bad = |e: gid_viewer::ViewerError| RunError::invalid("replay", e);
    let model = gid_rbd::Model::from_urdf_file(
        &r.urdf,
        &gid_rbd::UrdfOptions {
            base: r.plant_base,
            locked_joints: vec![],
        },
    )
    .map_err(|e| RunError::invalid("replay", e))?;
    let mut replay = gid_viewer::Replay::new(&ctx.name, &r.urdf, r.plant_base, &[], &model);
    // The scene: static supports (wood), the object (cardboard) moving per frame.
    const TABLE: [f64; 4] = [0.55, 0.4, 0.25, 1.0];
    const OBJECT: [f64; 4] = [0.8, 0.65, 0.4, 1.0];
    if let Some(s) = &r.scene {
        for (name, centre, size) in &s.supports {
            replay.add_box(name.as_str(), *size, TABLE, *centre, [0.0, 0.0, 0.0, 1.0]);
        }
    }
    let error_cols: Vec<(String, usize)> = r
        .targets
        .iter()
        .filter_map(|(f, _, _)| {
            let h = format!("{f} position_error [m]");
            r.log
                .headers
                .iter()
                .position(|x| *x == h)
                .map(|c| (f.clone(), c))
        })
        .collect();
    let mut data = gid_rbd::Data::new(&model);
    for (k, (row, q)) in r.log.rows().zip(&r.plant_q).enumerate() {
        let c = gid_rbd::center_of_mass(&model, &mut data, q);
        let mut frame = replay.frame(row[0], q);
        frame.com([c.x, c.y, c.z]);
        for ((name, link), [p, f, m]) in r.events.iter().zip(&r.event_samples[k]) {
            let kind = gid_viewer::ArrowKind::Force;
            frame.arrow(name, link, kind, *p, *f);
            if m.iter().any(|x| *x != 0.0) {
                let torque = gid_viewer::ArrowKind::Torque;
                frame.arrow(&format!("{name} moment"), link, torque, *p, *m);
            }
        }
        if let Some(s) = &r.scene {
            if let Some((c, quat, pads)) = s.samples.get(k) {
                frame.scene_box(&s.object.0, s.object.1, OBJECT, *c, *quat);
                for (name, (p, f)) in s.pads.iter().zip(pads) {
                    frame.contact(name, *p, *f);
                }
            }
        }
        for (i, p, f) in r.ground_samples.get(k).into_iter().flatten() {
            frame.contact(&r.ground_names[*i], *p, *f);
        }
        for (f, p, quat) in &r.targets {
            frame.target(f, *p, *quat);
        }
        for (f, c) in &error_cols {
            frame.series(&format!("{f} position error"), "m", row[*c]);
        }
    }
    for c in &r.checks {
        replay.add_check(
            &c.name,
            c.value.unwrap_or(f64::NAN),
            c.threshold,
            c.pass,
            Some(c.window),
        );
    }
    gid_viewer::write_replay(&ctx.out, &replay).map_err(bad)
}
