//! LF_DEM reader and writer on real LF_DEM output copied into `tests/data/`.

use std::fs;
use std::path::{Path, PathBuf};

use graph_persistence::PeriodicBox;
use suspension::frame::{Frame, Interaction, InteractionKind};
use suspension::lfdem::{
    find_runs, frames, is_lfdem_dir, read_folder, read_run, write_frames, LfdemError, LfdemRun,
};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

const SMALL: &str = "2d-N100-phi0.78-sigma10";
const D2: &str = "2d-N500-phi0.78-sigma50-2frames";
const D3: &str = "3d-N500-phi0.56-sigma10-2frames";

/// A deliberately naive reader of an LF_DEM file: per frame, the numeric rows. It shares no
/// code with the library, so it is an oracle for what the file says.
fn raw_frames(path: &Path) -> Vec<Vec<Vec<f64>>> {
    let text = fs::read_to_string(path).unwrap();
    let mut out: Vec<Vec<Vec<f64>>> = Vec::new();
    for line in text.lines() {
        if line.starts_with("# cumulated strain") {
            out.push(Vec::new());
        } else if !line.starts_with('#') && !line.trim().is_empty() {
            let row = line
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            out.last_mut().unwrap().push(row);
        }
    }
    out
}

fn only_run(dir: &Path) -> LfdemRun {
    let mut runs = find_runs(dir).unwrap();
    assert_eq!(runs.len(), 1);
    runs.remove(0)
}

