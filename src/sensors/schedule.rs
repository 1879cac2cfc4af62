//! When a sensor samples: at its own rate, on the control instants. A sensor of rate f samples
//! at the first control instant at or after each k/f, so a rate that does not divide the
//! control rate samples with up to one period of jitter, and the time stamp it reports is the
//! instant it actually sampled (what a robot's driver stamps).

/// The sample times k/rate, k = 0, 1, 2, …
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Schedule {
    period_s: f64,
    /// k of the next sample.
    next: u64,
}

/// Slack on "at or after": control instants are sums of periods, off by rounding.
const SLACK_S: f64 = 1e-9;

impl Schedule {
    pub(crate) fn new(rate_hz: f64) -> Schedule {
        Schedule {
            period_s: 1.0 / rate_hz,
            next: 0,
        }
    }

    /// Whether a sample is due at `t_s`; if so, the schedule moves past `t_s`.
    pub(crate) fn due(&mut self, t_s: f64) -> bool {
        if t_s + SLACK_S < self.next as f64 * self.period_s {
            return false;
        }
        while self.next as f64 * self.period_s <= t_s + SLACK_S {
            self.next += 1;
        }
        true
    }

    pub(crate) fn period_s(&self) -> f64 {
        self.period_s
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        let mut next = self.next as f64;
        f(&mut next);
        self.next = next as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_at_its_rate_on_the_control_grid() {
        let mut s = Schedule::new(100.0);
        let due: Vec<usize> = (0..100).filter(|k| s.due(*k as f64 * 1e-3)).collect();
        assert_eq!(due, (0..10).map(|k| k * 10).collect::<Vec<_>>());
        // 30 Hz on a 1 kHz grid: the first instant at or after k/30.
        let mut s = Schedule::new(30.0);
        let due: Vec<usize> = (0..=100).filter(|k| s.due(*k as f64 * 1e-3)).collect();
        assert_eq!(due, vec![0, 34, 67, 100]);
    }
}
