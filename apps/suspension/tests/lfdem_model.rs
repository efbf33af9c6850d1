//! The model against the reference simulator itself: LF_DEM's frames (tests/data) list every
//! particle's velocity and every pair's lubrication and contact forces, so our force laws,
//! fed LF_DEM's velocities, must give LF_DEM's forces; our whole velocity solve, fed one of
//! its configurations, must give its shear rate, velocities and normal stress differences;
//! and a run started from its first frame must follow its shear rate.
//!
//! LF_DEM's 2D runs live in its x–z plane (gradient along z). Every vector is mapped to our
//! axes by the proper rotation `(x, y, z) → (x, z, −y)`; the solid-body rotation of the flow
//! then becomes our `Ω∞ = −γ̇/2 ẑ`.

mod common;

use std::f64::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use suspension::contact::{ContactLaw, ContactMemory};
use suspension::sim::{tensor_pairs, GapPair, LubricationSetup};
use suspension::space::Gen;
use suspension::{Config, Dim2, Dim3, Simulation, Space};

const D2: &str = "2d-N500-phi0.78-sigma50-2frames";
const D3: &str = "3d-N500-phi0.56-sigma10-2frames";

/// One LF_DEM frame as the files give it: header values and the numeric rows.
struct RawFrame {
    strain: f64,
    rate: f64,
    rows: Vec<Vec<f64>>,
}

/// A naive reader sharing no code with the crate's LF_DEM reader.
fn raw_frames(path: &Path) -> Vec<RawFrame> {
    let text = fs::read_to_string(path).unwrap();
    let mut out: Vec<RawFrame> = Vec::new();
    for line in text.lines() {
        let header = |key: &str| -> Option<f64> {
            line.strip_prefix(key).map(|v| v.trim().parse().unwrap())
        };
        if let Some(s) = header("# cumulated strain :") {
            out.push(RawFrame {
                strain: s,
                rate: f64::NAN,
                rows: Vec::new(),
            });
        } else if let Some(r) = header("# shear rate :") {
            out.last_mut().unwrap().rate = r;
        } else if !line.starts_with('#') && !line.trim().is_empty() {
            let row = line
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            out.last_mut().unwrap().rows.push(row);
        }
    }
    out
}

/// A sample: box side, imposed stress, k_n per stress, and its particle and pair frames.
struct Sample {
    dim: usize,
    side: f64,
    stress: f64,
    kn: f64,
    par: Vec<RawFrame>,
    int: Vec<RawFrame>,
}

/// The file of a sample whose name starts with `prefix` (`par_`, `int_`, `data_`).
fn sample_file(name: &str, prefix: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(prefix))
        .unwrap()
}

fn sample(name: &str) -> Sample {
    // From the runs' clm_mu1.txt: kn = 1000s (2D) and 100s (3D), i.e. k_n = c σ̃/(6π) in F0/a.
    let (dim, side, stress, kn_per_stress) = if name.starts_with("2d") {
        (2, 51.6458, 50.0, 1000.0)
    } else {
        (3, 17.6389, 10.0, 100.0)
    };
    Sample {
        dim,
        side,
        stress,
        kn: kn_per_stress * stress / (6.0 * PI),
        par: raw_frames(&sample_file(name, "par_")),
        int: raw_frames(&sample_file(name, "int_")),
    }
}

/// LF_DEM's axes to ours.
fn ours(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[2], -v[1])
}

/// LF_DEM's contact relaxation time `1e-1kn` (0.1 in the time unit 6πη0a/k_n) in our units.
fn sample_relaxation_time(kn: f64) -> f64 {
    0.1 / kn
}

/// The configuration a sample ran with (the parts the force laws and the solve read).
fn sample_config(s: &Sample, n: usize, relaxation_time: f64) -> Config {
    let kn = s.kn;
    Config {
        dim: s.dim,
        particles: n,
        phi: if s.dim == 2 { 0.78 } else { 0.56 },
        stress: Some(s.stress),
        kn: Some(kn),
        relaxation_time,
        ..Config::default()
    }
}

