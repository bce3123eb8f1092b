//! Pacing simulated time against the wall clock: the simulation itself runs on its own clock
//! in fixed steps; only this decides when the I/O shell may take the next step. Pure: the
//! wall-clock reading is an argument.

use std::time::Duration;

/// Lets simulated time run at most `speedup` × wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacer {
    speedup: f64,
    /// Longest single wait, so signals and port traffic are looked at often.
    max_wait: Duration,
}

impl Pacer {
    /// A pacer letting simulated time run at most `speedup` × wall time.
    pub fn new(speedup: f64) -> Self {
        Pacer {
            speedup,
            max_wait: Duration::from_millis(20),
        }
    }

    /// How long to wait before stepping, given the simulated seconds done and the wall time
    /// since the start; `None`: step now (behind or on time — never skip ahead).
    pub fn wait(&self, sim_elapsed_s: f64, wall_elapsed: Duration) -> Option<Duration> {
        let due = Duration::from_secs_f64(sim_elapsed_s / self.speedup);
        (due > wall_elapsed).then(|| (due - wall_elapsed).min(self.max_wait))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_time_runs_at_the_speedup() {
        let p = Pacer::new(20.0);
        // 10 simulated seconds are due after 0.5 wall seconds.
        assert_eq!(p.wait(10.0, Duration::from_millis(500)), None);
        assert_eq!(p.wait(10.0, Duration::from_millis(600)), None);
        assert_eq!(
            p.wait(10.0, Duration::from_millis(490)),
            Some(Duration::from_millis(10))
        );
        // Long waits are cut short.
        assert_eq!(
            p.wait(10.0, Duration::ZERO),
            Some(Duration::from_millis(20))
        );
        // Stepping a fake clock: 600 s at 20× takes 30 s of wall time.
        let (mut sim, mut wall) = (0.0, Duration::ZERO);
        while sim < 600.0 {
            match p.wait(sim, wall) {
                Some(w) => wall += w,
                None => sim += 0.01,
            }
        }
        assert!((wall.as_secs_f64() - 30.0).abs() < 0.01, "{wall:?}");
    }
}
