//! What a session shows while it steps: on a terminal a bar of steps
//! against the step limit, with the rate, the time left to the limit, the
//! particles in, a packing fraction estimate and the settled rule's state;
//! with stderr not a terminal (a batch job's log) the same figures as one
//! plain line every `--log-every` seconds and at the end; under `--quiet`
//! nothing. The figures come from the library's [`Status`] and [`Rate`].

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal as _;
use std::time::{Duration, Instant};
use voxpack::run::{Progress, Rate, Session, Settle, Status};

/// How the progress is shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Show {
    /// Nothing (`--quiet`, `--json`).
    Nothing,
    /// A bar redrawn in place (stderr is a terminal).
    Bar,
    /// A plain line every this many seconds, and one at the end.
    Lines(Duration),
}

impl Show {
    /// A bar when stderr is a terminal, else lines every `every`.
    pub fn for_stderr(every: Duration) -> Show {
        if std::io::stderr().is_terminal() {
            Show::Bar
        } else {
            Show::Lines(every)
        }
    }
}

/// The [`Progress`] of `voxpack run` and `resume`.
pub struct Reporter {
    show: Show,
    bar: ProgressBar,
    rate: Rate,
    /// When the rate last got a (time, step) pair.
    rated: Instant,
    /// When the figures were last shown, and how long until the next.
    shown: Instant,
    wait: Duration,
    /// Steps are counted from the session's first.
    first_step: u64,
}

/// Shortest time between two draws of the bar.
const BAR_EVERY: Duration = Duration::from_millis(200);

impl Reporter {
    /// A reporter for `session`, shown as `show`.
    pub fn new(show: Show, session: &Session) -> Reporter {
        let bar = if show == Show::Bar {
            let bar = ProgressBar::new(session.engine().max_steps());
            let style = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {wide_msg}")
                .expect("the template is valid")
                .progress_chars("=> ");
            bar.set_style(style);
            bar
        } else {
            ProgressBar::hidden()
        };
        let now = Instant::now();
        let mut rate = Rate::new(Duration::from_secs(30));
        let step = session.engine().step();
        rate.add(now, step);
        Reporter {
            show,
            bar,
            rate,
            rated: now,
            shown: now,
            wait: match show {
                Show::Lines(every) => every,
                _ => BAR_EVERY,
            },
            first_step: step,
        }
    }

    fn show(&mut self, s: &Session) {
        let t = Instant::now();
        let st = Status::of(s);
        let text = status_text(&st, &self.rate);
        match self.show {
            Show::Nothing => {}
            Show::Bar => {
                self.bar.set_length(st.max_steps);
                self.bar.set_position(st.step);
                self.bar.set_message(text);
                // The figures read the whole table: drawn at most once per
                // 50 times what they cost, so that a million particles do
                // not hold up the step.
                self.wait = (t.elapsed() * 50).max(BAR_EVERY);
            }
            Show::Lines(_) => eprintln!("{}  {text}", clock(st.wall)),
        }
        self.shown = Instant::now();
    }
}

impl Progress for Reporter {
    fn stepped(&mut self, s: &Session) {
        if self.show == Show::Nothing {
            return;
        }
        let now = Instant::now();
        if now.duration_since(self.rated) >= Duration::from_secs(1) {
            self.rate.add(now, s.engine().step());
            self.rated = now;
        }
        if now.duration_since(self.shown) >= self.wait {
            self.rate.add(now, s.engine().step());
            self.show(s);
        }
    }

    fn ended(&mut self, s: &Session) {
        self.bar.finish_and_clear();
        // A log ends with the state at the last step, unless nothing was
        // stepped in this session.
        if let Show::Lines(_) = self.show
            && s.engine().step() > self.first_step
        {
            self.rate.add(Instant::now(), s.engine().step());
            self.show(s);
        }
    }
}

/// The figures of `st` in one line: step against the limit, rate, time
/// left to the limit, particles in, packing fraction estimate, settled
/// rule, last checkpoint.
pub fn status_text(st: &Status, rate: &Rate) -> String {
    let percent = 100.0 * st.step as f64 / st.max_steps.max(1) as f64;
    let speed = match rate.steps_per_second() {
        Some(r) => format!("{} steps/s", sig3(r)),
        None => "- steps/s".into(),
    };
    let left = match rate.seconds_for(st.max_steps.saturating_sub(st.step)) {
        Some(secs) => format!("{} to the step limit", clock(secs)),
        None => "time to the step limit not known yet".into(),
    };
    let settle = match st.settle {
        Settle::Off => "settled rule off".to_string(),
        Settle::Filling => "settled rule: waits for every particle".to_string(),
        Settle::Sampling { next } => format!("settled rule: sampling, next at step {next}"),
        Settle::Creep {
            creep,
            tolerance,
            next,
        } => format!(
            "creep {creep:.3} voxels/window (settled below {tolerance}; next at step {next})"
        ),
    };
    let saved = st.saved_step.map_or("-".to_string(), |k| k.to_string());
    format!(
        "step {}/{} ({percent:.1} %), {speed}, {left}; {}/{} particles in, phi~{:.3}; {settle}; checkpoint at step {saved}",
        st.step, st.max_steps, st.inserted, st.total, st.phi_estimate
    )
}

/// Seconds as `H:MM:SS`.
pub fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Three significant figures, without an exponent for the rates a run has.
fn sig3(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(settle: Settle) -> Status {
        Status {
            step: 1_000,
            max_steps: 40_000,
            inserted: 2_500,
            total: 3_000,
            phi_estimate: 0.51234,
            settle,
            saved_step: Some(900),
            wall: 61.0,
        }
    }

    #[test]
    fn the_line_says_rate_time_left_and_the_settle_state() {
        let t0 = Instant::now();
        let mut rate = Rate::new(Duration::from_secs(30));
        rate.add(t0, 0);
        rate.add(t0 + Duration::from_secs(10), 1_000);
        let line = status_text(
            &status(Settle::Creep {
                creep: 0.3104,
                tolerance: 0.05,
                next: 1_200,
            }),
            &rate,
        );
        assert_eq!(
            line,
            "step 1000/40000 (2.5 %), 100 steps/s, 0:06:30 to the step limit; 2500/3000 particles in, \
             phi~0.512; creep 0.310 voxels/window (settled below 0.05; next at step 1200); checkpoint at step 900"
        );
        let line = status_text(
            &status(Settle::Filling),
            &Rate::new(Duration::from_secs(30)),
        );
        assert!(
            line.contains("- steps/s, time to the step limit not known yet"),
            "{line}"
        );
        assert!(line.contains("waits for every particle"), "{line}");
        assert_eq!(clock(3_725.4), "1:02:05");
    }
}