/// A particle row's disturbance velocity `(U − U∞, Ω − Ω∞)` in our axes at shear rate `rate`
/// (u∞ = γ̇ y x̂, Ω∞ = −γ̇/2 ẑ).
fn disturbance(row: &[f64], rate: f64) -> Gen<Dim3> {
    let x = ours(&row[2..5]);
    Gen {
        v: ours(&row[5..8]) - Vector3::new(rate * x.y, 0.0, 0.0),
        w: ours(&row[8..11]) + Vector3::new(0.0, 0.0, rate / 2.0),
    }
}

/// Our pair forces fed LF_DEM's velocities beside the forces LF_DEM wrote, as
/// `(ours, LF_DEM's)` force vectors in three groups: lubricating pairs (whole force),
/// contacts (normal force, spring + dashpot) and frictionless contacts (tangential force,
/// the dashpot alone: frictional ones add a spring whose stretch the files do not give).
type Groups = [Vec<(Vector3<f64>, Vector3<f64>)>; 3];

fn pair_forces(s: &Sample, relaxation_time: f64) -> Groups {
    let mut groups: Groups = Default::default();
    for (fp, fi) in s.par.iter().zip(&s.int) {
        let n_particles = fp.rows.len();
        let config = sample_config(s, n_particles, relaxation_time);
        let law = ContactLaw::from_config(&config.resolved());
        let setup = LubricationSetup::from_config(&config.resolved()).unwrap();
        let rate = fp.rate;
        let mut contacts = Vec::new();
        let mut gaps = Vec::new();
        let mut written = Vec::new();
        for r in &fi.rows {
            let (i, j, state) = (r[0] as usize, r[1] as usize, r[2] as i32);
            let (ai, aj) = (fp.rows[i][1], fp.rows[j][1]);
            let n = ours(&r[3..6]);
            let xi = r[6];
            if state == 0 {
                gaps.push(GapPair::<Dim3> {
                    i,
                    j,
                    shift: [0; 3],
                    n,
                    xi,
                    ai,
                    aj,
                });
            } else {
                let dist = (2.0 + xi) * 0.5 * (ai + aj);
                contacts.push(law.evaluate::<Dim3>(i, j, [0; 3], n * dist, dist, ai, aj, None));
            }
            written.push((state, r.clone()));
        }
        let pairs = tensor_pairs(&setup, &mut contacts, &gaps, &law, 0.0);
        // tensor_pairs lists the contacts first, then the gaps.
        let (contact_rows, gap_rows): (Vec<_>, Vec<_>) =
            written.into_iter().partition(|(state, _)| *state != 0);
        let rows = contact_rows.iter().chain(&gap_rows);
        for ((k, (state, r)), p) in rows.enumerate().zip(&pairs) {
            let f = p.forces(
                &disturbance(&fp.rows[p.i], rate),
                &disturbance(&fp.rows[p.j], rate),
                rate,
            )[0];
            let n = ours(&r[3..6]);
            // LF_DEM writes the normal parts as magnitudes, positive when repulsive.
            let f_normal = -n.dot(&f);
            let f_tangential = f - n * n.dot(&f);
            if *state == 0 {
                let want = ours(&r[8..11]) - n * r[7];
                groups[0].push((f, want));
            } else {
                let normal = contacts[k].fn_spring + f_normal;
                groups[1].push((
                    Vector3::new(normal, 0.0, 0.0),
                    Vector3::new(r[11], 0.0, 0.0),
                ));
                if *state == 1 {
                    groups[2].push((f_tangential, ours(&r[12..15])));
                }
            }
        }
    }
    groups
}

/// `(rms difference / rms force, largest difference / rms force)` of a group.
fn errors(group: &[(Vector3<f64>, Vector3<f64>)]) -> (f64, f64) {
    let n = group.len() as f64;
    let rms = (group.iter().map(|(_, w)| w.norm_squared()).sum::<f64>() / n).sqrt();
    let diff = |(g, w): &(Vector3<f64>, Vector3<f64>)| (g - w).norm();
    let rms_diff = (group.iter().map(|p| diff(p).powi(2)).sum::<f64>() / n).sqrt();
    let worst = group.iter().map(diff).fold(0.0, f64::max);
    (rms_diff / rms, worst / rms)
}

