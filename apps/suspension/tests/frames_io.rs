//! Frame files: exact round trips, crash leftovers ignored, damaged files reported clearly.

use std::fs;
use std::path::Path;

use suspension::frame::{Frame, Interaction, InteractionKind};
use suspension::frames_io::{
    chunk_info, chunk_path, list_chunks, read_chunk, read_run, remove_chunks_after,
    remove_chunks_from, write_chunk, write_chunk_at, FramesError, INTERACTIONS_TABLE,
    LOST_PREFIX_MARKER, PARTICLES_TABLE,
};

/// A frame with awkward values (not representable in short decimal, tiny, huge, negative
/// zero shifts) so that any lossy path would show.
fn frame(dim: usize, n: usize, seed: u64) -> Frame {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let l = [
        23.113_5 + next(),
        21.0 / 3.0,
        if dim == 3 { 17.638_9 } else { 0.0 },
    ];
    let radii: Vec<f64> = (0..n).map(|k| if k % 3 == 0 { 1.4 } else { 1.0 }).collect();
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                next() * l[0],
                next() * l[1],
                if dim == 3 { next() * l[2] } else { 0.0 },
            ]
        })
        .collect();
    let kinds = [
        InteractionKind::Lubrication,
        InteractionKind::Frictionless,
        InteractionKind::Frictional,
    ];
    let mut interactions = Vec::new();
    for k in 0..2 * n {
        let i = k % n;
        let j = (k * 7 + 3) % n;
        let kind = kinds[k % 3];
        interactions.push(Interaction {
            i,
            j,
            kind,
            sliding: kind == InteractionKind::Frictional && k % 2 == 0,
            fn_total: if kind == InteractionKind::Lubrication {
                0.0
            } else {
                next() * 30.0 - 1.0
            },
            fn_spring: next() * 1e-300,
            ft: next() * 1e200,
            shift: [
                (k % 3) as i32 - 1,
                (k % 5) as i32 - 2,
                if dim == 3 { (k % 2) as i32 } else { 0 },
            ],
        });
    }
    Frame {
        dim,
        strain: 0.1 * seed as f64 + next(),
        shear_offset: next() * l[0],
        box_lengths: l,
        shear_rate: next() / 3.0,
        stress: 10.0 + next(),
        radii,
        positions,
        interactions,
    }
}

fn assert_bits_equal(a: &[Frame], b: &[Frame]) {
    assert_eq!(a.len(), b.len(), "frame count");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "frame {k} differs");
        // `==` on f64 treats 0.0 and -0.0 alike; the bits must survive too.
        let bits = |f: &Frame| {
            let mut v = vec![
                f.strain.to_bits(),
                f.shear_offset.to_bits(),
                f.shear_rate.to_bits(),
                f.stress.to_bits(),
            ];
            v.extend(f.box_lengths.iter().map(|x| x.to_bits()));
            v.extend(f.radii.iter().map(|x| x.to_bits()));
            v.extend(f.positions.iter().flatten().map(|x| x.to_bits()));
            for it in &f.interactions {
                v.extend([it.fn_total, it.fn_spring, it.ft].map(f64::to_bits));
            }
            v
        };
        assert_eq!(bits(x), bits(y), "frame {k}: bit patterns differ");
    }
}

#[test]
fn round_trip_2d_and_3d_is_exact() {
    let tmp = tempfile::tempdir().unwrap();
    for dim in [2, 3] {
        let dir = tmp.path().join(format!("frames{dim}"));
        let frames: Vec<Frame> = (0..4).map(|k| frame(dim, 17 + k, k as u64 + 1)).collect();
        let marker = write_chunk(&dir, 0, &frames).unwrap();
        assert_eq!(marker, chunk_path(&dir, PARTICLES_TABLE, 0));
        assert!(chunk_path(&dir, INTERACTIONS_TABLE, 0).exists());
        assert_bits_equal(&frames, &read_chunk(&dir, 0).unwrap());
        assert_bits_equal(&frames, &read_run(&dir).unwrap());
    }
}

#[test]
fn frame_without_interactions_and_negative_zero_survive() {
    let tmp = tempfile::tempdir().unwrap();
    let mut f = frame(2, 5, 9);
    f.interactions.clear();
    f.strain = -0.0;
    f.positions[0] = [0.0, -0.0, 0.0];
    let mut g = frame(2, 3, 10);
    g.interactions.truncate(1);
    let frames = vec![f, g];
    write_chunk(tmp.path(), 0, &frames).unwrap();
    assert_bits_equal(&frames, &read_run(tmp.path()).unwrap());
}

