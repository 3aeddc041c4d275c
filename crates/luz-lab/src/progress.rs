//! Progress by callback: long steps tell a [`Report`] how far they have come, and log lines
//! go to it instead of a terminal, so the caller decides how to show them (the `luz` tool
//! draws a progress bar on a terminal and stays quiet when its output is piped).

/// How far one step has come; `done == total` ends it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress<'a> {
    /// The step, as it should be labelled ("torus D=41 sart λ=0.25").
    pub step: &'a str,
    /// Units done so far.
    pub done: u64,
    /// Units in the whole step.
    pub total: u64,
    /// What is counted ("views", "parts", "iterations").
    pub unit: &'a str,
}

/// Where progress and log lines go. Every method has a silent default.
pub trait Report {
    /// A step's progress (module docs).
    fn progress(&self, _progress: Progress<'_>) {}
    /// One line of the run's log (the tool writes it to standard error).
    fn line(&self, _text: &str) {}
    /// Whether progress is drawn where someone sees it (a terminal). When it is not, long
    /// loops also log a line per tenth of their work, so a log file shows that they move.
    fn drawn(&self) -> bool {
        false
    }
}

/// A [`Report`] that shows nothing (tests, callers without a terminal).
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Report for Quiet {}
