//! C3D and TRC marker readers on files built here: every storage and processor type, gaps,
//! round trips, and malformed or truncated input.

use glam::DVec3;
use mocap::markers::{MarkerData, parse_c3d, parse_trc, write_trc};

#[derive(Clone, Copy, PartialEq)]
enum Proc {
    Intel,
    Dec,
    Mips,
}

/// Encodes an f32 for the processor (DEC: VAX F, the inverse of the reader's conversion).
fn f32_bytes(p: Proc, x: f32) -> [u8; 4] {
    match p {
        Proc::Intel => x.to_le_bytes(),
        Proc::Mips => x.to_be_bytes(),
        Proc::Dec => {
            if x == 0.0 {
                return [0; 4];
            }
            let b = (x * 4.0).to_le_bytes();
            [b[2], b[3], b[0], b[1]]
        }
    }
}

fn i16_bytes(p: Proc, x: i16) -> [u8; 2] {
    if p == Proc::Mips {
        x.to_be_bytes()
    } else {
        x.to_le_bytes()
    }
}

/// A minimal C3D file: header, one parameter block (POINT group with USED, SCALE, RATE,
/// DATA_START, FRAMES, UNITS, LABELS), then the point data. `scale < 0` stores floats.
fn c3d_bytes(p: Proc, scale: f32, labels: &[&str], frames: &[Vec<Option<[f32; 3]>>]) -> Vec<u8> {
    let n = labels.len();
    let mut out = vec![0u8; 1024];
    out[0] = 2;
    out[1] = 0x50;
    out[2..4].copy_from_slice(&i16_bytes(p, n as i16));
    out[6..8].copy_from_slice(&i16_bytes(p, 1));
    out[8..10].copy_from_slice(&i16_bytes(p, frames.len() as i16));
    out[12..16].copy_from_slice(&f32_bytes(p, scale));
    out[16..18].copy_from_slice(&i16_bytes(p, 3));
    out[20..24].copy_from_slice(&f32_bytes(p, 100.0));
    // Parameter section.
    let ps = 512;
    out[ps + 2] = 1;
    out[ps + 3] = match p {
        Proc::Intel => 84,
        Proc::Dec => 85,
        Proc::Mips => 86,
    };
    let mut at = ps + 4;
    let mut record = |out: &mut Vec<u8>, id: i8, name: &str, body: &[u8]| {
        out[at] = name.len() as u8;
        out[at + 1] = id as u8;
        out[at + 2..at + 2 + name.len()].copy_from_slice(name.as_bytes());
        let off_at = at + 2 + name.len();
        let next = 2 + body.len() + 1;
        out[off_at..off_at + 2].copy_from_slice(&i16_bytes(p, next as i16));
        out[off_at + 2..off_at + 2 + body.len()].copy_from_slice(body);
        out[off_at + 2 + body.len()] = 0; // description length
        at = off_at + next;
    };
    record(&mut out, -1, "POINT", &[]);
    let int = |x: i16| [&[2u8, 0][..], &i16_bytes(p, x)].concat();
    record(&mut out, 1, "USED", &int(n as i16));
    record(&mut out, 1, "FRAMES", &int(frames.len() as i16));
    record(&mut out, 1, "DATA_START", &int(3));
    let float = |x: f32| [&[4u8, 0][..], &f32_bytes(p, x)].concat();
    record(&mut out, 1, "SCALE", &float(scale));
    record(&mut out, 1, "RATE", &float(100.0));
    record(&mut out, 1, "UNITS", &[&[0xffu8, 1, 2][..], b"mm"].concat());
    let width = 4;
    let mut label_body = vec![0xffu8, 2, width as u8, n as u8];
    for l in labels {
        label_body.extend(format!("{l:width$}").as_bytes());
    }
    record(&mut out, 1, "LABELS", &label_body);
    for row in frames {
        for m in row {
            let (xyz, residual) = match m {
                Some(v) => (*v, 0.0f32),
                None => ([0.0; 3], -1.0),
            };
            if scale < 0.0 {
                for c in xyz {
                    out.extend(f32_bytes(p, c));
                }
                out.extend(f32_bytes(p, residual));
            } else {
                for c in xyz {
                    out.extend(i16_bytes(p, (c / scale).round() as i16));
                }
                out.extend(i16_bytes(p, residual as i16));
            }
        }
    }
    out
}

fn sample_frames() -> Vec<Vec<Option<[f32; 3]>>> {
    vec![
        vec![Some([100.0, -200.0, 1500.0]), Some([0.5, 20.0, 900.0])],
        vec![None, Some([1.5, 21.0, 901.0])],
        vec![Some([102.0, -198.0, 1502.0]), None],
    ]
}

