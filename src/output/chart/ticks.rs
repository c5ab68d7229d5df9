//! The ticks of an axis: round steps (1, 2 or 5 times a power of ten) over
//! a range, and their labels.

use super::canvas::text_width;
use embedded_graphics::mono_font::MonoFont;

/// The ticks of an axis over `lo..=hi`: its bounds and step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ticks {
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
}

impl Ticks {
    /// Ticks over `lo..=hi`, about `target` of them, at a step of 1, 2 or 5
    /// times a power of ten (or exactly `step`, when given). With `widen`
    /// the bounds grow outward to whole steps. An empty or inverted range
    /// is widened to a unit one.
    pub fn new(lo: f64, hi: f64, target: usize, step: Option<f64>, widen: bool) -> Ticks {
        let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (0.0, 1.0)
        };
        if hi <= lo {
            if lo == 0.0 {
                hi = 1.0;
            } else {
                let d = lo.abs() * 0.5;
                (lo, hi) = (lo - d, hi + d);
            }
        }
        let step = match step {
            Some(s) if s > 0.0 && s.is_finite() => s,
            _ => nice_step((hi - lo) / target.max(1) as f64),
        };
        if widen {
            lo = (lo / step + 1e-9).floor() * step;
            hi = (hi / step - 1e-9).ceil() * step;
        }
        Ticks { lo, hi, step }
    }

    /// The tick values: the multiples of the step within the bounds.
    pub fn values(&self) -> Vec<f64> {
        let first = (self.lo / self.step - 1e-9).ceil() as i64;
        let last = (self.hi / self.step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * self.step).collect()
    }

    /// Width in pixels of the widest tick label in `font`.
    pub fn widest_label(&self, font: &MonoFont<'_>) -> i64 {
        self.values()
            .iter()
            .map(|&v| text_width(&self.label(v), font))
            .max()
            .unwrap_or(0) as i64
    }

    /// The label of tick value `v`: as many decimals as the step needs.
    pub fn label(&self, v: f64) -> String {
        let decimals = (0..=9)
            .find(|&d| {
                let s = self.step * 10f64.powi(d);
                (s - s.round()).abs() < 1e-6 * s.max(1.0)
            })
            .unwrap_or(9) as usize;
        let v = if v.abs() < self.step * 1e-9 { 0.0 } else { v };
        format!("{v:.decimals$}")
    }
}

/// 1, 2 or 5 times a power of ten, the first at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw > 0.0 && raw.is_finite()) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let n = if f <= 1.0 + 1e-9 {
        1.0
    } else if f <= 2.0 + 1e-9 {
        2.0
    } else if f <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    n * mag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers() {
        let t = Ticks::new(0.0, 37.0, 5, None, true);
        assert_eq!((t.lo, t.hi, t.step), (0.0, 40.0, 10.0));
        let t = Ticks::new(0.0, 0.56, 5, None, true);
        assert_eq!(t.step, 0.2);
        assert_eq!(t.values().len(), 4);
        assert_eq!(t.label(0.4), "0.4");
        assert_eq!(t.label(0.0), "0.0");
        let t = Ticks::new(0.0, 1.0, 4, Some(0.25), false);
        assert_eq!(t.label(0.75), "0.75");
        let t = Ticks::new(0.0, 12_000.0, 6, None, true);
        assert_eq!(t.step, 2000.0);
        assert_eq!(t.label(12_000.0), "12000");
        // Degenerate ranges still give an axis.
        let t = Ticks::new(0.0, 0.0, 5, None, true);
        assert!(t.hi > t.lo && !t.values().is_empty());
        let t = Ticks::new(3.0, 3.0, 5, None, true);
        assert!(t.lo < 3.0 && t.hi > 3.0);
    }
}
