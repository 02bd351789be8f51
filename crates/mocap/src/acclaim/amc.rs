//! AMC reader: numbered frames, each a set of `bone value…` lines for the bones of an ASF.

use std::collections::HashMap;

use super::asf::Lines;
use super::{Amc, AngleUnit, Asf};
use crate::number::parse_number_token;
use crate::text::parse_usize;
use crate::{ParseError, ParseErrorKind};

/// Parses an AMC file for the skeleton `asf`.
///
/// Header comments and keywords (`:FULLY-SPECIFIED`, `:DEGREES`, `:RADIANS`) come first; then
/// each frame is a line holding its number, followed by one line per bone with as many values as
/// the bone has dofs (the root: its `order`). Frame numbers must increase by one. A frame may list
/// any subset of the bones, each at most once; the others keep their previous values.
pub fn parse_amc(bytes: &[u8], asf: &Asf) -> Result<Amc, ParseError> {
    // Column of each bone's first value; slot 0 is the root, slot b + 1 bone b.
    let mut start = Vec::with_capacity(asf.bones.len() + 2);
    let mut width = asf.root.order.len();
    start.push(0);
    for b in &asf.bones {
        start.push(width);
        width += b.dof.len();
    }
    start.push(width);
    let mut slot: HashMap<&[u8], usize> = HashMap::with_capacity(asf.bones.len() + 1);
    slot.insert(b"root", 0);
    for (i, b) in asf.bones.iter().enumerate() {
        slot.insert(b.name.as_bytes(), i + 1);
    }

    let mut l = Lines::new(bytes);
    let mut angle = asf.units.angle;
    let mut values: Vec<f64> = Vec::with_capacity(bytes.len() / 8);
    let mut current = vec![0.0; width];
    // The frame in which each slot was last given, to catch a bone listed twice.
    let mut seen = vec![usize::MAX; asf.bones.len() + 1];
    let mut frame: Option<usize> = None;
    let mut first_frame = 0;
    let mut num_frames = 0;
    while l.next_line() {
        let Some(&(at, first)) = l.tokens.first() else {
            continue;
        };
        if first.starts_with(b":") {
            if frame.is_some() {
                return Err(l.unexpected(at, "a frame number or a bone line", first));
            }
            match first.to_ascii_uppercase().as_slice() {
                b":DEGREES" => angle = AngleUnit::Degrees,
                b":RADIANS" => angle = AngleUnit::Radians,
                _ => {}
            }
            continue;
        }
        if l.tokens.len() == 1
            && let Some(n) = parse_usize(first)
        {
            match frame {
                Some(prev) if n != prev + 1 => {
                    return Err(l.error(
                        at,
                        ParseErrorKind::Invalid(format!(
                            "frame {n} out of order: expected frame {}",
                            prev + 1
                        )),
                    ));
                }
                Some(_) => values.extend_from_slice(&current),
                None => first_frame = n,
            }
            frame = Some(n);
            num_frames += 1;
            continue;
        }
        let Some(n) = frame else {
            return Err(l.unexpected(at, "a frame number", first));
        };
        let Some(&s) = slot.get(first) else {
            return Err(l.error(
                at,
                ParseErrorKind::UnknownName {
                    what: "bone",
                    name: String::from_utf8_lossy(first).into_owned(),
                },
            ));
        };
        if seen[s] == num_frames {
            return Err(l.error(
                at,
                ParseErrorKind::Invalid(format!(
                    "bone '{}' appears twice in frame {n}",
                    String::from_utf8_lossy(first)
                )),
            ));
        }
        seen[s] = num_frames;
        let expected = start[s + 1] - start[s];
        let given = l.tokens.len() - 1;
        if given < expected {
            return Err(l.error(
                l.end,
                ParseErrorKind::Unexpected {
                    expected: format!("{expected} values for '{}'", String::from_utf8_lossy(first)),
                    found: format!("the end of the line after {given}"),
                },
            ));
        }
        if given > expected {
            let (xat, t) = l.tokens[expected + 1];
            return Err(l.unexpected(
                xat,
                &format!(
                    "the end of the line after {expected} values for '{}'",
                    String::from_utf8_lossy(first)
                ),
                t,
            ));
        }
        for (k, &(vat, t)) in l.tokens[1..].iter().enumerate() {
            current[start[s] + k] = parse_number_token(t).map_err(|kind| l.error(vat, kind))?;
        }
    }
    if frame.is_some() {
        values.extend_from_slice(&current);
    }
    Ok(Amc {
        first_frame,
        num_frames,
        angle,
        values,
        width,
    })
}
