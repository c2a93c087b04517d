//! The evaluation's statistics of a task's per-step info values: the mean of each over every
//! evaluated step, and the per-bin means of the groupings the task declares
//! ([`crate::task::Task::info_bins`], e.g. tracking errors per commanded-speed bin).
//!
//! A step on which the physics blew up carries no task values (its row is zeros but for the
//! `blow_up` flag), so it is left out of every statistic here; the report counts blow-ups
//! apart.

use crate::task::InfoBins;
use serde::Serialize;
use std::collections::BTreeMap;

/// One bin of a grouping in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfoBin {
    /// `[lower, upper]` edge of the bin.
    pub range: [f32; 2],
    /// Evaluated steps whose grouping value fell in the bin.
    pub steps: u64,
    /// Mean of each averaged value over those steps (absent when the bin is empty).
    pub means: BTreeMap<String, f32>,
}

/// A grouping of the report: the steps binned by one info value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BinnedInfo {
    /// The info value the steps are grouped by.
    pub by: String,
    /// The bins, in edge order.
    pub bins: Vec<InfoBin>,
    /// Steps whose grouping value lay outside every bin.
    pub outside_steps: u64,
}

struct Grouping {
    by: usize,
    values: Vec<usize>,
    spec: InfoBins,
    sums: Vec<Vec<f64>>,
    counts: Vec<u64>,
    outside: u64,
}

/// Accumulates info rows step by step.
pub struct InfoStats {
    names: Vec<String>,
    blow_up: Option<usize>,
    sums: Vec<f64>,
    steps: u64,
    groupings: Vec<Grouping>,
}

/// The bin of `v` among increasing `edges` (the last bin includes its upper edge).
fn bin_of(edges: &[f32], v: f32) -> Option<usize> {
    let last = edges.len().checked_sub(2)?;
    if !(v >= edges[0] && v <= edges[last + 1]) {
        return None;
    }
    Some(edges[1..].iter().position(|e| v < *e).unwrap_or(last))
}

