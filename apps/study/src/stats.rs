//! Small statistics: mean ± standard deviation over frames, least-squares lines, and the
//! critical-form fit `η_r ∝ ((τ1^J − τ1)/N)^α` of figure 7.

use serde::{Deserialize, Serialize};

/// Mean, sample standard deviation (n − 1 in the denominator; 0 for a single value), count,
/// and the standard error of the mean with the samples' correlation accounted for (block
/// averaging). Non-finite inputs are ignored; with no values mean and std are `None`.
///
/// The values are a time series (frames in strain order): consecutive frames 0.01 strain
/// apart are strongly correlated, so `std/√n` would understate the error several times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean over the values.
    pub mean: Option<f64>,
    /// Sample standard deviation.
    pub std: Option<f64>,
    /// Number of values used.
    pub n: usize,
    /// Standard error of the mean by block averaging (see [`block_error`]); `None` with fewer
    /// than two values.
    #[serde(default)]
    pub sem: Option<f64>,
}

/// The smallest number of blocks a blocking level may have to be trusted.
pub const MIN_BLOCKS: usize = 8;

/// Standard error of the mean of a correlated series by block averaging (Flyvbjerg and
/// Petersen): average neighbouring pairs repeatedly; at each level the blocks' spread gives an
/// estimate that grows with the block length until blocks are longer than the correlation,
/// then stays flat. Returns the largest estimate among levels with at least [`MIN_BLOCKS`]
/// blocks (the plateau, or a lower bound when the series is too short to reach it), and never
/// less than the independent-samples error. `None` with fewer than two values.
pub fn block_error(values: &[f64]) -> Option<f64> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let naive = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (var / v.len() as f64).sqrt()
    };
    let mut best = naive(values);
    let mut level: Vec<f64> = values.to_vec();
    while level.len() / 2 >= MIN_BLOCKS {
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        best = best.max(naive(&level));
    }
    Some(best)
}

impl Stat {
    /// The statistics of `values` (non-finite ones skipped), taken as a series in time order.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Stat {
        let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Stat::default();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Stat {
            mean: Some(mean),
            std: Some(std),
            n,
            sem: block_error(&v),
        }
    }

    /// Standard error of the mean (correlation accounted for) or NaN.
    pub fn e(&self) -> f64 {
        self.sem.unwrap_or(f64::NAN)
    }

    /// The effective number of independent samples, `(std / sem)²` (NaN without an error).
    pub fn effective_n(&self) -> f64 {
        match (self.std, self.sem) {
            (Some(s), Some(e)) if e > 0.0 => (s / e).powi(2),
            _ => f64::NAN,
        }
    }

    /// Mean or NaN.
    pub fn m(&self) -> f64 {
        self.mean.unwrap_or(f64::NAN)
    }

    /// Standard deviation or NaN.
    pub fn s(&self) -> f64 {
        self.std.unwrap_or(f64::NAN)
    }

    /// `mean ± std` with `digits` decimals (a value that rounds to zero prints as 0, never
    /// as −0), or "–" without data.
    pub fn show(&self, digits: usize) -> String {
        let tidy = |x: f64| {
            if x.abs() < 0.5 * 10f64.powi(-(digits as i32)) {
                0.0
            } else {
                x
            }
        };
        match (self.mean, self.std) {
            (Some(m), Some(d)) => format!("{:.*} ± {:.*}", digits, tidy(m), digits, tidy(d)),
            _ => "–".into(),
        }
    }

    /// `mean ± standard error` with `digits` decimals (correlation accounted for), or "–".
    pub fn show_error(&self, digits: usize) -> String {
        Stat {
            std: self.sem.or(self.std.map(|_| 0.0)),
            ..*self
        }
        .show(digits)
    }
}

/// Least-squares line `y = a + b x`; returns `(a, b, r²)`, or `None` with fewer than two distinct x.
pub fn linear_fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let pts: Vec<_> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some((a, b, r2))
}

/// The result of fitting `η_r = A ((τ1^J − τ1)/N)^α`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalFit {
    /// Fitted τ1^J/N.
    pub tau1_j: f64,
    /// Fitted exponent α (the paper: −1.8).
    pub exponent: f64,
    /// Prefactor A.
    pub prefactor: f64,
    /// r² of the log–log line at the best τ1^J.
    pub r2: f64,
    /// Weighted squared residuals of `ln η_r` per degree of freedom: about 1 where the law
    /// describes the points within their errors, far above where it does not (NaN without a
    /// degree of freedom; for an unweighted fit, the mean squared residual).
    pub chi2_per_dof: f64,
    /// Points used.
    pub points: usize,
}

