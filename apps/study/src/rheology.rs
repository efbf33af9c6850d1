//! The rheology time series of a run (ours: `rheology.csv`; LF_DEM: `data_*`) and its
//! steady-state summary: `η_r = σ̃ / ⟨γ̇/γ̇0⟩` over the rows after the transient.

use crate::stats::Stat;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Why a rheology file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RheologyError {
    /// I/O failure.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Our run's `rheology.csv` was refused by the simulator's reader.
    #[error(transparent)]
    Run(#[from] suspension::SimError),
    /// Malformed content.
    #[error("{path}, line {line}: {message}")]
    Parse {
        /// File.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What was wrong.
        message: String,
    },
}

/// Strain, shear rate and viscosity per output row.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RheologySeries {
    /// Accumulated strain.
    pub strain: Vec<f64>,
    /// Shear rate γ̇/γ̇0.
    pub shear_rate: Vec<f64>,
    /// Relative viscosity η_r of the row.
    pub viscosity: Vec<f64>,
}

/// Steady-state rheology of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RheologySummary {
    /// Strain below which rows were dropped.
    pub transient: f64,
    /// Mean shear rate ⟨γ̇/γ̇0⟩ over the kept rows (± std).
    pub shear_rate: Stat,
    /// Row-wise viscosity (± std).
    pub viscosity_rows: Stat,
    /// The time-averaged relative viscosity under stress control, when the stress is known:
    /// the simulator's [`suspension::output::stress_controlled_viscosity`] of the kept rows
    /// (`σ̃ ⟨1/γ̇⟩`; infinite when a kept row has stopped).
    pub eta_r: Option<f64>,
    /// Standard error of `eta_r` (block averaging over the correlated rows).
    #[serde(default)]
    pub eta_r_err: Option<f64>,
}

impl RheologySeries {
    /// Summary over rows with strain ≥ `transient` (all rows when none qualifies is *not* done:
    /// the summary is then empty, and says so by its counts).
    pub fn summary(&self, stress: Option<f64>, transient: f64) -> RheologySummary {
        let keep: Vec<usize> = (0..self.strain.len())
            .filter(|&k| self.strain[k] >= transient)
            .collect();
        let shear_rate = Stat::of(keep.iter().map(|&k| self.shear_rate[k]));
        let viscosity_rows = Stat::of(keep.iter().map(|&k| self.viscosity[k]));
        let rates = || keep.iter().map(|&k| self.shear_rate[k]);
        let (eta_r, eta_r_err) = match stress {
            Some(s) if !keep.is_empty() => {
                let eta = suspension::output::stress_controlled_viscosity(s, rates());
                // The error of the mean slowness 1/γ̇, by blocks of correlated rows.
                let err = if eta.is_finite() {
                    Stat::of(rates().map(|r| 1.0 / r)).sem.map(|e| s * e)
                } else {
                    None
                };
                (Some(eta), err)
            }
            _ => (None, None),
        };
        RheologySummary {
            transient,
            shear_rate,
            viscosity_rows,
            eta_r,
            eta_r_err,
        }
    }
}

