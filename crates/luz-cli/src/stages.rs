//! The stages of a command's run, timed as laps from its start, so that they add up to the
//! whole time a user waits; every summary line and `--json` report shows the whole time
//! with the stages next to it.

use std::time::Instant;

/// Laps of one run.
pub struct Stages {
    last: Instant,
    laps: Vec<(&'static str, f64)>,
}

impl Stages {
    /// Starts the clock.
    pub fn start() -> Self {
        Stages {
            last: Instant::now(),
            laps: Vec::new(),
        }
    }

    /// Ends the stage `name` (`load`, `track`, …): the seconds since the previous lap are
    /// added to it. Returns them.
    pub fn lap(&mut self, name: &'static str) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        match self.laps.iter_mut().find(|(n, _)| *n == name) {
            Some((_, t)) => *t += s,
            None => self.laps.push((name, s)),
        }
        s
    }

    /// The whole time: the sum of the stages.
    pub fn total(&self) -> f64 {
        self.laps.iter().map(|(_, s)| s).sum()
    }

    /// Adds `NAME_s` for every stage and `total_seconds` to the JSON object `j`.
    pub fn add_to(&self, j: &mut serde_json::Value) {
        for (name, s) in &self.laps {
            j[format!("{name}_s")] = (*s).into();
        }
        j["total_seconds"] = self.total().into();
    }

    /// `in 1.234 s (load 0.100 s, track 0.200 s, …)`.
    pub fn text(&self) -> String {
        let parts: Vec<String> = self
            .laps
            .iter()
            .map(|(name, s)| format!("{} {s:.3} s", name.replace('_', " ")))
            .collect();
        format!("in {:.3} s ({})", self.total(), parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stages_add_up_to_the_total_and_name_their_keys() {
        let mut st = Stages::start();
        st.lap("load");
        st.lap("tone_map");
        st.lap("load");
        let mut j = serde_json::json!({});
        st.add_to(&mut j);
        let sum = j["load_s"].as_f64().unwrap() + j["tone_map_s"].as_f64().unwrap();
        assert!((sum - j["total_seconds"].as_f64().unwrap()).abs() < 1e-12);
        assert!(st.text().contains("tone map ") && st.text().starts_with("in "));
    }
}