#[test]
fn chunks_concatenate_in_order_and_number_frames_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let all: Vec<Frame> = (0..7).map(|k| frame(3, 6, k + 20)).collect();
    write_chunk(dir, 0, &all[0..3]).unwrap();
    write_chunk(dir, 1, &all[3..4]).unwrap();
    write_chunk(dir, 2, &all[4..7]).unwrap();
    assert_eq!(list_chunks(dir).unwrap(), vec![0, 1, 2]);
    let info = chunk_info(&chunk_path(dir, INTERACTIONS_TABLE, 2)).unwrap();
    assert_eq!((info.first_frame, info.frames, info.rows), (4, 3, 36));
    let info = chunk_info(&chunk_path(dir, PARTICLES_TABLE, 1)).unwrap();
    assert_eq!((info.first_frame, info.frames, info.rows), (3, 1, 6));
    assert_bits_equal(&all, &read_run(dir).unwrap());

    // Resume truncation: keep chunks 0 and 1, then write a different chunk 2.
    assert_eq!(remove_chunks_after(dir, 1).unwrap(), 2);
    assert_bits_equal(&all[0..4], &read_run(dir).unwrap());
    let replacement: Vec<Frame> = (0..2).map(|k| frame(3, 4, k + 90)).collect();
    write_chunk(dir, 2, &replacement).unwrap();
    let mut expected = all[0..4].to_vec();
    expected.extend(replacement.iter().cloned());
    assert_bits_equal(&expected, &read_run(dir).unwrap());

    // Overwriting an existing chunk replaces it.
    let other = vec![frame(3, 2, 77)];
    write_chunk(dir, 2, &other).unwrap();
    let mut expected = all[0..4].to_vec();
    expected.extend(other.iter().cloned());
    assert_bits_equal(&expected, &read_run(dir).unwrap());

    assert_eq!(remove_chunks_from(dir, 0).unwrap(), 6);
    assert!(read_run(dir).unwrap().is_empty());
}

#[test]
fn temporary_and_orphan_files_are_ignored_then_cleaned() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let frames = vec![frame(2, 8, 1), frame(2, 8, 2)];
    write_chunk(dir, 0, &frames).unwrap();
    // What a writer killed during chunk 1 can leave: half-written temporaries, and an
    // interactions file renamed before its particles file.
    for table in [PARTICLES_TABLE, INTERACTIONS_TABLE] {
        fs::write(
            dir.join(table).join(".chunk-000001.parquet.tmp"),
            b"PAR1 half",
        )
        .unwrap();
    }
    fs::copy(
        chunk_path(dir, INTERACTIONS_TABLE, 0),
        chunk_path(dir, INTERACTIONS_TABLE, 1),
    )
    .unwrap();
    assert_eq!(list_chunks(dir).unwrap(), vec![0]);
    assert_bits_equal(&frames, &read_run(dir).unwrap());
    assert_eq!(remove_chunks_after(dir, 0).unwrap(), 3);
    let left: Vec<_> = [PARTICLES_TABLE, INTERACTIONS_TABLE]
        .iter()
        .flat_map(|t| fs::read_dir(dir.join(t)).unwrap())
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(left, vec!["chunk-000000.parquet", "chunk-000000.parquet"]);
    // The next chunk is numbered on from the surviving one.
    write_chunk(dir, 1, &frames[..1]).unwrap();
    assert_eq!(read_run(dir).unwrap().len(), 3);
}

fn message(e: FramesError) -> String {
    e.to_string()
}

