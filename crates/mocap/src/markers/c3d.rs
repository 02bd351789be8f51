//! C3D reader — the format as documented by Motion Lab Systems, "The C3D File Format: A
//! Technical User Guide" (c3d.org): a 512-byte header, a parameter section of groups and
//! parameters, then per frame the 3D points (x, y, z, residual word) and analog samples.
//!
//! Only what marker work needs is read: the point count, frames, rate, scale, data start,
//! `POINT:LABELS` (and `LABELS2`… for more than 255 points), `POINT:UNITS` and `POINT:Y_SCREEN`.
//! Integer (scale > 0) and float (scale < 0) storage; Intel (little-endian IEEE), DEC (little-endian
//! words, VAX F floats) and MIPS (big-endian IEEE) processor types. Analog data is skipped.

use std::collections::HashMap;

use glam::DVec3;

use super::{BinaryError, MarkerData, unit_m};

/// Byte order and float encoding, from the parameter section's processor byte.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Processor {
    Intel,
    Dec,
    Mips,
}

/// A parameter's value, as stored.
#[derive(Clone, Debug)]
enum Value {
    Chars { dims: Vec<usize>, bytes: Vec<u8> },
    Ints(Vec<i64>),
    Floats(Vec<f64>),
}

/// Most points a file can declare (POINT:USED is a 16-bit word).
const MAX_POINTS: usize = 65_535;

/// Bounds-checked reads at absolute offsets.
struct Bytes<'a> {
    data: &'a [u8],
    proc: Processor,
}

fn err(offset: usize, expected: impl Into<String>, found: impl Into<String>) -> BinaryError {
    BinaryError {
        offset: offset as u64,
        expected: expected.into(),
        found: found.into(),
    }
}

impl Bytes<'_> {
    fn slice(&self, at: usize, len: usize, what: &str) -> Result<&[u8], BinaryError> {
        at.checked_add(len)
            .and_then(|end| self.data.get(at..end))
            .ok_or_else(|| err(at, format!("{len} bytes of {what}"), "end of file"))
    }

    fn u8(&self, at: usize, what: &str) -> Result<u8, BinaryError> {
        Ok(self.slice(at, 1, what)?[0])
    }

    fn i8(&self, at: usize, what: &str) -> Result<i8, BinaryError> {
        Ok(self.u8(at, what)? as i8)
    }

    fn i16(&self, at: usize, what: &str) -> Result<i16, BinaryError> {
        let b = self.slice(at, 2, what)?;
        Ok(match self.proc {
            Processor::Mips => i16::from_be_bytes([b[0], b[1]]),
            _ => i16::from_le_bytes([b[0], b[1]]),
        })
    }

    fn u16(&self, at: usize, what: &str) -> Result<u16, BinaryError> {
        Ok(self.i16(at, what)? as u16)
    }

    fn f32(&self, at: usize, what: &str) -> Result<f64, BinaryError> {
        let b = self.slice(at, 4, what)?;
        Ok(match self.proc {
            Processor::Intel => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Processor::Mips => f32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64,
            // VAX F: the 16-bit words are swapped relative to IEEE little-endian and the
            // exponent bias is larger by 2 (a factor of 4); zero exponent means zero.
            Processor::Dec => {
                if b[1] & 0x7f == 0 && b[0] & 0x80 == 0 {
                    0.0
                } else {
                    f32::from_le_bytes([b[2], b[3], b[0], b[1]]) as f64 / 4.0
                }
            }
        })
    }
}

