//! The tool's [`Report`]: luz-lab's progress as indicatif bars on standard error, drawn
//! only when it is a terminal (quiet when piped or redirected), and log lines on standard
//! error printed above the bars.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use luz_lab::{Progress, Report};
use std::cell::RefCell;
use std::io::IsTerminal as _;

/// Progress bars, one per running step (steps may nest: a gallery part runs an experiment).
pub struct Bars {
    multi: MultiProgress,
    bars: RefCell<Vec<(String, ProgressBar)>>,
    shown: bool,
}

impl Bars {
    /// Bars on standard error where it is a terminal; `show = false` hides them anyway
    /// (`--json` runs, whose callers read the output).
    pub fn new(show: bool) -> Self {
        let target = if show {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        Bars {
            multi: MultiProgress::with_draw_target(target),
            bars: RefCell::new(Vec::new()),
            shown: show && std::io::stderr().is_terminal(),
        }
    }

    /// One bar of `total` `unit`s labelled `step`, on a terminal only (hidden with
    /// `show = false`), for a step the tool itself runs.
    pub fn single(step: &str, total: u64, unit: &str, show: bool) -> ProgressBar {
        let bar = if show {
            ProgressBar::new(total)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(style(unit));
        bar.set_message(step.to_string());
        bar
    }
}

/// Runs `work` under a spinner labelled `step` (on a terminal only, hidden with `show =
/// false`): the progress of a library call that reports none.
pub fn spinner<T>(step: &str, show: bool, work: impl FnOnce() -> T) -> T {
    let bar = if show {
        ProgressBar::new_spinner()
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_message(step.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let out = work();
    bar.finish_and_clear();
    out
}

/// `STEP [bar] done/total UNIT elapsed`.
fn style(unit: &str) -> ProgressStyle {
    ProgressStyle::with_template(&format!(
        "{{msg}} {{bar:30}} {{pos}}/{{len}} {unit} {{elapsed}}"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar())
}

impl Report for Bars {
    fn progress(&self, p: Progress<'_>) {
        let mut bars = self.bars.borrow_mut();
        let at = match bars.iter().position(|(s, _)| s == p.step) {
            Some(i) => i,
            None => {
                let bar = self.multi.add(ProgressBar::new(p.total));
                bar.set_style(style(p.unit));
                bar.set_message(p.step.to_string());
                bars.push((p.step.to_string(), bar));
                bars.len() - 1
            }
        };
        let bar = &bars[at].1;
        bar.set_length(p.total);
        bar.set_position(p.done);
        if p.done >= p.total {
            bar.finish_and_clear();
            self.multi.remove(bar);
            bars.remove(at);
        }
    }

    fn line(&self, text: &str) {
        self.multi.suspend(|| eprintln!("{text}"));
    }

    fn drawn(&self) -> bool {
        self.shown
    }
}

impl Drop for Bars {
    fn drop(&mut self) {
        for (_, bar) in self.bars.get_mut().drain(..) {
            bar.finish_and_clear();
        }
    }
}
