//! TRC reader and writer — the tab-separated marker text format of Motion Analysis and OpenSim:
//! a `PathFileType` line, a line of header keys (`DataRate … NumFrames NumMarkers Units …`) and
//! their values, a `Frame# Time NAME…` line, an `X1 Y1 Z1 …` line, then one row per frame.
//!
//! Fields are split on tabs when a line has any (so an empty field, a gap, keeps its place), else
//! on spaces. A gap is an empty field or `NaN`; a marker is missing when any of its three fields
//! is. Rows may be shorter than the header says (trailing gaps).

use glam::DVec3;

use super::{MarkerData, bare_name, unit_m};
use crate::{ParseError, ParseErrorKind};

/// One field of a line: its text and 1-based column (in characters).
struct Field<'a> {
    text: &'a str,
    column: usize,
}

fn fields(line: &str) -> Vec<Field<'_>> {
    let tabbed = line.contains('\t');
    let mut out = Vec::new();
    let mut column = 1;
    if tabbed {
        for part in line.split('\t') {
            let lead = part.len() - part.trim_start().len();
            out.push(Field {
                text: part.trim(),
                column: column + part[..lead].chars().count(),
            });
            column += part.chars().count() + 1;
        }
    } else {
        let mut start = None;
        for (i, (byte, c)) in line.char_indices().enumerate() {
            match (c.is_whitespace(), start) {
                (false, None) => start = Some((byte, i + 1)),
                (true, Some((b0, col))) => {
                    out.push(Field {
                        text: &line[b0..byte],
                        column: col,
                    });
                    start = None;
                }
                _ => {}
            }
        }
        if let Some((b0, col)) = start {
            out.push(Field {
                text: &line[b0..],
                column: col,
            });
        }
    }
    out
}