/// Reads a C3D file's points into [`MarkerData`] (metres, Y up, gaps as `None`).
pub fn parse_c3d(data: &[u8]) -> Result<MarkerData, BinaryError> {
    // The header's first byte points at the parameter section (1-based 512-byte blocks); the
    // processor type sits in that section's fourth byte and decides how the header is read.
    let first = Bytes {
        data,
        proc: Processor::Intel,
    };
    let param_block = first.u8(0, "the header")? as usize;
    let key = first.u8(1, "the header")?;
    if key != 0x50 {
        return Err(err(1, "the C3D key byte 0x50", format!("0x{key:02x}")));
    }
    if param_block == 0 {
        return Err(err(0, "a parameter block number of 1 or more", "0"));
    }
    let param_start = (param_block - 1) * 512;
    let proc_at = param_start + 3;
    let proc = match first.u8(proc_at, "the parameter section header")? {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        p => {
            return Err(err(
                proc_at,
                "a processor type 84 (Intel), 85 (DEC) or 86 (MIPS)",
                p.to_string(),
            ));
        }
    };
    let b = Bytes { data, proc };

    let header_points = b.u16(2, "the header")? as usize;
    let analog_per_frame = b.u16(4, "the header")? as usize;
    let first_frame = b.u16(6, "the header")? as usize;
    let last_frame = b.u16(8, "the header")? as usize;
    let header_scale = b.f32(12, "the header")?;
    let header_data_start = b.u16(16, "the header")? as usize;
    let header_rate = b.f32(20, "the header")?;

    let params = read_parameters(&b, param_start)?;
    let get = |name: &str| params.get(&("POINT".to_string(), name.to_string()));
    let number = |name: &str| -> Option<f64> {
        match get(name)? {
            Value::Ints(v) => v.first().map(|&x| x as f64),
            Value::Floats(v) => v.first().copied(),
            Value::Chars { .. } => None,
        }
    };

    let points = number("USED").map_or(header_points, |n| n.max(0.0) as usize);
    // POINT:USED is a 16-bit word; a float USED of billions made the reader allocate that many
    // labels (found by fuzzing).
    if points > MAX_POINTS {
        return Err(err(
            2,
            format!("a point count of at most {MAX_POINTS}"),
            points.to_string(),
        ));
    }
    let scale = number("SCALE").unwrap_or(header_scale);
    let rate = number("RATE").unwrap_or(header_rate);
    let data_start = number("DATA_START")
        .map(|n| n as i64 as u16 as usize)
        .unwrap_or(header_data_start);
    let header_frames = (last_frame + 1).saturating_sub(first_frame);
    // POINT:FRAMES is a signed 16-bit word that some writers store unsigned; LONG_FRAMES (a float)
    // holds counts past 65535.
    let frames = number("LONG_FRAMES")
        .map(|n| n as usize)
        .or_else(|| number("FRAMES").map(|n| n as i64 as u16 as usize))
        .unwrap_or(header_frames);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(err(20, "a positive frame rate", format!("{rate}")));
    }
    if !scale.is_finite() || scale == 0.0 {
        return Err(err(12, "a non-zero point scale", format!("{scale}")));
    }
    if data_start == 0 {
        return Err(err(16, "a data start block of 1 or more", "0"));
    }

    let unit = match get("UNITS") {
        Some(Value::Chars { bytes, .. }) => {
            let text = String::from_utf8_lossy(bytes).trim().to_string();
            unit_m(&text).unwrap_or(0.001)
        }
        _ => 0.001,
    };
    let y_up = match get("Y_SCREEN") {
        Some(Value::Chars { bytes, .. }) => {
            let t = String::from_utf8_lossy(bytes).trim().to_ascii_uppercase();
            t.ends_with('Y')
        }
        _ => false,
    };

    let mut names = Vec::with_capacity(points);
    for key in ["LABELS", "LABELS2", "LABELS3", "LABELS4"] {
        if let Some(Value::Chars { dims, bytes }) = get(key) {
            let width = dims.first().copied().unwrap_or(0).max(1);
            for chunk in bytes.chunks(width) {
                names.push(String::from_utf8_lossy(chunk).trim().to_string());
            }
        }
    }
    names.truncate(points);
    while names.len() < points {
        names.push(format!("M{:03}", names.len() + 1));
    }

    let float = scale < 0.0;
    let word = if float { 4 } else { 2 };
    let frame_bytes = (points * 4 + analog_per_frame) * word;
    // Frames of nothing would be read without end from a huge LONG_FRAMES.
    if frame_bytes == 0 && frames > 0 {
        return Err(err(
            2,
            "at least one point or analog channel per frame",
            "none",
        ));
    }
    let start = (data_start - 1) * 512;
    let mut out = Vec::with_capacity(frames.min(data.len() / frame_bytes.max(1) + 1));
    for f in 0..frames {
        let at = start + f * frame_bytes;
        let mut row = Vec::with_capacity(points);
        for m in 0..points {
            let p = at + m * 4 * word;
            let what = "point data";
            let (x, y, z, residual) = if float {
                (
                    b.f32(p, what)?,
                    b.f32(p + 4, what)?,
                    b.f32(p + 8, what)?,
                    b.f32(p + 12, what)?,
                )
            } else {
                let s = scale;
                (
                    b.i16(p, what)? as f64 * s,
                    b.i16(p + 2, what)? as f64 * s,
                    b.i16(p + 4, what)? as f64 * s,
                    b.i16(p + 6, what)? as f64,
                )
            };
            if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                return Err(err(p, "a finite coordinate", format!("{x} {y} {z}")));
            }
            let gap = residual < 0.0 || (x == 0.0 && y == 0.0 && z == 0.0);
            row.push((!gap).then(|| {
                let v = DVec3::new(x, y, z) * unit;
                if y_up { v } else { DVec3::new(v.x, v.z, -v.y) }
            }));
        }
        out.push(row);
    }

    Ok(MarkerData {
        names,
        frame_rate_hz: rate,
        source_unit_m: unit,
        frames: out,
    })
}

