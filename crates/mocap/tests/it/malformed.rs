//! Malformed inputs: each must give an error at an exact line and column, of an exact kind.

use mocap::{BvhOptions, ParseError, ParseErrorKind, parse_amc, parse_asf, parse_bvh_bytes};

use crate::{SMALL_AMC, SMALL_ASF, SMALL_BVH, replace_line};

fn unexpected(expected: &str, found: &str) -> ParseErrorKind {
    ParseErrorKind::Unexpected {
        expected: expected.into(),
        found: found.into(),
    }
}

fn bad_number(found: &str) -> ParseErrorKind {
    ParseErrorKind::BadNumber {
        found: found.into(),
    }
}

fn invalid(message: &str) -> ParseErrorKind {
    ParseErrorKind::Invalid(message.into())
}

fn bvh_line(line: usize, with: &str) -> Vec<u8> {
    replace_line(SMALL_BVH, line, Some(with)).into_bytes()
}

fn bvh_without(line: usize) -> Vec<u8> {
    replace_line(SMALL_BVH, line, None).into_bytes()
}

fn with_line_ends(text: &str, ends: impl Fn(usize) -> &'static str) -> Vec<u8> {
    let mut out = String::new();
    for (i, l) in text.lines().enumerate() {
        out.push_str(l);
        out.push_str(ends(i + 1));
    }
    out.into_bytes()
}

fn amc_text() -> String {
    String::from_utf8_lossy(SMALL_AMC).into_owned()
}

enum Input {
    Bvh(Vec<u8>),
    Asf(Vec<u8>),
    Amc(Vec<u8>),
}

fn parse(input: &Input) -> Result<(), ParseError> {
    match input {
        Input::Bvh(b) => parse_bvh_bytes(b, &BvhOptions::default()).map(|_| ()),
        Input::Asf(b) => parse_asf(b).map(|_| ()),
        Input::Amc(b) => {
            let asf = parse_asf(SMALL_ASF.as_bytes())?;
            parse_amc(b, &asf).map(|_| ())
        }
    }
}