#[test]
fn lubrication_and_contact_forces_reproduce_lfdem_from_its_velocities() {
    for name in [D2, D3] {
        let s = sample(name);
        let groups = pair_forces(&s, sample_relaxation_time(s.kn));
        for (what, group) in ["lubrication", "contact normal", "frictionless tangential"]
            .iter()
            .zip(&groups)
        {
            assert!(!group.is_empty(), "{name}: no {what} pair");
            let (rms, worst) = errors(group);
            println!(
                "{name}: {what} forces of {} pairs: rms {rms:.1e}, worst {worst:.1e}",
                group.len()
            );
            // 6 significant digits in the files: the velocities' rounding shows at ~1e-4.
            assert!(
                rms < 1e-3 && worst < 1e-2,
                "{name}: {what} forces differ ({rms:.1e}, {worst:.1e})"
            );
        }
    }
}

#[test]
fn the_check_tells_the_sample_relaxation_time_from_the_default_one() {
    // the model's t_r = 10⁻³ makes the normal dashpot 26× stiffer at σ̃ = 50 than the
    // sample's 0.1/k_n: the contacts' normal forces must then disagree, or the check above
    // could not see the dashpot at all.
    let s = sample(D2);
    let (rms, _) = errors(&pair_forces(&s, 1e-3)[1]);
    assert!(rms > 1e-2, "contact normal forces within {rms:.1e}");
}

/// A frictional contact of a frame with its springs: the normal one from the written gap,
/// the tangential one as the written tangential force minus its dashpot part (from the
/// written velocities, as checked on the frictionless contacts).
struct FrictionalSpring {
    i: usize,
    j: usize,
    sliding: bool,
    abar: f64,
    normal: f64,
    tangential: Vector3<f64>,
}

fn frictional_springs(s: &Sample, frame: usize) -> Vec<FrictionalSpring> {
    let fp = &s.par[frame];
    let config = sample_config(s, fp.rows.len(), sample_relaxation_time(s.kn)).resolved();
    let law = ContactLaw::from_config(&config);
    let setup = LubricationSetup::from_config(&config).unwrap();
    s.int[frame]
        .rows
        .iter()
        .filter(|r| r[2] >= 2.0)
        .map(|r| {
            let (i, j) = (r[0] as usize, r[1] as usize);
            let (ai, aj) = (fp.rows[i][1], fp.rows[j][1]);
            let n = ours(&r[3..6]);
            let dist = (2.0 + r[6]) * 0.5 * (ai + aj);
            let mut c = [law.evaluate::<Dim3>(i, j, [0; 3], n * dist, dist, ai, aj, None)];
            let p = tensor_pairs(&setup, &mut c, &[], &law, 0.0)[0];
            let dash = p.forces(
                &disturbance(&fp.rows[i], fp.rate),
                &disturbance(&fp.rows[j], fp.rate),
                fp.rate,
            )[0];
            FrictionalSpring {
                i,
                j,
                sliding: r[2] == 3.0,
                abar: c[0].abar,
                normal: c[0].fn_spring,
                tangential: ours(&r[12..15]) - (dash - n * n.dot(&dash)),
            }
        })
        .collect()
}

#[test]
fn sliding_contacts_sit_on_the_default_coulomb_cone_and_sticking_ones_inside_it() {
    // |f_t| = μ (f_n − F0) with μ = 1 on the sliding contacts (the default bound; the
    // alternative μ f_n would put them 1/f_n further out), and below it on the others.
    let mut sliding = 0;
    for (name, frame) in [(D2, 1), (D3, 1)] {
        let s = sample(name);
        for f in frictional_springs(&s, frame) {
            let cone = f.normal - 1.0;
            let t = f.tangential.norm();
            if f.sliding {
                sliding += 1;
                assert!(
                    (t / cone - 1.0).abs() < 1e-3,
                    "{name}: |f_t| {t} on the cone {cone}"
                );
            } else {
                assert!(
                    t < cone * (1.0 + 1e-3),
                    "{name}: sticking |f_t| {t} over {cone}"
                );
            }
        }
    }
    assert!(sliding > 0);
}

