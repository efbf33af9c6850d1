//! Summaries of diagrams: total persistence, Betti curves, densities of superposed diagrams.

use crate::diagram::Diagram;
use crate::persistence::Order;
use serde::{Deserialize, Serialize};

/// `Σ |d − b|^p` over the diagram, essential points closed at `end`.
pub fn total_persistence(diagram: &Diagram, end: f64, p: f64) -> f64 {
    diagram
        .pairs
        .iter()
        .map(|q| {
            let l = q.lifetime(end);
            if p == 1.0 {
                l
            } else {
                l.powf(p)
            }
        })
        // From +0: `sum()` of f64 starts at −0, so an empty diagram would give −0.
        .fold(0.0, |total, l| total + l)
}

/// A Betti curve as an exact step function of the threshold.
///
/// `steps` lists, in filtration order, each threshold where the Betti number changes and its
/// value from there on. Under superlevel, `β(t)` is the value of the last step whose threshold
/// is `≥ t`; under sublevel, of the last step whose threshold is `≤ t`; 0 before the first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BettiCurve {
    /// Filtration direction.
    pub order: Order,
    /// `(threshold, β from this threshold on)`, in filtration order.
    pub steps: Vec<(f64, usize)>,
}

impl BettiCurve {
    /// The Betti curve of one diagram: a point `(b, d)` counts on `[b, d)` along the
    /// filtration, an essential point from `b` on.
    pub fn from_diagram(diagram: &Diagram, order: Order) -> Self {
        let sign = order.sign();
        let mut events: Vec<(f64, i64)> = Vec::with_capacity(2 * diagram.pairs.len());
        for p in &diagram.pairs {
            events.push((sign * p.birth, 1));
            if let Some(d) = p.death() {
                events.push((sign * d, -1));
            }
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut steps: Vec<(f64, usize)> = Vec::new();
        let mut value: i64 = 0;
        let mut k = 0;
        while k < events.len() {
            let key = events[k].0;
            while k < events.len() && events[k].0 == key {
                value += events[k].1;
                k += 1;
            }
            if steps.last().map(|s| s.1 as i64) != Some(value) {
                steps.push((sign * key, value as usize));
            }
        }
        BettiCurve { order, steps }
    }

    /// `β(t)`.
    pub fn at(&self, t: f64) -> usize {
        let key = self.order.sign() * t;
        let sign = self.order.sign();
        // Steps are ascending in key; find the last with key ≤ t's key.
        let idx = self.steps.partition_point(|&(x, _)| sign * x <= key);
        if idx == 0 {
            0
        } else {
            self.steps[idx - 1].1
        }
    }

    /// `β` at each threshold of `grid`.
    pub fn sample(&self, grid: &[f64]) -> Vec<usize> {
        grid.iter().map(|&t| self.at(t)).collect()
    }
}

/// `k` evenly spaced thresholds from `start` to `stop` inclusive (`k = 1` gives `[start]`).
pub fn linear_grid(start: f64, stop: f64, k: usize) -> Vec<f64> {
    (0..k).map(|i| linear_grid_at(start, stop, k, i)).collect()
}

/// Threshold `i` of [`linear_grid`]`(start, stop, k)`, for grids written out one point at a
/// time rather than held.
pub fn linear_grid_at(start: f64, stop: f64, k: usize, i: usize) -> f64 {
    if k <= 1 {
        return start;
    }
    let x = start + (stop - start) * i as f64 / (k - 1) as f64;
    if x.is_finite() {
        x
    } else {
        // Ends near ±f64::MAX: the difference overflows, the weighted mean does not.
        let t = i as f64 / (k - 1) as f64;
        start * (1.0 - t) + stop * t
    }
}

/// A 2D histogram of the points of many diagrams in the (birth, death) plane: the density of
/// superposed diagrams. Essential points are placed at death = `end`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagramDensity {
    /// Bin edges along birth (`bins + 1` values, ascending).
    pub birth_edges: Vec<f64>,
    /// Bin edges along death.
    pub death_edges: Vec<f64>,
    /// `counts[i][j]`: points with birth in bin `i` and death in bin `j`, divided by the number
    /// of diagrams (so it is a mean per diagram).
    pub counts: Vec<Vec<f64>>,
    /// Points that fell outside the ranges.
    pub outside: usize,
}

/// Superposes `diagrams` on a `bins × bins` grid over `[lo, hi]` in both birth and death.
pub fn diagram_density(
    diagrams: &[&Diagram],
    end: f64,
    lo: f64,
    hi: f64,
    bins: usize,
) -> DiagramDensity {
    let edges = linear_grid(lo, hi, bins + 1);
    let mut counts = vec![vec![0.0; bins]; bins];
    let mut outside = 0;
    let bin = |x: f64| -> Option<usize> {
        if bins == 0 || !(lo..=hi).contains(&x) || hi <= lo {
            return None;
        }
        Some((((x - lo) / (hi - lo) * bins as f64) as usize).min(bins - 1))
    };
    let scale = 1.0 / diagrams.len().max(1) as f64;
    for d in diagrams {
        for p in &d.pairs {
            match (bin(p.birth), bin(p.death_or(end))) {
                (Some(i), Some(j)) => counts[i][j] += scale,
                _ => outside += 1,
            }
        }
    }
    DiagramDensity {
        birth_edges: edges.clone(),
        death_edges: edges,
        counts,
        outside,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagram::PersistencePair;

    fn diagram(points: &[(f64, Option<f64>)]) -> Diagram {
        Diagram {
            dimension: 0,
            pairs: points
                .iter()
                .map(|&(b, d)| PersistencePair::new(b, d))
                .collect(),
        }
    }

    #[test]
    fn superlevel_curve_counts_half_open_intervals() {
        let d = diagram(&[(5.0, None), (4.0, Some(2.0))]);
        let c = BettiCurve::from_diagram(&d, Order::Superlevel);
        assert_eq!(c.steps, vec![(5.0, 1), (4.0, 2), (2.0, 1)]);
        assert_eq!(c.at(6.0), 0);
        assert_eq!(c.at(5.0), 1);
        assert_eq!(c.at(4.0), 2);
        assert_eq!(c.at(2.5), 2);
        assert_eq!(c.at(2.0), 1, "dead at its death threshold");
        assert_eq!(c.at(-1.0), 1);
    }

    #[test]
    fn sublevel_curve() {
        let d = diagram(&[(1.0, Some(3.0)), (2.0, None)]);
        let c = BettiCurve::from_diagram(&d, Order::Sublevel);
        assert_eq!(
            c.sample(&[0.0, 1.0, 2.0, 2.9, 3.0, 9.0]),
            vec![0, 1, 2, 2, 1, 1]
        );
    }

    #[test]
    fn total_persistence_powers() {
        let d = diagram(&[(5.0, None), (4.0, Some(2.0))]);
        assert_eq!(total_persistence(&d, 0.0, 1.0), 7.0);
        assert_eq!(total_persistence(&d, 0.0, 2.0), 29.0);
    }

    #[test]
    fn density_bins_and_normalises() {
        let a = diagram(&[(0.5, Some(0.1)), (0.9, None)]);
        let b = diagram(&[(0.55, Some(0.15))]);
        let dens = diagram_density(&[&a, &b], 0.0, 0.0, 1.0, 2);
        assert_eq!(dens.counts, vec![vec![0.0, 0.0], vec![1.5, 0.0]]);
        assert_eq!(dens.outside, 0);
    }
}