#[test]
fn corrupt_and_truncated_files_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    write_chunk(dir, 0, &[frame(2, 10, 3)]).unwrap();
    let path = chunk_path(dir, PARTICLES_TABLE, 0);
    let bytes = fs::read(&path).unwrap();

    // Truncated: the footer is gone.
    fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let m = message(read_run(dir).unwrap_err());
    assert!(m.contains(&path.display().to_string()), "{m}");
    assert!(m.contains("Parquet"), "{m}");

    // Not Parquet at all.
    fs::write(&path, b"this is not a parquet file").unwrap();
    let m = message(read_chunk(dir, 0).unwrap_err());
    assert!(
        m.contains("chunk-000000.parquet") && m.contains("Parquet"),
        "{m}"
    );

    // Data pages damaged but footer intact: must be an error, not a panic or garbage.
    let mut damaged = bytes.clone();
    for b in damaged.iter_mut().skip(8).take(bytes.len() / 3) {
        *b = 0xA5;
    }
    fs::write(&path, &damaged).unwrap();
    assert!(read_chunk(dir, 0).is_err());
}

/// Found by fuzzing (apps/fuzz): a page header claiming up to 2 GiB uncompressed made the
/// Parquet decoder reserve that much for a file of a few kilobytes.
#[test]
fn a_page_claiming_more_than_its_codec_can_expand_to_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("frames");
    write_chunk_at(&dir, 0, 0, &[frame(2, 5, 1)]).unwrap();
    let path = chunk_path(&dir, PARTICLES_TABLE, 0);
    let mut bytes = fs::read(&path).unwrap();
    // The first page header, at byte 4: field 1 (i32) its type, field 2 (i32) its size.
    assert_eq!(
        (bytes[4], bytes[6]),
        (0x15, 0x15),
        "compact-protocol field headers"
    );
    let end = 7 + bytes[7..].iter().position(|&b| b < 0x80).unwrap() + 1;
    // 2^31 - 1 as a zigzag varint.
    bytes.splice(7..end, [0xfe, 0xff, 0xff, 0xff, 0x0f]);
    fs::write(&path, &bytes).unwrap();
    let m = message(read_chunk(&dir, 0).unwrap_err());
    assert!(
        m.contains(
            "chunk-000000.parquet: column `frame` of row group 0: the page at byte 4 \
                    claims 2147483647 bytes uncompressed from"
        ),
        "{m}"
    );
}

#[test]
fn missing_pieces_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let f = vec![frame(2, 4, 5)];
    // Chunk 1 cannot be numbered without chunk 0...
    let e = write_chunk(dir, 1, &f).unwrap_err();
    assert!(
        matches!(e, FramesError::MissingChunk { chunk: 0, .. }),
        "{e}"
    );
    // ...unless the first frame is given.
    write_chunk_at(dir, 1, 5, &f).unwrap();
    let e = read_run(dir).unwrap_err();
    assert!(
        matches!(e, FramesError::MissingChunk { chunk: 0, .. }),
        "{e}"
    );
    write_chunk(dir, 0, &f).unwrap();
    let e = read_run(dir).unwrap_err().to_string();
    assert!(
        e.contains("starts at frame 5") && e.contains("chunk-000001"),
        "{e}"
    );

    // A particles file without its interactions file.
    fs::remove_file(chunk_path(dir, INTERACTIONS_TABLE, 0)).unwrap();
    let e = read_chunk(dir, 0).unwrap_err().to_string();
    assert!(e.contains("interactions") && e.contains("missing"), "{e}");

    // Not a frames directory at all.
    assert!(read_run(&dir.join("nope")).is_err());
    assert!(matches!(
        read_chunk(dir, 7).unwrap_err(),
        FramesError::MissingChunk { chunk: 7, .. }
    ));
}

/// A run continued from a checkpoint archived without its frames: with the marker, reading
/// starts at the first chunk present and still checks the numbering after it.
#[test]
fn a_marked_lost_prefix_is_skipped_and_nothing_else() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let f = vec![frame(2, 4, 5), frame(2, 4, 5)];
    write_chunk_at(dir, 3, 6, &f).unwrap();
    write_chunk_at(dir, 4, 8, &f).unwrap();
    assert!(matches!(
        read_run(dir).unwrap_err(),
        FramesError::MissingChunk { chunk: 0, .. }
    ));
    fs::write(dir.join(LOST_PREFIX_MARKER), "").unwrap();
    assert_eq!(read_run(dir).unwrap().len(), 4);
    // A gap after the first chunk present is still an error.
    write_chunk_at(dir, 6, 12, &f).unwrap();
    assert!(matches!(
        read_run(dir).unwrap_err(),
        FramesError::MissingChunk { chunk: 5, .. }
    ));
}