/// Builds our simulation on one LF_DEM frame: positions, radii, the Lees–Edwards offset, and
/// the tangential springs recovered from the frictional contacts' written tangential forces
/// (minus their dashpot part, from the written velocities).
fn simulation_on<S: Space>(s: &Sample, frame: usize) -> Simulation<S> {
    let fp = &s.par[frame];
    let n = fp.rows.len();
    let config = sample_config(s, n, sample_relaxation_time(s.kn));
    let law = ContactLaw::from_config(&config.resolved());
    let half = s.side / 2.0;
    let wrap = |x: f64| (x + half).rem_euclid(s.side);
    let positions: Vec<S::Vector> = fp
        .rows
        .iter()
        .map(|r| {
            let x = ours(&r[2..5]);
            S::from3([
                wrap(x.x),
                wrap(x.y),
                if s.dim == 3 { wrap(x.z) } else { 0.0 },
            ])
        })
        .collect();
    let radii: Vec<f64> = fp.rows.iter().map(|r| r[1]).collect();
    let mut memory: Vec<ContactMemory<S>> = frictional_springs(s, frame)
        .into_iter()
        .map(|f| {
            let stretch = f.tangential / (law.kt * f.abar);
            // Our memory is keyed i < j; the stretch is j's surface relative to i's.
            let (i, j, stretch) = if f.i < f.j {
                (f.i, f.j, stretch)
            } else {
                (f.j, f.i, -stretch)
            };
            ContactMemory {
                i: i as u32,
                j: j as u32,
                stretch: S::from3(stretch.into()),
            }
        })
        .collect();
    memory.sort_by_key(|m| (m.i, m.j));
    let box0 = S::cube(s.side).unwrap();
    Simulation::from_parts(
        &config, radii, positions, None, box0, fp.strain, 0.0, 0, memory,
    )
    .unwrap()
}

/// Our solve on LF_DEM's configuration: `(our γ̇, its γ̇, rms velocity difference / rms
/// velocity, contacts ours vs its)`.
fn solve_on<S: Space>(s: &Sample, frame: usize) -> (f64, f64, f64, [usize; 2]) {
    let mut sim = simulation_on::<S>(s, frame);
    sim.compute().unwrap();
    let fp = &s.par[frame];
    let rate = sim.state().rate;
    let (mut diff, mut norm) = (0.0, 0.0);
    for (row, q) in fp.rows.iter().zip(&sim.state().velocity) {
        let u_lf = disturbance(row, fp.rate).v;
        let u = Vector3::from(S::to3(q.v));
        diff += (u - u_lf).norm_squared();
        norm += u_lf.norm_squared();
    }
    let lf_contacts = s.int[frame].rows.iter().filter(|r| r[2] >= 1.0).count();
    (
        rate,
        fp.rate,
        (diff / norm).sqrt(),
        [sim.state().contacts.len(), lf_contacts],
    )
}

#[test]
fn our_solve_on_lfdem_configurations_gives_its_shear_rate_and_velocities() {
    // Frame 0 has no contact: the hydrodynamics alone, which the files' 6 digits pin down.
    // Frame 1 has 317 (2D) and 106 (3D) contacts, whose overlaps are ~10⁻³ a while the
    // positions are written to ~10⁻⁴ a: the springs are known to a few per cent only (one 3D
    // pair even flips between contact and gap), so γ̇ agrees to ~1 % and the velocities of
    // the particles in contact to ~5 %.
    for (name, frame, rate_tol, velocity_tol) in [
        (D2, 0, 1e-3, 2e-3),
        (D2, 1, 2e-2, 0.1),
        (D3, 0, 1e-3, 2e-3),
        (D3, 1, 2e-2, 0.1),
    ] {
        let s = sample(name);
        let (ours, theirs, dv, contacts) = if s.dim == 2 {
            solve_on::<Dim2>(&s, frame)
        } else {
            solve_on::<Dim3>(&s, frame)
        };
        println!(
            "{name} frame {frame}: shear rate ours {ours:.6} LF_DEM {theirs:.6} ({:+.2e}); \
             velocities differ by {dv:.2e} (rms, relative); contacts ours/LF_DEM {contacts:?}",
            ours / theirs - 1.0
        );
        let missed = contacts[0].abs_diff(contacts[1]);
        assert!(missed <= 1, "{name} frame {frame}: contacts {contacts:?}");
        assert!(
            (ours / theirs - 1.0).abs() < rate_tol,
            "{name} frame {frame}: γ̇"
        );
        assert!(dv < velocity_tol, "{name} frame {frame}: velocities");
    }
}

