//! What a packing sees of Python while it runs with the GIL released: now
//! and then (every 0.1 s at most, after a step) it takes the GIL back
//! briefly to run Python's signal handlers (`Python::check_signals`: a
//! Ctrl-C or a notebook's interrupt) and to tell the progress reporter
//! (`voxpack._progress`) the step. An exception from either asks the
//! session to stop at its next checkpoint ([`Interrupt::request`]) and is
//! kept for the caller to raise.

use pyo3::prelude::*;
use std::time::{Duration, Instant};
use voxpack::Engine;
use voxpack::run::{Interrupt, Progress, Session};

/// Signals and progress of one packing.
pub struct Watch {
    interrupt: Interrupt,
    reporter: Option<Py<PyAny>>,
    last: Instant,
    every: Duration,
    /// The exception that stopped the run (a `KeyboardInterrupt`, or one
    /// raised by the reporter).
    pub raised: Option<PyErr>,
}

impl Watch {
    /// A watch that stops `interrupt`'s session and feeds `reporter`
    /// (an object with `update(step, inserted, total, max_steps)` and
    /// `close()`), if any.
    pub fn new(interrupt: Interrupt, reporter: Option<Py<PyAny>>) -> Watch {
        Watch {
            interrupt,
            reporter,
            last: Instant::now(),
            every: Duration::from_millis(100),
            raised: None,
        }
    }

    /// After a step of `engine`: signals and progress, when due.
    pub fn tick(&mut self, engine: &Engine) {
        if self.raised.is_some() || self.last.elapsed() < self.every {
            return;
        }
        self.last = Instant::now();
        let result = Python::attach(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(r) = &self.reporter {
                let counts = (
                    engine.step(),
                    engine.particles().len() as u64,
                    engine.setup().total_particles(),
                    engine.max_steps(),
                );
                r.call_method1(py, "update", counts)?;
            }
            Ok(())
        });
        if let Err(e) = result {
            self.raised = Some(e);
            self.interrupt.request();
        }
    }

    /// The run stopped: the reporter closes its bar.
    pub fn close(&mut self) {
        if let Some(r) = self.reporter.take() {
            let closed = Python::attach(|py| r.call_method0(py, "close").map(drop));
            if let Err(e) = closed
                && self.raised.is_none()
            {
                self.raised = Some(e);
            }
        }
    }
}

impl Progress for Watch {
    fn stepped(&mut self, s: &Session) {
        self.tick(s.engine());
    }

    fn ended(&mut self, _: &Session) {
        self.close();
    }
}
