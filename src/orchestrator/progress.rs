//! Progress bar over simulated time (hidden when stderr is not a terminal).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar counting simulated time in microseconds.
pub struct Progress {
    bar: ProgressBar,
    end: f64,
    start: std::time::Instant,
}

impl Progress {
    /// `end`: simulated end time [s]; `what`: shown before the bar.
    pub fn new(end: f64, what: &str) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some((end * 1e6).ceil() as u64),
            ProgressDrawTarget::stderr(),
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] t = {msg} s  ({per_sec} µs/s sim, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(what.to_string());
        Progress {
            bar,
            end,
            start: std::time::Instant::now(),
        }
    }

    /// Report simulated time `t` [s].
    pub fn set(&self, t: f64) {
        self.bar.set_position((t.min(self.end) * 1e6) as u64);
        self.bar.set_message(format!("t = {t:.6} s"));
    }

    /// Report simulated time `t` [s] and the fluid steps done so far.
    pub fn set_fluid(&self, t: f64, fluid_steps: u64) {
        let rate = fluid_steps as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_position((t.min(self.end) * 1e6) as u64);
        self.bar
            .set_message(format!("t = {t:.6} s, {rate:.0} fluid steps/s"));
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