/// Fit `η_r = A (t_J − t)^α` to points `(t = τ1/N, η_r)` by scanning `t_J` above the largest
/// t (from 1 % to 3× the range of t beyond it) and, for each, a least-squares line in log–log; the `t_J`
/// with the smallest residual wins. Needs at least 3 points with positive η_r.
pub fn critical_fit(points: &[(f64, f64)]) -> Option<CriticalFit> {
    let weighted: Vec<(f64, f64, f64)> = points.iter().map(|&(t, e)| (t, e, 1.0)).collect();
    critical_fit_weighted(&weighted, 4000)
}

/// One state point for [`critical_fit_with_errors`]: τ1/N and η_r with their standard errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitPoint {
    /// τ1/N.
    pub t: f64,
    /// Its standard error.
    pub t_err: f64,
    /// η_r.
    pub eta: f64,
    /// Its standard error.
    pub eta_err: f64,
}

/// A critical fit with 95 % intervals from a parametric bootstrap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalInterval {
    /// The fit to the measured means, each point weighted by `1/σ²` of its `ln η_r`.
    pub fit: CriticalFit,
    /// 2.5 % and 97.5 % quantiles of the exponent over the resamples.
    pub exponent_95: (f64, f64),
    /// The same for τ1^J/N.
    pub tau1_j_95: (f64, f64),
    /// Resamples that gave a fit.
    pub resamples: usize,
}

/// [`critical_fit`] with the points' errors: the fit weights each point by its `ln η_r`
/// error, and the 95 % intervals come from refitting `resamples` copies of the data, each
/// drawn point by point with replacement (a case bootstrap) and every drawn `t` and `ln η_r`
/// moved by a normal deviate of its standard error (seeded, so reproducible). The case draw is
/// what widens the interval where the points scatter about the law by more than their errors
/// (`chi2_per_dof` ≫ 1); the deviates alone would not. Points with a missing or zero error get
/// the median error of the others.
pub fn critical_fit_with_errors(
    points: &[FitPoint],
    resamples: usize,
    seed: u64,
) -> Option<CriticalInterval> {
    fit_with_errors(points, None, resamples, seed)
}

/// [`critical_fit_with_errors`] with τ1^J/N given instead of fitted, `(value, standard
/// error)`, as the paper measured it (at its jamming state): the exponent is the log–log slope
/// over the points below it, and each resample draws τ1^J within its error too.
pub fn critical_fit_at_with_errors(
    points: &[FitPoint],
    tau1_j: (f64, f64),
    resamples: usize,
    seed: u64,
) -> Option<CriticalInterval> {
    fit_with_errors(points, Some(tau1_j), resamples, seed)
}