#[test]
fn every_malformed_input_reports_its_exact_position_and_kind() {
    use Input::{Amc, Asf, Bvh};
    let cr_only = SMALL_BVH.replace('\n', "\r").replacen("\r{\r", "\r(\r", 1);
    let crlf_bad = with_line_ends(
        &replace_line(SMALL_BVH, 19, Some("1 2 x 4 5 6 7 8 9")),
        |_| "\r\n",
    );
    let mixed = with_line_ends(
        &replace_line(
            SMALL_BVH,
            9,
            Some("\t\tCHANNELS 3 Zrotation Wrotation Yrotation"),
        ),
        |l| match l {
            1..=5 => "\r\n",
            6..=8 => "\r",
            _ => "\n",
        },
    );
    let asf_line = |line, with| Asf(replace_line(SMALL_ASF, line, Some(with)).into_bytes());
    let amc_line = |line, with| Amc(replace_line(&amc_text(), line, Some(with)).into_bytes());
    let truncated: String = SMALL_BVH
        .lines()
        .take(9)
        .map(|l| format!("{l}\n"))
        .collect();
    let no_hierarchy: String = SMALL_ASF
        .lines()
        .take(33)
        .map(|l| format!("{l}\n"))
        .collect();
    let no_motion: String = SMALL_BVH
        .lines()
        .take(15)
        .map(|l| format!("{l}\n"))
        .collect();

    #[rustfmt::skip]
    let cases: Vec<(&str, Input, usize, usize, ParseErrorKind)> = vec![
        ("empty file", Bvh(Vec::new()), 1, 1, unexpected("'HIERARCHY'", "end of file")),
        ("binary garbage", Bvh(b"\x00\xff\xfe\x01 junk".to_vec()), 1, 1,
            unexpected("'HIERARCHY'", "'\\u{0}\u{fffd}\u{fffd}\\u{1}'")),
        ("truncated hierarchy", Bvh(truncated.into_bytes()), 10, 1,
            unexpected("'OFFSET', 'CHANNELS', 'JOINT', 'End Site' or '}'", "end of file")),
        ("missing opening brace", Bvh(bvh_without(3)), 3, 2, unexpected("'{'", "'OFFSET'")),
        ("missing closing brace", Bvh(bvh_without(15)), 15, 1,
            unexpected("'OFFSET', 'CHANNELS', 'JOINT', 'End Site' or '}'", "'MOTION'")),
        ("unknown channel", Bvh(bvh_line(9, "\t\tCHANNELS 3 Zrotation Wrotation Yrotation")), 9, 24,
            unexpected("3 channel names", "'Wrotation'")),
        ("channel count above 6", Bvh(bvh_line(9, "\t\tCHANNELS 9 Zrotation Xrotation Yrotation")), 9, 12,
            unexpected("a channel count from 0 to 6", "'9'")),
        ("channel count above the names given", Bvh(bvh_line(9, "\t\tCHANNELS 4 Zrotation Xrotation Yrotation")),
            10, 3, unexpected("4 channel names", "'End'")),
        ("duplicate channel", Bvh(bvh_line(9, "\t\tCHANNELS 3 Zrotation Zrotation Yrotation")), 9, 24,
            invalid("channel Zrotation listed twice")),
        ("offset not a number", Bvh(bvh_line(8, "\t\tOFFSET 0 abc 0")), 8, 12, unexpected("a number", "'abc'")),
        ("joint without a name", Bvh(bvh_line(2, "ROOT")), 3, 1, unexpected("a joint name", "'{'")),
        ("end site without offset", Bvh(bvh_without(12)), 12, 3, unexpected("'OFFSET'", "'}'")),
        ("missing MOTION", Bvh(no_motion.into_bytes()), 16, 1, unexpected("'ROOT' or 'MOTION'", "end of file")),
        ("misspelt MOTION", Bvh(bvh_line(16, "MOTON")), 16, 1, unexpected("'ROOT' or 'MOTION'", "'MOTON'")),
        ("frame count not a number", Bvh(bvh_line(17, "Frames: x")), 17, 9, unexpected("a frame count", "'x'")),
        ("missing Frame Time", Bvh(bvh_without(18)), 18, 1, unexpected("'Frame Time:'", "'1'")),
        ("negative frame time", Bvh(bvh_line(18, "Frame Time: -0.1")), 18, 13,
            invalid("frame time must be positive, found '-0.1'")),
        ("zero frame time", Bvh(bvh_line(18, "Frame Time:\t0")), 18, 13,
            invalid("frame time must be positive, found '0'")),
        ("too few values on a frame line", Bvh(bvh_line(20, "1 2 3 4 5 6 7 8")), 20, 16,
            unexpected("9 values on frame 2", "the end of the line after 8")),
        ("too many values on a frame line", Bvh(bvh_line(19, "1 2 3 4 5 6 7 8 9 10")), 19, 19,
            unexpected("the end of frame 1 after 9 values", "'10'")),
        ("fewer frames than declared", Bvh(bvh_line(17, "Frames: 3")), 21, 1,
            ParseErrorKind::FrameCount { declared: 3, found: 2 }),
        ("lines after the last frame", Bvh(bvh_line(17, "Frames: 1")), 20, 1,
            ParseErrorKind::TrailingData { found: "'1 2 3 4 5 6 7 8 9' (Frames: 1)".into() }),
        ("NaN value", Bvh(bvh_line(19, "1 2 nan 4 5 6 7 8 9")), 19, 5, bad_number("'nan'")),
        ("infinite value", Bvh(bvh_line(19, "1 2 3 -inf 5 6 7 8 9")), 19, 7, bad_number("'-inf'")),
        ("huge value", Bvh(bvh_line(20, "1 2 3 4 5 6 7 8 1e9")), 20, 17, bad_number("'1e9'")),
        ("malformed number", Bvh(bvh_line(19, "1 2 3 4 1.2.3 6 7 8 9")), 19, 9, unexpected("a number", "'1.2.3'")),
        ("CR-only file, error on line 3", Bvh(cr_only.into_bytes()), 3, 1, unexpected("'{'", "'('")),
        ("CRLF file, error on a frame line", Bvh(crlf_bad), 19, 5, unexpected("a number", "'x'")),
        ("mixed line ends, error on line 9", Bvh(mixed), 9, 24, unexpected("3 channel names", "'Wrotation'")),
        ("AMC bone missing from the ASF", amc_line(7, "lhand 4"), 7, 1,
            ParseErrorKind::UnknownName { what: "bone", name: "lhand".into() }),
        ("AMC frame numbers out of order", amc_line(8, "3"), 8, 1,
            invalid("frame 3 out of order: expected frame 2")),
        ("AMC too few values for a bone", amc_line(6, "lfemur 1 2"), 6, 11,
            unexpected("3 values for 'lfemur'", "the end of the line after 2")),
        ("AMC too many values for a bone", amc_line(7, "ltibia 4 5"), 7, 10,
            unexpected("the end of the line after 1 values for 'ltibia'", "'5'")),
        ("AMC NaN value", amc_line(7, "ltibia nan"), 7, 8, bad_number("'nan'")),
        ("AMC bone before the first frame number", Amc(replace_line(&amc_text(), 4, None).into_bytes()), 4, 1,
            unexpected("a frame number", "'root'")),
        ("AMC bone twice in a frame", amc_line(7, "lfemur 4 5 6"), 7, 1,
            invalid("bone 'lfemur' appears twice in frame 1")),
        ("ASF without :hierarchy", Asf(no_hierarchy.into_bytes()), 34, 1, unexpected("':hierarchy'", "end of file")),
        ("ASF unknown angle unit", asf_line(7, "  angle grad"), 7, 9, unexpected("'deg' or 'rad'", "'grad'")),
        ("ASF unknown unit", asf_line(5, "  time 1.0"), 5, 3, unexpected("'mass', 'length' or 'angle'", "'time'")),
        ("ASF length unit not a number", asf_line(6, "  length x"), 6, 10, unexpected("a number", "'x'")),
        ("ASF hierarchy names an unknown bone", asf_line(37, "    lfemur lknee"), 37, 12,
            ParseErrorKind::UnknownName { what: "bone", name: "lknee".into() }),
        ("ASF bone without end", Asf(replace_line(SMALL_ASF, 33, None).into_bytes()), 33, 1,
            unexpected("'end' of the bone", "':hierarchy'")),
        ("ASF bad axis order", asf_line(19, "    axis 0 0 20 XYQ"), 19, 17,
            unexpected("an axis order (XYZ, ZYX, ...)", "'XYQ'")),
        ("ASF unknown dof", asf_line(31, "    dof rw"), 31, 9, unexpected("a dof (rx, ry, rz)", "'rw'")),
        ("ASF odd number of limits", asf_line(32, "    limits (-10.0 170.0 5)"), 32, 25,
            unexpected("1 (min max) limit pairs", "'5'")),
    ];
    assert!(cases.len() >= 25);
    let mut failures = Vec::new();
    for (name, input, line, column, kind) in &cases {
        match parse(input) {
            Ok(()) => failures.push(format!("{name}: accepted")),
            Err(e) => {
                let expected = ParseError {
                    line: *line,
                    column: *column,
                    kind: kind.clone(),
                };
                if e != expected {
                    failures.push(format!("{name}:\n   got {e:?}\n  want {expected:?}"));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases wrong:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn the_unmodified_small_files_parse() {
    assert!(parse(&Input::Bvh(SMALL_BVH.as_bytes().to_vec())).is_ok());
    assert!(parse(&Input::Asf(SMALL_ASF.as_bytes().to_vec())).is_ok());
    assert!(parse(&Input::Amc(SMALL_AMC.to_vec())).is_ok());
}