/// The numeric `data_` rows of a sample (columns: 2 strain, 3 shear rate, 10 and 11 N1 and N2
/// over the shear rate, 12 particle pressure).
fn data_rows(name: &str) -> Vec<Vec<f64>> {
    fs::read_to_string(sample_file(name, "data_"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect()
}

/// `(strain, shear rate)` of every `data_` row.
fn shear_rate_history(name: &str) -> Vec<(f64, f64)> {
    data_rows(name).iter().map(|v| (v[1], v[2])).collect()
}

#[test]
fn normal_stress_differences_match_lfdem_and_the_pressure_differs_by_its_trace() {
    // N1 = σ_xx − σ_yy and N2 = σ_yy − σ_zz (our axes; LF_DEM's gradient is its z) on
    // LF_DEM's configurations, against its data_ rows (N1/γ̇ and N2/γ̇ times its γ̇). Frame 0 is the
    // hydrodynamics alone; frame 1's contacts are known to a few per cent (see above).
    for (name, frame, tol) in [(D2, 0, 1e-3), (D2, 1, 1e-2), (D3, 0, 1e-3), (D3, 1, 1e-2)] {
        let s = sample(name);
        let stress = if s.dim == 2 {
            let mut sim = simulation_on::<Dim2>(&s, frame);
            sim.compute().unwrap();
            sim.state().stress
        } else {
            let mut sim = simulation_on::<Dim3>(&s, frame);
            sim.compute().unwrap();
            sim.state().stress
        };
        let row = data_rows(name)
            .into_iter()
            .find(|r| (r[1] - s.par[frame].strain).abs() < 1e-9)
            .unwrap();
        // Compared as stresses (their rate differs from ours by up to 1 % on frame 1).
        let n1 = stress[(0, 0)] - stress[(1, 1)];
        let n2 = stress[(1, 1)] - stress[(2, 2)];
        let (lf_n1, lf_n2) = (row[9] * row[2], row[10] * row[2]);
        println!("{name} frame {frame}: N1 {n1:.4} (LF_DEM {lf_n1:.4}), N2 {n2:.4} ({lf_n2:.4})");
        assert!(
            (n1 - lf_n1).abs() < tol * s.stress,
            "{name} frame {frame}: N1"
        );
        assert!(
            (n2 - lf_n2).abs() < tol * s.stress,
            "{name} frame {frame}: N2"
        );
        // Our lubrication stresslets are traceless; LF_DEM's keep an isotropic part and its
        // pressure divides the trace by 3 in 2D too: on the contact-free frame our pressure
        // is 0 and LF_DEM's is not (a convention, documented in docs/conventions.md).
        if frame == 0 {
            assert!(stress.trace().abs() < 1e-9 * s.stress);
            assert!(
                row[11].abs() > 0.1,
                "LF_DEM's hydrodynamic pressure {}",
                row[11]
            );
        }
    }
}

#[test]
fn sheared_from_lfdems_first_frame_our_run_follows_its_shear_rate() {
    // 2D, σ̃ = 50: from the contact-free start γ̇ falls fourfold by strain 0.1 as the
    // frictional network forms; the two runs (our implicit springs, LF_DEM's explicit Euler)
    // stay within 0.7 % (measured) until the trajectories part, after strain 0.2.
    let s = sample(D2);
    let mut sim = simulation_on::<Dim2>(&s, 0);
    let history = shear_rate_history(D2);
    let mut worst = 0.0f64;
    for &(strain, theirs) in history.iter().filter(|(g, _)| *g > 0.0) {
        common::shear_to(&mut sim, strain);
        sim.compute().unwrap();
        let ours = sim.state().rate;
        println!("strain {strain:.2}: γ̇ ours {ours:.4}, LF_DEM {theirs:.4}");
        worst = worst.max((ours / theirs - 1.0).abs());
    }
    assert!(history.last().unwrap().0 >= 0.1 - 1e-9);
    assert!(worst < 0.02, "shear rates part by {worst:.3}");
}