fn separation(f: &Frame, it: &Interaction) -> [f64; 3] {
    let b = if f.dim == 2 {
        PeriodicBox::new_2d(f.box_lengths[0], f.box_lengths[1]).unwrap()
    } else {
        PeriodicBox::new_3d(f.box_lengths[0], f.box_lengths[1], f.box_lengths[2]).unwrap()
    };
    let b = b.with_shear_offset(f.shear_offset).unwrap();
    let t = b.translation(it.shift);
    let (xi, xj) = (f.positions[it.i], f.positions[it.j]);
    [
        xj[0] + t[0] - xi[0],
        xj[1] + t[1] - xi[1],
        xj[2] + t[2] - xi[2],
    ]
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn small_sample_header_particles_and_first_interaction() {
    let dir = data(SMALL);
    assert!(is_lfdem_dir(&dir));
    let frames = read_folder(&dir).unwrap();
    assert_eq!(frames.len(), 1);
    let f = &frames[0];
    assert_eq!(f.dim, 2);
    assert_eq!(f.radii.len(), 100);
    assert_eq!(f.box_lengths, [23.1135, 23.1135, 0.0]);
    assert_eq!((f.strain, f.shear_offset), (0.0, 0.0));
    assert_eq!(f.shear_rate, 0.222983);
    assert_eq!(f.stress, 10.0);
    // Particle 0: "0 1 -2.18972 0 1.79893 ...": LF_DEM (x, z) + L/2 → our (x, y).
    assert_eq!(f.radii[0], 1.0);
    let l = 23.1135;
    assert_eq!(f.positions[0], [-2.18972 + l / 2.0, 1.79893 + l / 2.0, 0.0]);
    assert_eq!(f.radii.iter().filter(|&&a| a == 1.4).count(), 34);
    for p in &f.positions {
        assert!((0.0..l).contains(&p[0]) && (0.0..l).contains(&p[1]) && p[2] == 0.0);
    }
    // First interaction: "0 65 0 0.934154 0 -0.356871 0.0202983 ...": a lubrication pair.
    assert_eq!(f.interactions.len(), 249);
    let it = &f.interactions[0];
    assert_eq!(
        (it.i, it.j, it.kind, it.sliding),
        (0, 65, InteractionKind::Lubrication, false)
    );
    assert_eq!((it.fn_total, it.fn_spring, it.ft), (0.0, 0.0, 0.0));
    let r = separation(f, it);
    let d = norm(r);
    assert!((d - 2.0 - 0.0202983).abs() < 2e-4, "distance {d}");
    assert!((r[0] / d - 0.934154).abs() < 1e-4 && (r[1] / d + 0.356871).abs() < 1e-4);
    assert!(f
        .interactions
        .iter()
        .all(|it| it.kind == InteractionKind::Lubrication));
}

#[test]
fn counts_of_the_larger_samples() {
    let f2 = read_folder(&data(D2)).unwrap();
    assert_eq!(f2.len(), 2);
    assert!(f2.iter().all(|f| f.dim == 2 && f.radii.len() == 500));
    assert_eq!(f2[0].box_lengths, [51.6458, 51.6458, 0.0]);
    assert_eq!(
        f2.iter().map(|f| f.interactions.len()).collect::<Vec<_>>(),
        vec![1260, 1236]
    );
    assert_eq!((f2[1].strain, f2[1].shear_offset), (0.1, 5.16458));
    assert_eq!((f2[1].shear_rate, f2[1].stress), (0.313833, 50.0));

    let f3 = read_folder(&data(D3)).unwrap();
    assert_eq!(f3.len(), 2);
    assert!(f3.iter().all(|f| f.dim == 3 && f.radii.len() == 500));
    assert_eq!(f3[0].box_lengths, [17.6389; 3]);
    assert_eq!(f3[0].radii.iter().filter(|&&a| a == 1.0).count(), 366);
    assert_eq!(
        f3.iter().map(|f| f.interactions.len()).collect::<Vec<_>>(),
        vec![2318, 2318]
    );
    // Particle 0 of the 3D sample: "0 1 -2.05405 2.88411 0.102842": our
    // (x, y, z) = (x, z, −y)_LF + L/2.
    let h = 17.6389 / 2.0;
    assert_eq!(
        f3[0].positions[0],
        [-2.05405 + h, 0.102842 + h, -2.88411 + h]
    );
    // The streaming reader gives the same frames.
    let streamed: Vec<Frame> = frames(&only_run(&data(D3)))
        .unwrap()
        .map(|f| f.unwrap())
        .collect();
    assert_eq!(streamed, f3);
}

/// For every pair of every sample frame, the minimum image found from the positions, the box
/// and `# shear disp` must reproduce the file's gap and normal vector. This pins down the
/// shear-displacement sign, the axis map and the origin shift at once.
#[test]
fn minimum_image_reproduces_every_gap_and_normal() {
    let mut crossing_gradient = 0;
    for name in [SMALL, D2, D3] {
        let run = only_run(&data(name));
        let frames = read_run(&run).unwrap();
        let raw = raw_frames(&run.int);
        assert_eq!(raw.len(), frames.len());
        for (f, rows) in frames.iter().zip(&raw) {
            assert_eq!(f.interactions.len(), rows.len());
            for (it, row) in f.interactions.iter().zip(rows) {
                let (ai, aj) = (f.radii[it.i], f.radii[it.j]);
                let r = separation(f, it);
                let d = norm(r);
                let expected = row[6] * (ai + aj) / 2.0;
                assert!(
                    (d - (ai + aj) - expected).abs() < 5e-4,
                    "{name} strain {}: pair ({}, {}) shift {:?}: |r| - (ai + aj) = {} but the \
                     gap column says {expected}",
                    f.strain,
                    it.i,
                    it.j,
                    it.shift,
                    d - (ai + aj)
                );
                // Normal, mapped back to LF_DEM axes.
                let n = [r[0] / d, r[1] / d, r[2] / d];
                let n_lf = if f.dim == 2 {
                    [n[0], 0.0, n[1]]
                } else {
                    [n[0], -n[2], n[1]]
                };
                for k in 0..3 {
                    assert!(
                        (n_lf[k] - row[3 + k]).abs() < 2e-3,
                        "{name}: normal {n_lf:?} vs {row:?}"
                    );
                }
                if it.shift[1] != 0 && f.shear_offset != 0.0 {
                    crossing_gradient += 1;
                }
            }
        }
    }
    // The Lees–Edwards offset was actually exercised.
    assert!(crossing_gradient > 10, "{crossing_gradient}");
}

#[test]
fn every_contact_state_maps_and_forces_are_read() {
    let mut seen = [0usize; 4];
    for name in [SMALL, D2, D3] {
        let run = only_run(&data(name));
        let frames = read_run(&run).unwrap();
        for (f, rows) in frames.iter().zip(raw_frames(&run.int)) {
            for (it, row) in f.interactions.iter().zip(&rows) {
                let state = row[2] as usize;
                seen[state] += 1;
                let expected = match state {
                    0 => (InteractionKind::Lubrication, false),
                    1 => (InteractionKind::Frictionless, false),
                    2 => (InteractionKind::Frictional, false),
                    3 => (InteractionKind::Frictional, true),
                    _ => unreachable!(),
                };
                assert_eq!((it.kind, it.sliding), expected);
                assert_eq!((it.i, it.j), (row[0] as usize, row[1] as usize));
                assert_eq!(it.fn_total, row[11]);
                assert_eq!(it.fn_spring, row[11]);
                let ft = (row[12] * row[12] + row[13] * row[13] + row[14] * row[14]).sqrt();
                assert_eq!(it.ft, ft);
                if state == 0 {
                    assert_eq!((it.fn_total, it.ft), (0.0, 0.0));
                } else {
                    // In contact: overlapping, and the contact normal force is compressive
                    // (positive) in LF_DEM's convention, as in ours.
                    assert!(row[6] < 0.0 && it.fn_total > 0.0, "{row:?}");
                }
            }
        }
    }
    assert!(seen.iter().all(|&c| c > 0), "states seen: {seen:?}");
}

fn assert_same_network(a: &[Frame], b: &[Frame]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(
            (x.dim, x.box_lengths, x.radii.len()),
            (y.dim, y.box_lengths, y.radii.len())
        );
        assert_eq!(
            (x.strain, x.shear_rate, x.stress),
            (y.strain, y.shear_rate, y.stress)
        );
        assert_eq!(x.shear_offset, y.shear_offset);
        assert_eq!(x.radii, y.radii);
        for (p, q) in x.positions.iter().zip(&y.positions) {
            for k in 0..3 {
                assert!(
                    (p[k] - q[k]).abs() < 1e-12 * x.box_lengths[0],
                    "{p:?} vs {q:?}"
                );
            }
        }
        assert_eq!(x.interactions.len(), y.interactions.len());
        for (s, t) in x.interactions.iter().zip(&y.interactions) {
            assert_eq!(
                (s.i, s.j, s.kind, s.sliding, s.shift),
                (t.i, t.j, t.kind, t.sliding, t.shift)
            );
            assert_eq!(s.fn_total, t.fn_total);
            assert!(
                (s.ft - t.ft).abs() <= 1e-14 * s.ft.max(1.0),
                "{} vs {}",
                s.ft,
                t.ft
            );
        }
    }
}