fn fit_with_errors(
    points: &[FitPoint],
    fixed: Option<(f64, f64)>,
    resamples: usize,
    seed: u64,
) -> Option<CriticalInterval> {
    use rand::{Rng, SeedableRng};
    let pts: Vec<FitPoint> = points
        .iter()
        .copied()
        .filter(|p| p.t.is_finite() && p.eta.is_finite() && p.eta > 0.0)
        .collect();
    let median = |mut v: Vec<f64>| -> f64 {
        v.retain(|x| x.is_finite() && *x > 0.0);
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let log_err = |p: &FitPoint| p.eta_err / p.eta;
    let typical_log = median(pts.iter().map(log_err).collect());
    let typical_t = median(pts.iter().map(|p| p.t_err).collect());
    let or = |x: f64, fallback: f64| {
        if x.is_finite() && x > 0.0 {
            x
        } else {
            fallback
        }
    };
    let sig: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| (or(p.t_err, typical_t), or(log_err(p), typical_log)))
        .collect();
    let weight = |s: f64| if s > 0.0 { 1.0 / (s * s) } else { 1.0 };
    let data: Vec<(f64, f64, f64)> = pts
        .iter()
        .zip(&sig)
        .map(|(p, &(_, sl))| (p.t, p.eta, weight(sl)))
        .collect();
    let fit_to = |data: &[(f64, f64, f64)], tj: Option<f64>, steps: usize| match tj {
        Some(tj) => critical_fit_fixed(data, tj),
        None => critical_fit_weighted(data, steps),
    };
    let fit = fit_to(&data, fixed.map(|f| f.0), 4000)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut normal = move || {
        // Box–Muller: one standard normal from two uniforms.
        let (u, v): (f64, f64) = (rng.gen_range(f64::EPSILON..1.0), rng.gen());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut pick = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let (mut alphas, mut tjs) = (Vec::new(), Vec::new());
    for _ in 0..resamples {
        let copy: Vec<(f64, f64, f64)> = (0..data.len())
            .map(|_| {
                let k = pick.gen_range(0..data.len());
                let ((t, e, w), (st, sl)) = (data[k], sig[k]);
                (t + st * normal(), e * (sl * normal()).exp(), w)
            })
            .collect();
        let tj = fixed.map(|(t, e)| t + or(e, 0.0).min(t.abs()) * normal());
        if let Some(f) = fit_to(&copy, tj, 1000) {
            alphas.push(f.exponent);
            tjs.push(f.tau1_j);
        }
    }
    let quantiles = |mut v: Vec<f64>| -> (f64, f64) {
        if v.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        (at(0.025), at(0.975))
    };
    Some(CriticalInterval {
        fit,
        resamples: alphas.len(),
        exponent_95: quantiles(alphas),
        tau1_j_95: quantiles(tjs),
    })
}

/// Weighted least-squares line `y = a + b x` (weights `w`), returning `(a, b, r²)`.
fn weighted_line(points: &[(f64, f64, f64)]) -> Option<(f64, f64, f64)> {
    let sw: f64 = points.iter().map(|p| p.2).sum();
    if points.len() < 2 || sw <= 0.0 {
        return None;
    }
    let mx = points.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let my = points.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sxx: f64 = points.iter().map(|p| p.2 * (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| p.2 * (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = points.iter().map(|p| p.2 * (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some((my - b * mx, b, r2))
}

/// The weighted log–log line of `η_r` against `t_J − t` over the points with `t < t_J`
/// (at least 3), with `t_J` given.
fn critical_fit_fixed(points: &[(f64, f64, f64)], tj: f64) -> Option<CriticalFit> {
    if !tj.is_finite() {
        return None;
    }
    let logs: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|(t, e, w)| t.is_finite() && *t < tj && e.is_finite() && *e > 0.0 && w.is_finite())
        .map(|&(t, e, w)| ((tj - t).ln(), e.ln(), w))
        .collect();
    if logs.len() < 3 {
        return None;
    }
    let (a, b, r2) = weighted_line(&logs)?;
    Some(CriticalFit {
        tau1_j: tj,
        exponent: b,
        prefactor: a.exp(),
        r2,
        chi2_per_dof: per_dof(residual(&logs, a, b), logs.len(), 2),
        points: logs.len(),
    })
}

/// Weighted squared residuals of `(x, y, w)` points about the line `y = a + b x`.
fn residual(points: &[(f64, f64, f64)], a: f64, b: f64) -> f64 {
    points
        .iter()
        .map(|&(x, y, w)| w * (y - a - b * x).powi(2))
        .sum()
}

/// `chi2` per degree of freedom of `n` points and `params` fitted parameters (NaN without one).
fn per_dof(chi2: f64, n: usize, params: usize) -> f64 {
    if n > params {
        chi2 / (n - params) as f64
    } else {
        f64::NAN
    }
}

/// The scan of [`critical_fit`] on `(t, η_r, weight)` points with `steps` trial values of t_J.
fn critical_fit_weighted(points: &[(f64, f64, f64)], steps: usize) -> Option<CriticalFit> {
    let pts: Vec<_> = points
        .iter()
        .copied()
        .filter(|(t, e, w)| t.is_finite() && e.is_finite() && *e > 0.0 && w.is_finite())
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let tmax = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let tmin = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let span = (tmax - tmin).max(1e-3 * tmax.abs().max(1e-3));
    let mut best: Option<(f64, CriticalFit)> = None;
    for k in 1..=steps {
        // Denser near tmax: tJ = tmax + span (0.01 + 3 (k/steps)^2); the 1 % margin keeps
        // the point nearest jamming from dominating the log–log fit through ln(tJ − t) → −∞.
        let u = k as f64 / steps as f64;
        let tj = tmax + span * (0.01 + 3.0 * u * u);
        let logs: Vec<(f64, f64, f64)> = pts
            .iter()
            .map(|&(t, e, w)| ((tj - t).ln(), e.ln(), w))
            .collect();
        let Some((a, b, r2)) = weighted_line(&logs) else {
            continue;
        };
        let res = residual(&logs, a, b);
        if best.as_ref().is_none_or(|(r, _)| res < *r) {
            best = Some((
                res,
                CriticalFit {
                    tau1_j: tj,
                    exponent: b,
                    prefactor: a.exp(),
                    r2,
                    chi2_per_dof: per_dof(res, pts.len(), 3),
                    points: pts.len(),
                },
            ));
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn show_never_prints_negative_zero() {
        assert_eq!(Stat::of([-1e-9, 1e-9]).show(2), "0.00 ± 0.00");
        assert_eq!(Stat::of([1.0, 3.0]).show(1), "2.0 ± 1.4");
        assert_eq!(Stat::of([f64::NAN]).show(2), "–");
    }

    #[test]
    fn stat_by_hand() {
        let s = Stat::of([1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(s.n, 3);
        assert_eq!(s.mean, Some(2.0));
        assert_eq!(s.std, Some(1.0));
        assert_eq!(Stat::of([]).mean, None);
        assert_eq!(Stat::of([5.0]).std, Some(0.0));
    }

    /// An AR(1) series `x_t = a x_{t−1} + noise` has integrated correlation time
    /// `(1 + a)/(1 − a)`: its mean's error is that factor's square root above `std/√n`.
    #[test]
    fn block_error_sees_the_correlation_of_an_ar1_series() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let a: f64 = 0.9;
        let mut x = 0.0;
        let series: Vec<f64> = (0..1 << 16)
            .map(|_| {
                x = a * x + rng.gen_range(-1.0..1.0);
                x
            })
            .collect();
        let s = Stat::of(series.iter().copied());
        let naive = s.s() / (s.n as f64).sqrt();
        let ratio = s.e() / naive;
        let expected = ((1.0 + a) / (1.0 - a)).sqrt(); // √19 ≈ 4.36
        assert!(
            (ratio / expected - 1.0).abs() < 0.15,
            "ratio {ratio}, expected {expected}"
        );
        let n_eff = s.effective_n();
        assert!(
            (n_eff / (s.n as f64 / 19.0) - 1.0).abs() < 0.3,
            "n_eff {n_eff}"
        );
        // Independent samples: blocking finds no correlation to add.
        let white: Vec<f64> = (0..1 << 14).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let w = Stat::of(white);
        let r = w.e() / (w.s() / (w.n as f64).sqrt());
        assert!((1.0..1.25).contains(&r), "white noise ratio {r}");
        assert_eq!(block_error(&[1.0]), None);
        assert_eq!(Stat::of([1.0, 3.0]).e(), 1.0);
    }

    #[test]
    fn line_through_exact_points() {
        let (a, b, r2) = linear_fit(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
        assert!(linear_fit(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
    }

    #[test]
    fn critical_fit_recovers_a_planted_law() {
        let (tj, alpha, amp) = (0.42, -1.8, 2.0);
        let pts: Vec<(f64, f64)> = [0.05, 0.1, 0.2, 0.3, 0.35, 0.38]
            .iter()
            .map(|&t: &f64| (t, amp * (tj - t).powf(alpha)))
            .collect();
        let fit = critical_fit(&pts).unwrap();
        assert!((fit.tau1_j - tj).abs() < 2e-3, "{fit:?}");
        assert!((fit.exponent - alpha).abs() < 0.05, "{fit:?}");
    }

    /// Noisy points from a planted law: the 95 % interval covers the planted exponent and is
    /// narrower with smaller errors.
    #[test]
    fn critical_interval_covers_a_planted_exponent() {
        use rand::{Rng, SeedableRng};
        let (tj, alpha, amp) = (0.42, -1.8, 2.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let make = |rel: f64, rng: &mut rand_chacha::ChaCha8Rng| -> Vec<FitPoint> {
            [0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.33, 0.36, 0.38]
                .iter()
                .map(|&t: &f64| {
                    let eta = amp * (tj - t).powf(alpha) * (1.0 + rel * rng.gen_range(-1.0..1.0));
                    FitPoint {
                        t,
                        t_err: 1e-4,
                        eta,
                        eta_err: rel * eta,
                    }
                })
                .collect()
        };
        let wide = critical_fit_with_errors(&make(0.05, &mut rng), 300, 1).unwrap();
        let (lo, hi) = wide.exponent_95;
        assert!(lo < alpha && alpha < hi, "{wide:?}");
        assert!(
            wide.tau1_j_95.0 < tj + 0.01 && tj - 0.01 < wide.tau1_j_95.1,
            "{wide:?}"
        );
        let narrow = critical_fit_with_errors(&make(0.005, &mut rng), 300, 1).unwrap();
        assert!(
            narrow.exponent_95.1 - narrow.exponent_95.0 < hi - lo,
            "{narrow:?} vs {wide:?}"
        );
        assert!(wide.resamples > 250);
        // Same data and seed, same interval.
        let data = make(0.05, &mut rng);
        assert_eq!(
            critical_fit_with_errors(&data, 50, 4),
            critical_fit_with_errors(&data, 50, 4)
        );
    }

    /// Points that miss the law by more than their errors: χ² per degree of freedom says so,
    /// and the interval widens (the case draw), where a draw within the stated errors alone
    /// would give the same width as for points on the law.
    #[test]
    fn scatter_beyond_the_errors_shows_in_chi2_and_widens_the_interval() {
        let (tj, alpha, amp) = (0.42, -1.8, 2.0);
        let ts = [0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.33, 0.36, 0.38];
        let make = |offset: f64, rel_err: f64| -> Vec<FitPoint> {
            ts.iter()
                .enumerate()
                .map(|(k, &t): (usize, &f64)| {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    let eta = amp * (tj - t).powf(alpha) * (sign * offset).exp();
                    FitPoint {
                        t,
                        t_err: 1e-5,
                        eta,
                        eta_err: rel_err * eta,
                    }
                })
                .collect()
        };
        let width = |c: &CriticalInterval| c.exponent_95.1 - c.exponent_95.0;
        // Scattered by one stated error: χ²/dof near 1.
        let honest = critical_fit_at_with_errors(&make(0.05, 0.05), (tj, 0.0), 400, 3).unwrap();
        assert!((0.7..2.0).contains(&honest.fit.chi2_per_dof), "{honest:?}");
        // The same scatter, errors stated ten times smaller.
        let missed = critical_fit_at_with_errors(&make(0.05, 0.005), (tj, 0.0), 400, 3).unwrap();
        assert!(missed.fit.chi2_per_dof > 50.0, "{missed:?}");
        let on_law = critical_fit_at_with_errors(&make(0.0, 0.005), (tj, 0.0), 400, 3).unwrap();
        assert!(on_law.fit.chi2_per_dof < 1e-6, "{on_law:?}");
        assert!(
            width(&missed) > 3.0 * width(&on_law),
            "{missed:?} vs {on_law:?}"
        );
        // The free fit reports it too (three fitted parameters).
        let free = critical_fit_with_errors(&make(0.05, 0.005), 0, 1).unwrap();
        assert!(free.fit.chi2_per_dof > 20.0, "{free:?}");
        let three = critical_fit_with_errors(&make(0.05, 0.05)[..3], 0, 1).unwrap();
        assert!(three.fit.chi2_per_dof.is_nan(), "{three:?}");
    }

    /// With τ1^J given, as the paper measured it: the slope below it, the point at (or past)
    /// it left out, the interval widened by τ1^J's own error, and a wrong τ1^J biases the slope.
    #[test]
    fn a_fit_at_a_given_jamming_value_recovers_the_planted_exponent() {
        let (tj, alpha, amp) = (0.42, -1.8, 2.0);
        let mut points: Vec<FitPoint> = [0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.33, 0.36, 0.38]
            .iter()
            .enumerate()
            .map(|(k, &t): (usize, &f64)| {
                let eta =
                    amp * (tj - t).powf(alpha) * (1.0 + 0.02 * if k % 2 == 0 { 1.0 } else { -1.0 });
                FitPoint {
                    t,
                    t_err: 1e-4,
                    eta,
                    eta_err: 0.02 * eta,
                }
            })
            .collect();
        // The jamming state itself: at τ1^J, where the law diverges.
        points.push(FitPoint {
            t: tj,
            t_err: 0.004,
            eta: 900.0,
            eta_err: 50.0,
        });
        let sharp = critical_fit_at_with_errors(&points, (tj, 1e-6), 300, 2).unwrap();
        assert_eq!(sharp.fit.points, 10, "the jamming point is not fitted");
        assert_eq!(sharp.fit.tau1_j, tj);
        assert!((sharp.fit.exponent - alpha).abs() < 0.05, "{sharp:?}");
        assert!(
            sharp.exponent_95.0 < alpha && alpha < sharp.exponent_95.1,
            "{sharp:?}"
        );
        let blurred = critical_fit_at_with_errors(&points, (tj, 0.004), 300, 2).unwrap();
        assert!(
            blurred.exponent_95.1 - blurred.exponent_95.0
                > sharp.exponent_95.1 - sharp.exponent_95.0,
            "{blurred:?} vs {sharp:?}"
        );
        let off = critical_fit_at_with_errors(&points, (tj + 0.05, 1e-6), 0, 2).unwrap();
        assert!((off.fit.exponent - alpha).abs() > 0.2, "{off:?}");
        assert!(critical_fit_at_with_errors(&points[..2], (tj, 0.0), 0, 2).is_none());
    }
}
