//! The progress bar of `magyq tune`: evaluations over the run's budget, with the phase and
//! its best objective so far.

use std::cell::{Cell, RefCell};
use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use magyq_tune::{Search, TuneProgress};

pub(crate) struct TuneBar {
    bar: ProgressBar,
    phase: RefCell<String>,
    best: Cell<f64>,
    /// Position at the end of the current phase's budget.
    end: Cell<u64>,
}

impl TuneBar {
    /// Hidden when `quiet` or stderr is not a terminal.
    pub(crate) fn new(search: &Search, cv: Option<usize>, quiet: bool) -> Self {
        let per = search.optimiser.max_evaluations as u64;
        let k = cv.unwrap_or(0) as u64;
        let total = 1 + per + k * (per + 1) + search.sensitivity.draws as u64;
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] [{bar:32}] {pos}/{len} evaluations (budget)  {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        };
        Self {
            bar,
            phase: RefCell::new(String::new()),
            best: Cell::new(f64::INFINITY),
            end: Cell::new(0),
        }
    }

    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl TuneProgress for TuneBar {
    fn phase(&self, name: &str, evaluations: usize) {
        // an earlier phase that stopped short of its budget: skip the rest of it
        self.bar.set_position(self.end.get());
        self.end.set(self.end.get() + evaluations as u64);
        *self.phase.borrow_mut() = name.to_owned();
        self.best.set(f64::INFINITY);
        self.bar.set_message(name.to_owned());
    }

    fn evaluated(&self, objective: f64, replayed: bool) {
        self.best.set(self.best.get().min(objective));
        if self.bar.position() < self.end.get() {
            self.bar.inc(1);
        }
        let how = if replayed { " (replayed)" } else { "" };
        self.bar.set_message(format!(
            "{}: {objective:.3}{how}, best {:.3}",
            self.phase.borrow(),
            self.best.get()
        ));
    }
}
