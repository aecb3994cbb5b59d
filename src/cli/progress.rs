//! A progress bar over obligations on standard error, for runs long enough to
//! need one: it is drawn only once a run has taken 300 ms, only when standard
//! error is a terminal, and never with `--quiet` or a machine format (json,
//! sarif), so quick runs, pipes and CI logs look as they did.

use super::{Format, Global};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Arc;
use std::time::Duration;

/// How long a run goes undrawn.
const DELAY: Duration = Duration::from_millis(300);

pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar that may be drawn for this command line; the clock starts now.
    pub fn new(global: &Global) -> Progress {
        let enabled =
            global.format == Format::Text && !global.quiet && std::io::stderr().is_terminal();
        Progress::with(enabled)
    }

    /// A bar that is drawn (once `DELAY` has passed) only if `enabled`.
    pub fn with(enabled: bool) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} {elapsed:>4} [{bar:30}] {pos}/{len} obligations decided",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        if enabled {
            let bar = bar.clone();
            std::thread::spawn(move || {
                std::thread::sleep(DELAY);
                if !bar.is_finished() {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                    bar.enable_steady_tick(Duration::from_millis(100));
                }
            });
        }
        Progress { bar }
    }

    /// `total` more obligations are to be decided.
    pub fn start(&self, total: usize) {
        self.bar.inc_length(total as u64);
    }

    /// One obligation is decided (called from any thread).
    pub fn done(&self) {
        self.bar.inc(1);
    }

    /// A callback told "`done` of `total` obligations are decided" (from any
    /// thread), of the shape of the lead's `check::CheckOptions::progress`.
    pub fn callback(&self) -> Arc<dyn Fn(usize, usize) + Send + Sync> {
        let bar = self.bar.clone();
        Arc::new(move |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })
    }

    /// How many obligations were reported done.
    #[cfg(test)]
    pub fn position(&self) -> u64 {
        self.bar.position()
    }

    /// The run is over: the bar disappears.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_obligations_without_drawing() {
        let p = Progress::with(false);
        p.start(3);
        std::thread::scope(|s| {
            for _ in 0..3 {
                s.spawn(|| p.done());
            }
        });
        assert_eq!(p.position(), 3);
        assert_eq!(p.bar.length(), Some(3));
        let report = p.callback();
        std::thread::scope(|s| {
            s.spawn(|| report(4, 9));
        });
        assert_eq!((p.position(), p.bar.length()), (4, Some(9)));
        p.finish();
        assert!(p.bar.is_finished());
    }
}