/// The reader's Z-up → Y-up rotation of a point given in millimetres.
fn y_up_m(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[2] as f64, -(v[1] as f64)) * 0.001
}

#[test]
fn c3d_reads_every_processor_and_storage_with_gaps_kept() {
    let frames = sample_frames();
    for proc in [Proc::Intel, Proc::Dec, Proc::Mips] {
        for scale in [-0.1f32, 0.5] {
            let bytes = c3d_bytes(proc, scale, &["LFHD", "C7"], &frames);
            let d = parse_c3d(&bytes).expect("valid C3D");
            assert_eq!(d.names, ["LFHD", "C7"]);
            assert_eq!(d.num_frames(), 3);
            assert_eq!(d.frame_rate_hz, 100.0);
            assert_eq!(d.source_unit_m, 0.001);
            assert_eq!(d.gap_count(), 2);
            let tol = if scale > 0.0 {
                0.5 * 0.001 * scale as f64
            } else {
                1e-9
            };
            for (f, row) in frames.iter().enumerate() {
                for (m, want) in row.iter().enumerate() {
                    match (want, d.frames[f][m]) {
                        (None, None) => {}
                        (Some(w), Some(got)) => {
                            assert!((got - y_up_m(*w)).length() < tol, "{f} {m}: {got}")
                        }
                        (w, g) => panic!("frame {f} marker {m}: {w:?} vs {g:?}"),
                    }
                }
            }
        }
    }
}

#[test]
fn c3d_truncated_at_every_byte_is_an_error_not_a_panic() {
    let bytes = c3d_bytes(Proc::Intel, -0.1, &["LFHD", "C7"], &sample_frames());
    for len in 0..bytes.len() {
        let e = parse_c3d(&bytes[..len]);
        assert!(e.is_err(), "a file cut at {len} bytes parsed");
    }
}

#[test]
fn c3d_errors_say_where_and_what() {
    let mut bytes = c3d_bytes(Proc::Intel, -0.1, &["LFHD"], &sample_frames()[..1]);
    bytes[1] = 0x51;
    let e = parse_c3d(&bytes).expect_err("bad key");
    assert_eq!((e.offset, e.found.as_str()), (1, "0x51"));
    bytes[1] = 0x50;
    bytes[512 + 3] = 99;
    let e = parse_c3d(&bytes).expect_err("bad processor");
    assert_eq!(e.offset, 515);
    assert!(e.expected.contains("84 (Intel)"), "{e}");
    // Cut inside the point data: the offset is where the missing value starts.
    bytes[512 + 3] = 84;
    let e = parse_c3d(&bytes[..1024 + 6]).expect_err("truncated");
    assert_eq!(e.offset, 1024 + 4);
    assert_eq!(e.found, "end of file");
}

fn sample_data() -> MarkerData {
    MarkerData {
        names: vec!["Male:LFHD".into(), "RFHD".into(), "C7".into()],
        frame_rate_hz: 120.0,
        source_unit_m: 0.001,
        frames: (0..5)
            .map(|f| {
                (0..3)
                    .map(|m| {
                        ((f + m) % 4 != 0).then(|| {
                            DVec3::new(0.1 * f as f64, 1.0 + 0.01 * m as f64, -0.123456789)
                        })
                    })
                    .collect()
            })
            .collect(),
    }
}

#[test]
fn trc_round_trips_with_gaps() {
    let data = sample_data();
    let text = write_trc(&data, "sample.trc");
    let back = parse_trc(&text).expect("own output parses");
    assert_eq!(
        back.names,
        ["LFHD", "RFHD", "C7"],
        "prefix dropped on write"
    );
    assert_eq!(back.frame_rate_hz, 120.0);
    assert_eq!(back.num_frames(), 5);
    assert_eq!(back.gap_count(), data.gap_count());
    assert!(data.gap_count() > 0);
    for (a, b) in data.frames.iter().zip(&back.frames) {
        for (p, q) in a.iter().zip(b) {
            match (p, q) {
                (None, None) => {}
                (Some(p), Some(q)) => assert!((*p - *q).length() < 1e-12, "{p} vs {q}"),
                _ => panic!("gap moved: {p:?} vs {q:?}"),
            }
        }
    }
}

