//! Greedy selection by marginal gain, plain and lazy (a priority queue of stale gains, valid
//! because the objective is submodular). Ties go to the lowest candidate index, so both pick
//! the same dives.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::footprint::Footprint;
use super::objective::DropOff;

/// A set objective greedy can maximise: the gain of candidate `k` given what is committed.
pub trait Gains {
    /// Gain of adding candidate `k` to what is committed.
    fn gain(&mut self, k: usize) -> f64;
    /// Commit candidate `k`.
    fn commit(&mut self, k: usize);
}

/// Drop-off objective over precomputed candidate footprints.
pub struct DropOffGains<'a> {
    /// The drop-off state, updated on commit.
    pub model: &'a mut DropOff,
    /// Candidate `k`'s footprint at index `k`.
    pub footprints: &'a [Footprint],
}

impl Gains for DropOffGains<'_> {
    fn gain(&mut self, k: usize) -> f64 {
        self.model.gain(&self.footprints[k])
    }
    fn commit(&mut self, k: usize) {
        self.model.add(&self.footprints[k]);
    }
}

/// Larger gain first, then lower index.
fn better(a: (f64, usize), b: (f64, usize)) -> bool {
    match a.0.total_cmp(&b.0) {
        Ordering::Greater => true,
        Ordering::Less => false,
        Ordering::Equal => a.1 < b.1,
    }
}

/// Plain greedy: every round, every remaining candidate's gain. Returns chosen indices in
/// the order chosen (at most `budget`, fewer if candidates run out).
pub fn plain(obj: &mut impl Gains, n: usize, budget: usize) -> Vec<usize> {
    let mut used = vec![false; n];
    let mut chosen = Vec::new();
    while chosen.len() < budget.min(n) {
        let mut best: Option<(f64, usize)> = None;
        for k in (0..n).filter(|&k| !used[k]) {
            let g = (obj.gain(k), k);
            if best.is_none_or(|b| better(g, b)) {
                best = Some(g);
            }
        }
        let (_, k) = best.expect("a candidate remains");
        used[k] = true;
        obj.commit(k);
        chosen.push(k);
    }
    chosen
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    gain: f64,
    k: usize,
    /// Round in which `gain` was computed.
    round: usize,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.gain.total_cmp(&o.gain).then_with(|| o.k.cmp(&self.k))
    }
}

/// Lazy greedy: a stale gain is an upper bound on the current one (submodularity), so only
/// the top of the queue is re-evaluated. Picks exactly what [`plain`] picks: gains are sums in
/// a fixed order, which floating point keeps monotone.
pub fn lazy(obj: &mut impl Gains, n: usize, budget: usize) -> Vec<usize> {
    let mut heap: BinaryHeap<Entry> = (0..n)
        .map(|k| Entry {
            gain: obj.gain(k),
            k,
            round: 0,
        })
        .collect();
    let mut chosen = Vec::new();
    let mut round = 0;
    while chosen.len() < budget {
        let Some(top) = heap.pop() else { break };
        if top.round == round {
            obj.commit(top.k);
            chosen.push(top.k);
            round += 1;
        } else {
            heap.push(Entry {
                gain: obj.gain(top.k),
                k: top.k,
                round,
            });
        }
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Grid, GridMap};
    use crate::plan::footprint::Swath;
    use crate::plan::objective::value_of;
    use crate::plan::transect::Transect;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    fn instance(seed: u64, n: usize) -> (GridMap, Vec<Transect>, Swath) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let grid = Grid::new(0.0, 0.0, 60.0, 40.0, 2.0).unwrap();
        let variance = (0..grid.len())
            .map(|_| rng.random_range(0.01..2.0))
            .collect();
        let map = GridMap {
            grid,
            depth: vec![0.0; grid.len()],
            variance,
        };
        let cands = (0..n)
            .map(|_| {
                let c = [rng.random_range(5.0..55.0), rng.random_range(5.0..35.0)];
                Transect::from_centre(
                    c,
                    rng.random_range(0.0..180.0),
                    rng.random_range(10.0..40.0),
                )
            })
            .collect();
        let sw = Swath {
            min: rng.random_range(0.0..3.0),
            max: rng.random_range(5.0..12.0),
        };
        (map, cands, sw)
    }

    fn run(
        map: &GridMap,
        cands: &[Transect],
        sw: Swath,
        alpha: f64,
        budget: usize,
        lazy_: bool,
    ) -> Vec<usize> {
        let mut m = DropOff::new(map, sw, alpha);
        let fps: Vec<_> = cands.iter().map(|t| m.footprint(t)).collect();
        let mut g = DropOffGains {
            model: &mut m,
            footprints: &fps,
        };
        if lazy_ {
            lazy(&mut g, cands.len(), budget)
        } else {
            plain(&mut g, cands.len(), budget)
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn greedy_reaches_1_minus_1_over_e_of_brute_force(
            seed in any::<u64>(), n in 3usize..=12, alpha in 0.3f64..3.0,
        ) {
            let (map, cands, sw) = instance(seed, n);
            let pick = run(&map, &cands, sw, alpha, 3, true);
            let j = |s: &[usize]| {
                let ts: Vec<Transect> = s.iter().map(|&k| cands[k]).collect();
                value_of(&map, sw, alpha, &ts)
            };
            let mut best = 0.0f64;
            for a in 0..n { for b in a + 1..n { for c in b + 1..n {
                best = best.max(j(&[a, b, c]));
            }}}
            let got = j(&pick);
            prop_assert!(got >= (1.0 - (-1.0f64).exp()) * best - 1e-9, "{got} vs optimum {best}");
        }

        #[test]
        fn lazy_picks_what_plain_picks(seed in any::<u64>(), n in 1usize..=40, budget in 1usize..=10) {
            let (map, cands, sw) = instance(seed, n);
            // Duplicate candidates force exact ties, which must break the same way.
            let mut c2 = cands.clone();
            c2.extend_from_slice(&cands[..n / 2]);
            prop_assert_eq!(
                run(&map, &c2, sw, 1.0, budget, true),
                run(&map, &c2, sw, 1.0, budget, false)
            );
        }
    }
}