#[test]
fn lfdem_round_trip_preserves_network_and_shifts() {
    let tmp = tempfile::tempdir().unwrap();
    for name in [D2, D3] {
        let original = read_folder(&data(name)).unwrap();
        let out = tmp.path().join(name);
        let run = write_frames(&out, "copy", &original).unwrap();
        assert_eq!(run.par, out.join("par_copy.dat"));
        assert_eq!(run.int, out.join("int_copy.dat"));
        let back = read_folder(&out).unwrap();
        assert_same_network(&original, &back);
        // The written gap and normal agree with LF_DEM's own (to its printed precision).
        let (ours, theirs) = (raw_frames(&run.int), raw_frames(&only_run(&data(name)).int));
        for (a, b) in ours.iter().zip(&theirs) {
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.len(), 17);
                assert!((x[6] - y[6]).abs() < 5e-4, "gap {} vs {}", x[6], y[6]);
                for k in 3..6 {
                    assert!((x[k] - y[k]).abs() < 2e-3);
                }
            }
        }
        assert_eq!(
            raw_frames(&run.par)[0][0].len(),
            if name == D2 { 15 } else { 14 }
        );
    }
}

/// Frames of ours with contacts across every boundary, the sheared one included.
fn hand_built(dim: usize) -> Frame {
    let l = [10.0, 10.0, if dim == 3 { 10.0 } else { 0.0 }];
    let z = if dim == 3 { 5.0 } else { 0.0 };
    let positions = vec![
        [1.0, 0.5, z],                                // 0
        [4.3, 9.0, z], // 1: its image below (shift sy = -1) sits at (1.0, -1.0)
        [9.5, 5.0, z], // 2
        [0.8, 5.2, z], // 3: across x from 2 (shift sx = +1 seen from 2)
        [5.0, 5.0, if dim == 3 { 0.3 } else { 0.0 }], // 4
        [5.2, 5.1, if dim == 3 { 9.4 } else { 0.0 }], // 5: across z from 4 in 3D
    ];
    let it = |i, j, kind, sliding, f: f64, shift| Interaction {
        i,
        j,
        kind,
        sliding,
        fn_total: f,
        fn_spring: f,
        ft: f / 3.0,
        shift,
    };
    let mut interactions = vec![
        it(0, 1, InteractionKind::Frictional, true, 2.5, [0, -1, 0]),
        it(1, 0, InteractionKind::Frictional, false, 2.5, [0, 1, 0]),
        it(2, 3, InteractionKind::Frictionless, false, 0.25, [1, 0, 0]),
        it(0, 3, InteractionKind::Lubrication, false, 0.0, [0, 0, 0]),
    ];
    if dim == 3 {
        interactions.push(it(
            4,
            5,
            InteractionKind::Frictional,
            false,
            7.0,
            [0, 0, -1],
        ));
    } else {
        interactions.push(it(4, 5, InteractionKind::Frictional, false, 7.0, [0, 0, 0]));
    }
    Frame {
        dim,
        strain: 0.33,
        shear_offset: 3.3,
        box_lengths: l,
        shear_rate: 0.125,
        stress: 2.0,
        radii: vec![1.0, 1.0, 1.4, 1.0, 1.0, 1.4],
        positions,
        interactions,
    }
}