#[test]
fn trc_errors_give_line_and_column() {
    let text = write_trc(&sample_data(), "sample.trc");
    let lines: Vec<&str> = text.lines().collect();
    // Row of frame 2 (line 8): replace its first coordinate with a word.
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let mut row: Vec<&str> = lines[7].split('\t').collect();
    row[2] = "abc";
    bad[7] = row.join("\t");
    let e = parse_trc(&bad.join("\n")).expect_err("bad number");
    assert_eq!(e.line, 8);
    let col = row[0].len() + row[1].len() + 3;
    assert_eq!(e.column, col);
    assert_eq!(
        e.to_string(),
        format!("8:{col}: expected a number, found 'abc'")
    );

    let e = parse_trc("Pathfile\n").expect_err("first line");
    assert_eq!((e.line, e.column), (1, 1));

    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[2] = bad[2].replacen("\tmm\t", "\tfurlong\t", 1);
    let e = parse_trc(&bad.join("\n")).expect_err("bad unit");
    assert_eq!(e.line, 3);
    assert!(e.to_string().contains("'furlong'"), "{e}");

    // A frame missing at the end: the declared count disagrees.
    let e = parse_trc(&lines[..lines.len() - 1].join("\n")).expect_err("short");
    assert!(
        e.to_string().contains("header declares 5 frames, found 4"),
        "{e}"
    );
}

#[test]
fn trc_truncated_anywhere_is_an_error_not_a_panic() {
    let text = write_trc(&sample_data(), "sample.trc");
    // A cut inside the last row leaves five rows, some values shortened or gaps: still a file.
    // Any cut before that row loses a frame or part of the header and must fail.
    let last_row = text.trim_end().rfind('\n').expect("rows");
    for (cut, _) in text.char_indices() {
        let r = parse_trc(&text[..cut]);
        if cut <= last_row {
            assert!(r.is_err(), "a prefix of {cut} bytes parsed");
        }
    }
}

/// Found by `scripts/fuzz.sh` (target `c3d`): a parameter of 255 dimensions of 255 each made
/// the element count overflow `usize` (a panic with overflow checks, a wrapped count without).
/// A count that cannot fit in the file is now an error at the dimension count.
#[test]
fn c3d_parameter_dimensions_overflowing_the_count_are_an_error_not_a_panic() {
    let mut bytes = c3d_bytes(Proc::Intel, -0.1, &["LFHD"], &sample_frames()[..1]);
    // The POINT group record takes bytes 516..526; USED's body (type, dimension count,
    // dimensions) starts at 534.
    let body = 534;
    assert_eq!(&bytes[528..532], b"USED");
    bytes[body + 1] = 255;
    for d in &mut bytes[body + 2..body + 2 + 255] {
        *d = 255;
    }
    let e = parse_c3d(&bytes).expect_err("overflowing dimensions");
    assert_eq!(e.offset, body as u64 + 1);
    assert_eq!(
        e.expected,
        "parameter dimensions whose product fits in the file"
    );
    // No overflow, but four billion integers in a file of a few hundred bytes: the same error.
    bytes[body + 1] = 4;
    let e = parse_c3d(&bytes).expect_err("dimensions past the file");
    assert_eq!(
        (e.offset, e.found.as_str()),
        (body as u64 + 1, "[255, 255, 255, 255]")
    );
}

/// Found by `scripts/fuzz.sh` (target `c3d`): a group record with id -128 was negated to find
/// its group number, which overflows `i8`. Groups are now keyed by the id's magnitude; group
/// 128 can hold no parameter (their ids stop at 127), so the POINT parameters are orphans and
/// the reader falls back on the header (default labels). The panic needs overflow checks:
/// `cargo test` without `--release`, or the fuzz build.
#[test]
fn c3d_group_id_minus_128_does_not_panic() {
    let mut bytes = c3d_bytes(Proc::Intel, -0.1, &["LFHD"], &sample_frames()[..1]);
    assert_eq!((&bytes[518..523], bytes[517]), (&b"POINT"[..], 0xff));
    bytes[517] = 0x80;
    let data = parse_c3d(&bytes).unwrap_or_else(|e| panic!("the header suffices: {e}"));
    assert_eq!(data.names, ["M001"]);
    assert_eq!(data.frames.len(), 1);
}

/// Found by `scripts/fuzz.sh` (target `c3d`, an out-of-memory): a header or parameter section
/// declaring billions of points, or frames of no points and no analog channels (read without
/// end from a huge LONG_FRAMES), made the reader allocate until it ran out of memory. Both are
/// errors now.
#[test]
fn c3d_frames_without_points_or_analog_are_an_error_not_an_endless_read() {
    let bytes = c3d_bytes(Proc::Intel, -0.1, &[], &[vec![]]);
    let e = parse_c3d(&bytes).expect_err("frames of nothing");
    assert_eq!(
        (e.offset, e.expected.as_str()),
        (2, "at least one point or analog channel per frame")
    );
}