fn read(path: &Path) -> Result<String, RheologyError> {
    std::fs::read_to_string(path).map_err(|source| RheologyError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Read our `rheology.csv` through the simulator's reader (columns by name).
pub fn read_rheology_csv(path: &Path) -> Result<RheologySeries, RheologyError> {
    let rows = suspension::output::read_rheology(path).map_err(|e| match e {
        suspension::SimError::Io { source, .. } => RheologyError::Io {
            path: path.to_path_buf(),
            source,
        },
        other => RheologyError::Run(other),
    })?;
    Ok(RheologySeries {
        strain: rows.iter().map(|r| r.strain).collect(),
        shear_rate: rows.iter().map(|r| r.shear_rate).collect(),
        viscosity: rows.iter().map(|r| r.viscosity).collect(),
    })
}

/// Read an LF_DEM `data_*` file: columns found by their `#k: name` header lines
/// (`cumulated shear strain`, `shear rate`, `viscosity`).
pub fn read_lfdem_data(path: &Path) -> Result<RheologySeries, RheologyError> {
    let text = read(path)?;
    let perr = |line: usize, message: String| RheologyError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut names: Vec<(usize, String)> = Vec::new();
    let mut out = RheologySeries::default();
    let mut cols: Option<(usize, usize, usize)> = None;
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(rest) = t.strip_prefix('#') {
            if let Some((num, name)) = rest.split_once(':') {
                let num = num.split('-').next().unwrap_or("").trim();
                if let Ok(n) = num.parse::<usize>() {
                    if n == 0 {
                        return Err(perr(
                            k + 1,
                            format!("`{t}`: LF_DEM numbers its columns from 1, not 0"),
                        ));
                    }
                    names.push((n, name.trim().to_string()));
                }
            }
            continue;
        }
        let (cs, cr, cv) = match cols {
            Some(c) => c,
            None => {
                let find = |name: &str| {
                    names
                        .iter()
                        .find(|(_, n)| n == name)
                        .map(|(c, _)| c - 1)
                        .ok_or_else(|| perr(k + 1, format!("no `#k: {name}` header line")))
                };
                let c = (
                    find("cumulated shear strain")?,
                    find("shear rate")?,
                    find("viscosity")?,
                );
                cols = Some(c);
                c
            }
        };
        let f: Vec<&str> = t.split_whitespace().collect();
        let get = |c: usize| -> Result<f64, RheologyError> {
            f.get(c)
                .ok_or_else(|| perr(k + 1, format!("missing column {}", c + 1)))?
                .parse::<f64>()
                .map_err(|e| perr(k + 1, format!("column {}: {e}", c + 1)))
        };
        out.strain.push(get(cs)?);
        out.shear_rate.push(get(cr)?);
        out.viscosity.push(get(cv)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `rheology.csv` as the simulator writes it, at σ̃ = 10, from (strain, shear rate).
    fn write_rows(path: &Path, rows: &[(f64, f64)]) {
        let mut text = suspension::output::RheologyRow::header();
        for &(strain, shear_rate) in rows {
            let row = suspension::output::RheologyRow {
                strain,
                shear_rate,
                stress: 10.0,
                viscosity: 10.0 / shear_rate,
                n1: 0.0,
                n2: 0.0,
                pressure: 0.0,
                contacts: 0,
                frictional_contacts: 0,
                max_overlap: 0.0,
                dt: 0.0,
                mean_overlap: 0.0,
                time: 0.0,
            };
            text.push_str(&row.to_line());
        }
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn reads_our_csv_and_summarises_after_the_transient() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("rheology.csv");
        write_rows(&p, &[(0.5, 1.0), (1.0, 0.5), (1.5, 0.25)]);
        let s = read_rheology_csv(&p).unwrap();
        assert_eq!(s.strain, vec![0.5, 1.0, 1.5]);
        let sum = s.summary(Some(10.0), 1.0);
        assert_eq!(sum.shear_rate.n, 2);
        // Two strain steps of 0.5 at γ̇ = 0.5 and 0.25 take 1 and 2 time units: the time
        // average is σ̃ Δt/Δγ = 10 · 3/1 = 30 (σ̃/⟨γ̇⟩ would say 26.7).
        assert!((sum.eta_r.unwrap() - 30.0).abs() < 1e-12, "{sum:?}");
        assert_eq!(sum.eta_r_err, Some(10.0));
        // A stopped row (shear-jammed) makes η_r infinite, not a mean of the others.
        write_rows(&p, &[(1.0, 0.5), (1.5, 0.0)]);
        let s = read_rheology_csv(&p).unwrap();
        assert_eq!(s.summary(Some(10.0), 1.0).eta_r, Some(f64::INFINITY));
    }

    #[test]
    fn the_study_and_the_simulator_summarise_a_run_to_the_same_viscosity() {
        let dir = tempfile::tempdir().unwrap();
        let run = suspension::folder::RunFolder::new(dir.path().join("run"));
        let config = suspension::Config {
            dim: 2,
            particles: 30,
            phi: 0.76,
            stress: Some(5.0),
            strain: 0.06,
            frame_every: 0.005,
            transient: 0.02,
            fidelity: suspension::Fidelity::Drag,
            ..suspension::Config::default()
        };
        let summary = run
            .run_or_resume(&config, &suspension::RunOptions::default())
            .unwrap();
        let ours = read_rheology_csv(&run.rheology_csv())
            .unwrap()
            .summary(Some(5.0), 0.02);
        assert_eq!(ours.shear_rate.n, summary.averaged_frames);
        let eta = ours.eta_r.unwrap();
        assert!(eta.is_finite() && eta > 1.0, "{ours:?}");
        assert!(
            (eta - summary.viscosity).abs() <= 1e-12 * eta,
            "{eta} {summary:?}"
        );
    }

    /// Found by fuzzing (apps/fuzz): a column numbered 0 underflowed the column index.
    #[test]
    fn a_column_numbered_0_is_an_error_naming_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("data_x.dat");
        std::fs::write(&p, "#2:cumulated shear strain\n#0:shear rate\n0\n").unwrap();
        let e = read_lfdem_data(&p).unwrap_err().to_string();
        assert!(
            e.contains("data_x.dat") && e.contains("line 2") && e.contains("from 1, not 0"),
            "{e}"
        );
    }

    #[test]
    fn reads_lfdem_data_columns_by_name() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../suspension/tests/data/2d-N100-phi0.78-sigma10")
            .join("data_D2N100VF0.78Bidi1.4_0.5Square_1__clm_mu1_stress10cl_shear.dat");
        let s = read_lfdem_data(&p).unwrap();
        assert!(!s.strain.is_empty());
        assert_eq!(s.strain[1], 0.01);
        assert_eq!(s.shear_rate[0], 0.222983);
        assert_eq!(s.viscosity[0], 44.8465);
    }
}