/// Parses a TRC file (positions converted to metres; taken as Y up).
pub fn parse_trc(text: &str) -> Result<MarkerData, ParseError> {
    let lines: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    let line = |i: usize| lines.get(i).copied().unwrap_or("");
    let eof = |i: usize, expected: &str| ParseError::unexpected(i + 1, 1, expected, "end of file");

    let first = fields(line(0));
    if first.first().is_none_or(|f| f.text != "PathFileType") {
        let found = first.first().map_or("end of line", |f| f.text);
        return Err(ParseError::unexpected(
            1,
            1,
            "'PathFileType'",
            format!("'{found}'"),
        ));
    }
    if lines.len() < 5 {
        return Err(eof(lines.len(), "the TRC header (5 lines)"));
    }
    let keys = fields(line(1));
    let values = fields(line(2));
    let value = |key: &str| -> Result<&Field<'_>, ParseError> {
        let k = keys
            .iter()
            .position(|f| f.text.eq_ignore_ascii_case(key))
            .ok_or_else(|| ParseError::unexpected(2, 1, format!("a '{key}' header key"), "none"))?;
        values.get(k).filter(|f| !f.text.is_empty()).ok_or_else(|| {
            ParseError::unexpected(3, 1, format!("a value for '{key}'"), "end of line")
        })
    };
    let number = |key: &str| -> Result<f64, ParseError> {
        let f = value(key)?;
        f.text
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| ParseError::unexpected(3, f.column, "a number", format!("'{}'", f.text)))
    };
    let rate = number("DataRate")?;
    if rate <= 0.0 {
        let f = value("DataRate")?;
        return Err(ParseError::unexpected(
            3,
            f.column,
            "a positive rate",
            f.text,
        ));
    }
    let declared_frames = number("NumFrames")?;
    let declared_markers = number("NumMarkers")?;
    let units = value("Units")?;
    let unit = unit_m(units.text).ok_or_else(|| {
        ParseError::unexpected(
            3,
            units.column,
            "a unit (mm, cm, m, in)",
            format!("'{}'", units.text),
        )
    })?;

    let name_fields = fields(line(3));
    if name_fields
        .first()
        .is_none_or(|f| !f.text.starts_with("Frame"))
    {
        return Err(ParseError::unexpected(4, 1, "'Frame#'", "something else"));
    }
    let names: Vec<String> = name_fields
        .iter()
        .skip(2)
        .filter(|f| !f.text.is_empty())
        .map(|f| f.text.to_string())
        .collect();
    if names.len() as f64 != declared_markers {
        return Err(ParseError::unexpected(
            4,
            1,
            format!("{declared_markers} marker names (NumMarkers)"),
            format!("{} names", names.len()),
        ));
    }

    let mut frames = Vec::new();
    for (i, &row) in lines.iter().enumerate().skip(5) {
        if row.trim().is_empty() {
            continue;
        }
        let f = fields(row);
        let mut out = Vec::with_capacity(names.len());
        for m in 0..names.len() {
            let mut xyz = [0.0; 3];
            let mut gap = false;
            for (k, c) in xyz.iter_mut().enumerate() {
                match f.get(2 + 3 * m + k) {
                    None => gap = true,
                    Some(field) if field.text.is_empty() => gap = true,
                    Some(field) if field.text.eq_ignore_ascii_case("nan") => gap = true,
                    Some(field) => {
                        let v: f64 = field.text.parse().map_err(|_| {
                            ParseError::unexpected(
                                i + 1,
                                field.column,
                                "a number",
                                format!("'{}'", field.text),
                            )
                        })?;
                        if !v.is_finite() || v.abs() > crate::MAX_MAGNITUDE {
                            return Err(ParseError {
                                line: i + 1,
                                column: field.column,
                                kind: ParseErrorKind::BadNumber {
                                    found: field.text.to_string(),
                                },
                            });
                        }
                        *c = v;
                    }
                }
            }
            out.push((!gap).then(|| DVec3::from_array(xyz) * unit));
        }
        if let Some(extra) = f.get(2 + 3 * names.len()).filter(|x| !x.text.is_empty()) {
            return Err(ParseError::unexpected(
                i + 1,
                extra.column,
                format!("{} values after Frame# and Time", 3 * names.len()),
                format!("more, starting '{}'", extra.text),
            ));
        }
        frames.push(out);
    }
    if frames.len() as f64 != declared_frames {
        return Err(ParseError {
            line: lines.len(),
            column: 1,
            kind: ParseErrorKind::FrameCount {
                declared: declared_frames.max(0.0) as usize,
                found: frames.len(),
            },
        });
    }
    Ok(MarkerData {
        names,
        frame_rate_hz: rate,
        source_unit_m: unit,
        frames,
    })
}

/// Writes marker data as TRC text in millimetres (tab-separated; gaps as empty fields; names
/// without their subject prefix).
pub fn write_trc(data: &MarkerData, file_name: &str) -> String {
    use std::fmt::Write;
    let n = data.num_markers();
    let mut s = String::new();
    let _ = writeln!(s, "PathFileType\t4\t(X/Y/Z)\t{file_name}");
    s.push_str(
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n",
    );
    let (rate, frames) = (data.frame_rate_hz, data.num_frames());
    let _ = writeln!(s, "{rate}\t{rate}\t{frames}\t{n}\tmm\t{rate}\t1\t{frames}");
    s.push_str("Frame#\tTime");
    for name in &data.names {
        let _ = write!(s, "\t{}\t\t", bare_name(name));
    }
    s.push_str("\n\t");
    for m in 1..=n {
        let _ = write!(s, "\tX{m}\tY{m}\tZ{m}");
    }
    s.push_str("\n\n");
    for (f, row) in data.frames.iter().enumerate() {
        let _ = write!(s, "{}\t{}", f + 1, f as f64 / rate);
        for p in row {
            match p {
                Some(p) => {
                    let p = *p * 1000.0;
                    let _ = write!(s, "\t{}\t{}\t{}", p.x, p.y, p.z);
                }
                None => s.push_str("\t\t\t"),
            }
        }
        s.push('\n');
    }
    s
}