impl InfoStats {
    /// Statistics over rows laid out as `names`, with the task's `groupings`. Fails naming the
    /// task and the grouping when a grouping names an unknown info value or its edges are not
    /// at least two finite, strictly increasing numbers.
    pub fn new(task: &str, names: &[String], groupings: &[InfoBins]) -> anyhow::Result<InfoStats> {
        let index = |name: &str, g: &InfoBins| {
            names.iter().position(|n| n == name).ok_or_else(|| {
                anyhow::anyhow!(
                    "task {task}: info grouping by {:?} names {name:?}, which is not one of its info values ({})",
                    g.by,
                    names.join(", ")
                )
            })
        };
        let groupings = groupings
            .iter()
            .map(|g| {
                let increasing = g.edges.windows(2).all(|w| w[0] < w[1]);
                anyhow::ensure!(
                    g.edges.len() >= 2 && increasing && g.edges.iter().all(|e| e.is_finite()),
                    "task {task}: info grouping by {:?} has edges {:?}; expected at least two finite, \
                     strictly increasing numbers",
                    g.by,
                    g.edges
                );
                let values = g.values.iter().map(|v| index(v, g)).collect::<anyhow::Result<Vec<_>>>()?;
                let bins = g.edges.len() - 1;
                Ok(Grouping {
                    by: index(&g.by, g)?,
                    sums: vec![vec![0.0; values.len()]; bins],
                    values,
                    spec: g.clone(),
                    counts: vec![0; bins],
                    outside: 0,
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(InfoStats {
            names: names.to_vec(),
            blow_up: names.iter().position(|n| n == crate::env::BLOW_UP),
            sums: vec![0.0; names.len()],
            steps: 0,
            groupings,
        })
    }

    /// Adds one env's info row of one step (a blown-up step is left out).
    pub fn add(&mut self, row: &[f32]) {
        if self.blow_up.is_some_and(|b| row[b] > 0.0) {
            return;
        }
        self.steps += 1;
        for (s, v) in self.sums.iter_mut().zip(row) {
            *s += f64::from(*v);
        }
        for g in &mut self.groupings {
            match bin_of(&g.spec.edges, row[g.by]) {
                Some(k) => {
                    g.counts[k] += 1;
                    for (s, &v) in g.sums[k].iter_mut().zip(&g.values) {
                        *s += f64::from(row[v]);
                    }
                }
                None => g.outside += 1,
            }
        }
    }

    /// The mean of every info value but the blow-up flag.
    pub fn means(&self) -> BTreeMap<String, f32> {
        self.names
            .iter()
            .zip(&self.sums)
            .enumerate()
            .filter(|(i, _)| Some(*i) != self.blow_up)
            .map(|(_, (k, s))| (k.clone(), (s / self.steps.max(1) as f64) as f32))
            .collect()
    }

    /// The groupings with their per-bin means.
    pub fn binned(&self) -> Vec<BinnedInfo> {
        self.groupings
            .iter()
            .map(|g| BinnedInfo {
                by: g.spec.by.clone(),
                bins: (0..g.counts.len())
                    .map(|k| InfoBin {
                        range: [g.spec.edges[k], g.spec.edges[k + 1]],
                        steps: g.counts[k],
                        means: if g.counts[k] == 0 {
                            BTreeMap::new()
                        } else {
                            g.spec
                                .values
                                .iter()
                                .zip(&g.sums[k])
                                .map(|(n, s)| (n.clone(), (s / g.counts[k] as f64) as f32))
                                .collect()
                        },
                    })
                    .collect(),
                outside_steps: g.outside,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["speed", "error", crate::env::BLOW_UP].iter().map(|s| s.to_string()).collect()
    }

    fn by_speed() -> InfoBins {
        InfoBins { by: "speed".into(), edges: vec![0.0, 0.5, 1.0], values: vec!["error".into()] }
    }

    #[test]
    fn bins_split_at_their_edges_and_the_last_keeps_its_upper_edge() {
        let e = [0.0, 0.5, 1.0];
        assert_eq!(
            [-0.1, 0.0, 0.49, 0.5, 1.0, 1.01, f32::NAN].map(|v| bin_of(&e, v)),
            [None, Some(0), Some(0), Some(1), Some(1), None, None]
        );
    }

    #[test]
    fn hand_computed_means_per_bin_and_blow_ups_left_out() {
        let mut s = InfoStats::new("t", &names(), &[by_speed()]).unwrap();
        for row in [[0.2, 1.0, 0.0], [0.4, 3.0, 0.0], [0.7, 10.0, 0.0], [2.0, 7.0, 0.0], [0.0, 0.0, 1.0]] {
            s.add(&row);
        }
        // Four steps count (the blown-up one does not): speed (0.2+0.4+0.7+2)/4, error 21/4.
        let m = s.means();
        assert_eq!(m.keys().collect::<Vec<_>>(), ["error", "speed"]);
        assert!((m["speed"] - 0.825).abs() < 1e-6 && (m["error"] - 5.25).abs() < 1e-6, "{m:?}");
        let b = &s.binned()[0];
        assert_eq!((b.by.as_str(), b.outside_steps), ("speed", 1));
        assert_eq!(b.bins[0], InfoBin { range: [0.0, 0.5], steps: 2, means: [("error".into(), 2.0)].into() });
        assert_eq!(b.bins[1].steps, 1);
        assert!((b.bins[1].means["error"] - 10.0).abs() < 1e-6);
    }

    #[test]
    fn an_empty_bin_has_no_means() {
        let mut s = InfoStats::new("t", &names(), &[by_speed()]).unwrap();
        s.add(&[0.1, 1.0, 0.0]);
        assert!(s.binned()[0].bins[1].means.is_empty());
    }

    #[test]
    fn bad_groupings_are_named() {
        let unknown = InfoBins { values: vec!["drift".into()], ..by_speed() };
        let err = InfoStats::new("loco", &names(), &[unknown]).err().unwrap().to_string();
        assert!(err.contains("loco") && err.contains("\"drift\"") && err.contains("speed, error"), "{err}");
        for edges in [vec![0.0], vec![0.5, 0.5], vec![0.0, f32::INFINITY]] {
            let bad = InfoBins { edges: edges.clone(), ..by_speed() };
            let err = InfoStats::new("loco", &names(), &[bad]).err().unwrap().to_string();
            assert!(err.contains("strictly increasing"), "{edges:?}: {err}");
        }
    }
}
