//! The demo's five-line summary: dives flown, the final map's RMSE against the true bed, its
//! total variance, the lawnmower's figures at the same budget, and the time taken. Each
//! line is `label: figures`, numbers first after the label, so scripts can read them.

use crate::experiment::DiveMetrics;

/// What the summary reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// How the mission ended (`mission.json`'s `status`).
    pub status: String,
    /// The adaptivity policy's name.
    pub policy: String,
    /// Dives in all, initial survey included.
    pub budget: usize,
    /// Dives of the initial survey.
    pub initial: usize,
    /// Dives flown.
    pub flown: usize,
    /// The daemon's final map against the true bed, m.
    pub rmse: f64,
    /// A flat guess at the true mean depth, m (see [`super::flat_guess_rmse`]).
    pub flat_rmse: f64,
    /// The daemon's final map (its own, re-learned model), m⁴.
    pub total_variance: f64,
    /// The mission's dives re-flown under the comparison model.
    pub mission: Option<DiveMetrics>,
    /// The lawnmower arm's figures at the mission's dive count (its last at or before it).
    pub lawnmower: Option<DiveMetrics>,
    /// The overlap arm's figures at the mission's dive count (its last at or before it).
    pub overlap: Option<DiveMetrics>,
    /// Whole demo, wall seconds.
    pub wall_s: f64,
    /// The mission alone (the daemon's flight of it), wall seconds.
    pub mission_wall_s: f64,
}

fn pair(m: Option<DiveMetrics>) -> String {
    match m {
        Some(m) => format!(
            "total variance {:.1} m⁴, RMSE {:.3} m",
            m.total_variance, m.rmse
        ),
        None => "not flown".into(),
    }
}

impl Summary {
    /// The five lines, without newlines.
    pub fn lines(&self) -> [String; 5] {
        [
            format!(
                "dives flown: {} of {} ({} initial, {} chosen by the planner; policy {}, mission {})",
                self.flown,
                self.budget,
                self.initial.min(self.flown),
                self.flown.saturating_sub(self.initial),
                self.policy,
                self.status
            ),
            format!(
                "final map RMSE: {:.3} m against the true bed (a flat guess at its mean depth: {:.3} m)",
                self.rmse, self.flat_rmse
            ),
            format!(
                "total variance: {:.1} m⁴ (the daemon's map); the mission's dives under the comparison model: {}",
                self.total_variance,
                pair(self.mission)
            ),
            format!(
                "lawnmower at the same budget: {} (overlap: {}), comparison model",
                pair(self.lawnmower),
                pair(self.overlap)
            ),
            format!(
                "time: {:.1} s wall ({:.1} s the mission)",
                self.wall_s, self.mission_wall_s
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_labelled_lines_with_the_figures() {
        let m = |tv, r| {
            Some(DiveMetrics {
                n: 4,
                total_variance: tv,
                rmse: r,
            })
        };
        let s = Summary {
            status: "completed".into(),
            policy: "replan".into(),
            budget: 4,
            initial: 2,
            flown: 4,
            rmse: 0.25,
            flat_rmse: 1.5,
            total_variance: 12.34,
            mission: m(10.0, 0.2),
            lawnmower: m(20.0, 0.3),
            overlap: None,
            wall_s: 30.0,
            mission_wall_s: 20.0,
        };
        let l = s.lines();
        assert_eq!(
            l[0],
            "dives flown: 4 of 4 (2 initial, 2 chosen by the planner; policy replan, mission completed)"
        );
        assert!(l[1].starts_with("final map RMSE: 0.250 m") && l[1].contains("1.500 m"));
        assert!(l[2].starts_with("total variance: 12.3 m⁴"));
        assert!(l[3].starts_with("lawnmower at the same budget: total variance 20.0 m⁴, RMSE 0.300 m (overlap: not flown)"));
        assert_eq!(l[4], "time: 30.0 s wall (20.0 s the mission)");
        assert!(l.iter().all(|x| !x.contains('\n')));
    }
}