#[test]
fn hand_built_frames_cross_the_boundaries_and_come_back() {
    let tmp = tempfile::tempdir().unwrap();
    for dim in [2, 3] {
        let f = hand_built(dim);
        // Sanity of the fixture: every stored shift is the minimum image, and the contacts
        // are within reach.
        let b = if dim == 2 {
            PeriodicBox::new_2d(10.0, 10.0).unwrap()
        } else {
            PeriodicBox::new_3d(10.0, 10.0, 10.0).unwrap()
        };
        let b = b.with_shear_offset(f.shear_offset).unwrap();
        for it in &f.interactions {
            let (_, s) = b.minimum_image(f.positions[it.i], f.positions[it.j]);
            assert_eq!(s, it.shift, "{it:?}");
            if it.kind != InteractionKind::Lubrication {
                assert!(norm(separation(&f, it)) < 2.4, "{it:?}");
            }
        }
        let dir = tmp.path().join(format!("d{dim}"));
        write_frames(&dir, "hand", std::slice::from_ref(&f)).unwrap();
        let back = read_folder(&dir).unwrap();
        assert_same_network(std::slice::from_ref(&f), &back);
    }
}

fn copy_sample(name: &str, to: &Path) -> LfdemRun {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(data(name)).unwrap() {
        let e = e.unwrap();
        fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    only_run(to)
}

fn edit(path: &Path, f: impl Fn(&str) -> String) {
    let text = fs::read_to_string(path).unwrap();
    fs::write(path, f(&text)).unwrap();
}

#[test]
fn malformed_files_name_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    let run = copy_sample(SMALL, &dir);
    // Line 25 of the int file is its first interaction line ("0 65 0 ...").
    let original = fs::read_to_string(&run.int).unwrap();
    assert!(original.lines().nth(24).unwrap().starts_with("0 65 0 "));

    edit(&run.int, |t| {
        t.replacen("0 65 0 0.934154", "0 65 7 0.934154", 1)
    });
    let e = read_run(&run).map(|_| ()).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, LfdemError::Parse { line: 25, .. }), "{m}");
    assert!(
        m.contains("int_D2N100") && m.contains(":25:") && m.contains("contact state 7"),
        "{m}"
    );

    fs::write(
        &run.int,
        original.replacen("0 65 0 0.934154", "0 65 0 zero", 1),
    )
    .unwrap();
    let m = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(
        m.contains(":25:") && m.contains("`zero` is not a number"),
        "{m}"
    );

    fs::write(
        &run.int,
        original.replacen("0 65 0 0.934154", "0 165 0 0.934154", 1),
    )
    .unwrap();
    let m = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(m.contains(":25:") && m.contains("particle 2 165"), "{m}");

    // A particle line cut short.
    fs::write(&run.int, &original).unwrap();
    edit(&run.par, |t| {
        t.lines()
            .map(|l| {
                if l.starts_with("1 1 6.55551 ") {
                    "1 1 6.55551\n".to_string()
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    });
    let m = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(
        m.contains("par_D2N100") && m.contains(":22:") && m.contains("columns"),
        "{m}"
    );

    // Frame counts that disagree.
    let run = copy_sample(D2, &tmp.path().join("counts"));
    edit(&run.int, |t| {
        let cut = t.rfind("# cumulated strain").unwrap();
        t[..cut].to_string()
    });
    let e = read_run(&run).map(|_| ()).unwrap_err();
    assert!(matches!(e, LfdemError::Mismatch { .. }), "{e}");
    assert!(e.to_string().contains("ends after 1 frames"), "{e}");

    // Missing partner.
    let dir = tmp.path().join("lonely");
    fs::create_dir_all(&dir).unwrap();
    fs::copy(&run.par, dir.join("par_x.dat")).unwrap();
    assert!(matches!(
        read_folder(&dir),
        Err(LfdemError::Unpaired { .. })
    ));
    assert!(matches!(
        read_folder(tmp.path()),
        Err(LfdemError::NoRun { .. })
    ));
}

/// Found by fuzzing (apps/fuzz): a position of 1.8e308 could not be wrapped into the box and
/// sent the minimum-image search into an endless loop, as did box sides 10^324 apart.
#[test]
fn positions_far_outside_the_box_and_absurd_boxes_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let run = copy_sample(SMALL, &tmp.path().join("far"));
    edit(&run.par, |t| {
        t.replacen(
            "1 1 6.55551 0 -0.575333 ",
            "1 1 6.55551 0 1.7976931348623157e308 ",
            1,
        )
    });
    let m = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(
        m.contains("par_D2N100")
            && m.contains(":22: particle 1: position z = 1.7976931348623157e308")
            && m.contains("more than a box length from the centre"),
        "{m}"
    );
    let run = copy_sample(SMALL, &tmp.path().join("thin"));
    for path in [&run.par, &run.int] {
        edit(path, |t| t.replacen("# Lz 23.1135", "# Lz 5e-324", 1));
    }
    let m = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(
        m.contains(":6: box Lx = 23.1135 and Lz = 5e-324: sides more than 1000 times apart"),
        "{m}"
    );
}

#[test]
fn several_runs_in_one_folder_are_not_guessed_between() {
    let tmp = tempfile::tempdir().unwrap();
    let f = read_folder(&data(SMALL)).unwrap();
    write_frames(tmp.path(), "a", &f).unwrap();
    write_frames(tmp.path(), "b", &f).unwrap();
    let e = read_folder(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("2 LF_DEM runs (a, b)"), "{e}");
    let runs = find_runs(tmp.path()).unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(read_run(&runs[1]).unwrap().len(), 1);
}

#[test]
fn missing_header_values_fall_back_to_the_data_file() {
    let tmp = tempfile::tempdir().unwrap();
    let run = copy_sample(SMALL, tmp.path());
    for path in [&run.par, &run.int] {
        edit(path, |t| {
            t.lines()
                .filter(|l| !l.starts_with("# target stress") && !l.starts_with("# shear rate"))
                .map(|l| format!("{l}\n"))
                .collect()
        });
    }
    let f = read_run(&run).unwrap();
    // data_ row at strain 0: shear rate 0.222983, viscosity 44.8465.
    assert_eq!(f[0].shear_rate, 0.222983);
    assert_eq!(f[0].stress, 44.8465 * 0.222983);
    fs::remove_file(run.data.as_ref().unwrap()).unwrap();
    let e = read_run(&only_run(tmp.path())).unwrap_err().to_string();
    assert!(
        e.contains("no `# shear rate`") && e.contains("no data_ file"),
        "{e}"
    );
}

#[test]
fn writer_refuses_frames_that_do_not_share_a_box() {
    let tmp = tempfile::tempdir().unwrap();
    let a = hand_built(2);
    let mut b = hand_built(2);
    b.box_lengths[0] = 11.0;
    let e = write_frames(tmp.path(), "x", &[a.clone(), b]).unwrap_err();
    assert!(matches!(e, LfdemError::BadFrame { frame: 1, .. }), "{e}");
    let mut c = a.clone();
    c.interactions[0].j = 6;
    assert!(matches!(
        write_frames(tmp.path(), "x", &[a.clone(), c]),
        Err(LfdemError::BadFrame { frame: 1, .. })
    ));
    assert!(write_frames(tmp.path(), "x", &[]).is_err());
    assert!(write_frames(tmp.path(), "a/b", &[a]).is_err());
    assert!(find_runs(tmp.path()).unwrap().is_empty());
}

#[test]
fn frame_by_frame_writer_matches_and_a_cut_file_is_reported() {
    use suspension::lfdem::LfdemWriter;
    let tmp = tempfile::tempdir().unwrap();
    let original = read_folder(&data(D3)).unwrap();
    let mut w = LfdemWriter::create(&tmp.path().join("stream"), "s").unwrap();
    for f in &original {
        w.write(f).unwrap();
    }
    assert_eq!(w.frames_written(), 2);
    // Until `finish`, nothing under the run's names: an interrupted export is no run.
    assert!(find_runs(&tmp.path().join("stream")).unwrap().is_empty());
    // A frame that does not fit the header is refused without damaging the files.
    let mut odd = original[0].clone();
    odd.radii.pop();
    assert!(matches!(
        w.write(&odd),
        Err(LfdemError::BadFrame { frame: 2, .. })
    ));
    let run = w.finish().unwrap();
    let streamed = read_run(&run).unwrap();
    write_frames(&tmp.path().join("batch"), "s", &original).unwrap();
    let batch = read_folder(&tmp.path().join("batch")).unwrap();
    assert_eq!(streamed, batch);
    assert_same_network(&original, &streamed);
    assert_eq!(
        fs::read(&run.int).unwrap(),
        fs::read(tmp.path().join("batch/int_s.dat")).unwrap()
    );

    // What a killed writer leaves: the last particle frame cut short.
    let text = fs::read_to_string(&run.par).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = lines.len() - 100;
    fs::write(&run.par, lines[..keep].join("\n") + "\n").unwrap();
    let e = read_run(&run).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("par_s.dat") && e.contains("400 particle lines"),
        "{e}"
    );
}
