//! The progress bar of a run: simulated time done, with the real-time factor. Drawn on stderr
//! only when stdout is a terminal (hidden in pipes, files and tests).

use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Progress over a known amount of simulated time (all the runs a scenario makes).
pub struct Progress {
    bar: ProgressBar,
    total: f64,
    done: f64,
    start: Instant,
    last_draw: Instant,
}

/// Resolution of the bar: thousandths of the total.
const STEPS: u64 = 1000;

impl Progress {
    /// A bar for `total` simulated seconds, labelled with the scenario's name.
    pub fn new(name: &str, total: f64) -> Self {
        let bar = if std::io::stdout().is_terminal() {
            ProgressBar::with_draw_target(Some(STEPS), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        let style =
            ProgressStyle::with_template("{prefix} [{bar:30.cyan/blue}] {percent:>3}%  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(name.to_string());
        let now = Instant::now();
        Progress {
            bar,
            total: total.max(f64::MIN_POSITIVE),
            done: 0.0,
            start: now,
            last_draw: now,
        }
    }

    /// Adds `dt` simulated seconds; redraws at most every 50 ms of wall time.
    pub fn advance(&mut self, dt: f64) {
        self.done += dt;
        let now = Instant::now();
        if now.duration_since(self.last_draw).as_secs_f64() < 0.05 {
            return;
        }
        self.last_draw = now;
        self.draw(now);
    }

    fn draw(&self, now: Instant) {
        let wall = now.duration_since(self.start).as_secs_f64();
        let fraction = (self.done / self.total).clamp(0.0, 1.0);
        if wall > 0.0 {
            self.bar.set_message(format!(
                "{:.2} s simulated, {:.0}x real time",
                self.done,
                self.done / wall
            ));
        }
        self.bar.set_position((fraction * STEPS as f64) as u64);
    }

    /// Simulated seconds so far.
    pub fn simulated(&self) -> f64 {
        self.done
    }

    /// Completes and removes the bar.
    pub fn finish(&self) {
        self.draw(Instant::now());
        self.bar.finish_and_clear();
    }
}