#[test]
fn writer_refuses_inconsistent_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut f = frame(2, 4, 6);
    f.interactions[0].j = 4;
    let e = write_chunk(dir, 0, &[frame(2, 4, 1), f]).unwrap_err();
    assert!(
        matches!(
            e,
            FramesError::BadFrame {
                chunk: 0,
                frame: 1,
                ..
            }
        ),
        "{e}"
    );
    let mut f = frame(3, 4, 6);
    f.radii.pop();
    assert!(matches!(
        write_chunk(dir, 0, &[f]),
        Err(FramesError::BadFrame { .. })
    ));
    let mut f = frame(3, 4, 6);
    f.dim = 4;
    assert!(matches!(
        write_chunk(dir, 0, &[f]),
        Err(FramesError::BadFrame { .. })
    ));
    assert!(matches!(
        write_chunk(dir, 0, &[]),
        Err(FramesError::Empty { .. })
    ));
    // Nothing was left behind by the refusals.
    assert!(list_chunks(dir).unwrap().is_empty());
}

#[test]
fn a_foreign_parquet_file_is_refused_with_the_reason() {
    use parquet::data_type::Int64Type;
    use parquet::file::metadata::KeyValue;
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::parser::parse_message_type;
    use std::sync::Arc;

    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    write_chunk(dir, 0, &[frame(2, 3, 1)]).unwrap();
    let write = |path: &Path, kv: Vec<KeyValue>| {
        let schema = Arc::new(parse_message_type("message m { REQUIRED INT64 frame; }").unwrap());
        let props = Arc::new(
            WriterProperties::builder()
                .set_key_value_metadata(Some(kv))
                .build(),
        );
        let file = fs::File::create(path).unwrap();
        let mut w = SerializedFileWriter::new(file, schema, props).unwrap();
        let mut rg = w.next_row_group().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<Int64Type>()
            .write_batch(&[0, 0], None, None)
            .unwrap();
        col.close().unwrap();
        rg.close().unwrap();
        w.close().unwrap();
    };
    let path = chunk_path(dir, PARTICLES_TABLE, 0);
    write(&path, vec![]);
    let e = read_run(dir).unwrap_err().to_string();
    assert!(e.contains("not a frame file of ours"), "{e}");
    let kv = |k: &str, v: &str| KeyValue::new(k.to_string(), v.to_string());
    write(
        &path,
        vec![
            kv("suspension.format", "1"),
            kv("suspension.first_frame", "0"),
            kv("suspension.frames", "1"),
        ],
    );
    let e = read_run(dir).unwrap_err().to_string();
    assert!(e.contains("no column `dim`"), "{e}");
    write(&path, vec![kv("suspension.format", "99")]);
    let e = read_run(dir).unwrap_err().to_string();
    assert!(e.contains("version 99"), "{e}");
}

/// Not a check: writes the LF_DEM sample frames as our Parquet files into
/// `$FRAMES_EXPORT_DIR` (2D in `2d/`, two chunks; 3D in `3d/`), for looking at them from Python:
/// `FRAMES_EXPORT_DIR=/tmp/f cargo test -p suspension --test frames_io -- --ignored export`.
#[test]
#[ignore]
fn export_sample_frames_for_python() {
    let Ok(out) = std::env::var("FRAMES_EXPORT_DIR") else {
        eprintln!("set FRAMES_EXPORT_DIR to export");
        return;
    };
    let out = Path::new(&out);
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let d2 = suspension::lfdem::read_folder(&data.join("2d-N500-phi0.78-sigma50-2frames")).unwrap();
    write_chunk(&out.join("2d"), 0, &d2[..1]).unwrap();
    write_chunk(&out.join("2d"), 1, &d2[1..]).unwrap();
    let d3 = suspension::lfdem::read_folder(&data.join("3d-N500-phi0.56-sigma10-2frames")).unwrap();
    write_chunk(&out.join("3d"), 0, &d3).unwrap();
    assert_eq!(read_run(&out.join("2d")).unwrap(), d2);
}

#[test]
fn a_run_directory_is_not_mistaken_for_its_frames_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path();
    write_chunk(&run.join("frames"), 0, &[frame(2, 3, 1)]).unwrap();
    let e = read_run(run).unwrap_err().to_string();
    assert!(e.contains("did you mean") && e.contains("frames"), "{e}");
    assert_eq!(read_run(&run.join("frames")).unwrap().len(), 1);
}