/// Reads every parameter of the parameter section into `(GROUP, NAME) → value` (upper case).
fn read_parameters(
    b: &Bytes<'_>,
    param_start: usize,
) -> Result<HashMap<(String, String), Value>, BinaryError> {
    let blocks = b.u8(param_start + 2, "the parameter section header")? as usize;
    let end = param_start + blocks.max(1) * 512;
    // Keyed by the group number, the record id's magnitude (a group's id is negative; -128 has
    // no positive counterpart, and negating it overflowed: found by fuzzing).
    let mut groups: HashMap<u8, String> = HashMap::new();
    let mut pending: Vec<(i8, String, Value)> = Vec::new();
    let mut at = param_start + 4;
    while at + 2 <= end.min(b.data.len()) {
        let name_len = b.i8(at, "a parameter record")?.unsigned_abs() as usize;
        let id = b.i8(at + 1, "a parameter record")?;
        if name_len == 0 || id == 0 {
            break;
        }
        let name_at = at + 2;
        let name = String::from_utf8_lossy(b.slice(name_at, name_len, "a parameter name")?)
            .trim()
            .to_ascii_uppercase();
        let next_at = name_at + name_len;
        let next = b.i16(next_at, "a parameter record offset")?;
        let body = next_at + 2;
        if id < 0 {
            groups.insert(id.unsigned_abs(), name);
        } else {
            let kind = b.i8(body, "a parameter type")?;
            let ndims = b.u8(body + 1, "a parameter dimension count")? as usize;
            let dims: Vec<usize> = b
                .slice(body + 2, ndims, "parameter dimensions")?
                .iter()
                .map(|&d| d as usize)
                .collect();
            // Up to 255 dimensions of up to 255 each: the product can overflow, and any count
            // beyond the file's length cannot be there (found by fuzzing).
            let count = dims
                .iter()
                .try_fold(1usize, |n, &d| n.checked_mul(d))
                .filter(|&n| n <= b.data.len())
                .ok_or_else(|| {
                    err(
                        body + 1,
                        "parameter dimensions whose product fits in the file",
                        format!("{dims:?}"),
                    )
                })?;
            let data_at = body + 2 + ndims;
            let value = match kind {
                -1 => Value::Chars {
                    dims: dims.clone(),
                    bytes: b.slice(data_at, count, "parameter characters")?.to_vec(),
                },
                1 => Value::Ints(
                    b.slice(data_at, count, "parameter bytes")?
                        .iter()
                        .map(|&x| x as i64)
                        .collect(),
                ),
                2 => Value::Ints(
                    (0..count)
                        .map(|k| b.i16(data_at + 2 * k, "parameter integers").map(i64::from))
                        .collect::<Result<_, _>>()?,
                ),
                4 => Value::Floats(
                    (0..count)
                        .map(|k| b.f32(data_at + 4 * k, "parameter floats"))
                        .collect::<Result<_, _>>()?,
                ),
                k => {
                    return Err(err(
                        body,
                        "a parameter type of -1, 1, 2 or 4",
                        k.to_string(),
                    ));
                }
            };
            pending.push((id, name, value));
        }
        if next <= 0 {
            break;
        }
        at = next_at + next as usize;
    }
    let mut out = HashMap::new();
    for (id, name, value) in pending {
        if let Some(group) = groups.get(&id.unsigned_abs()) {
            out.insert((group.clone(), name), value);
        }
    }
    Ok(out)
}
