//! ASF reader: `:units`, `:root`, `:bonedata` and `:hierarchy` (other sections are skipped).

use std::collections::HashMap;

use glam::DVec3;

use super::{AngleUnit, Asf, AsfBone, AsfRoot, AsfUnits, Dof};
use crate::euler::EulerOrder;
use crate::number::parse_number_token;
use crate::text::{Cursor, parse_usize};
use crate::{ParseError, ParseErrorKind};

/// Splits Acclaim text into lines of tokens: whitespace and parentheses separate tokens, `#`
/// starts a comment that runs to the end of the line. Works on bytes, so comments need not be
/// UTF-8.
pub(crate) struct Lines<'a> {
    pub(crate) cursor: Cursor<'a>,
    pub(crate) tokens: Vec<(usize, &'a [u8])>,
    /// Offset of the end of the current line (its line break, or the end of the input).
    pub(crate) end: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Lines {
            cursor: Cursor::new(bytes),
            tokens: Vec::new(),
            end: 0,
        }
    }

    /// Moves to the next line; false at the end of the input.
    pub(crate) fn next_line(&mut self) -> bool {
        let c = &mut self.cursor;
        if c.at_eof() {
            return false;
        }
        self.tokens.clear();
        let b = c.bytes;
        let mut p = c.pos;
        let mut comment = false;
        while p < b.len() && b[p] != b'\n' && b[p] != b'\r' {
            let ch = b[p];
            if ch == b'#' {
                comment = true;
            }
            if comment || crate::text::is_blank(ch) || ch == b'(' || ch == b')' {
                p += 1;
                continue;
            }
            let start = p;
            while p < b.len() && !crate::text::is_space(b[p]) && !matches!(b[p], b'(' | b')' | b'#')
            {
                p += 1;
            }
            self.tokens.push((start, &b[start..p]));
        }
        self.end = p;
        c.pos = p;
        c.next_line();
        true
    }

    pub(crate) fn error(&self, offset: usize, kind: ParseErrorKind) -> ParseError {
        self.cursor.error_at(offset, kind)
    }

    pub(crate) fn unexpected(&self, offset: usize, expected: &str, found: &[u8]) -> ParseError {
        self.cursor.unexpected(offset, expected, found)
    }

    /// Token `i` of the line, or an error at the line end saying what was expected.
    pub(crate) fn token(&self, i: usize, expected: &str) -> Result<(usize, &'a [u8]), ParseError> {
        self.tokens.get(i).copied().ok_or_else(|| {
            self.cursor.error_at(
                self.end,
                ParseErrorKind::Unexpected {
                    expected: expected.into(),
                    found: "end of line".into(),
                },
            )
        })
    }

    /// Token `i` as a number.
    pub(crate) fn number(&self, i: usize) -> Result<f64, ParseError> {
        let (at, t) = self.token(i, "a number")?;
        parse_number_token(t).map_err(|kind| self.error(at, kind))
    }

    /// Error unless the line has exactly `n` tokens.
    pub(crate) fn expect_len(&self, n: usize, what: &str) -> Result<(), ParseError> {
        match self.tokens.get(n) {
            Some(&(at, t)) => {
                Err(self.unexpected(at, &format!("the end of the line after {what}"), t))
            }
            None => Ok(()),
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    None,
    Skip,
    Units,
    Root,
    BoneData,
    Hierarchy,
    Done,
}

/// Parses an ASF file.
pub fn parse_asf(bytes: &[u8]) -> Result<Asf, ParseError> {
    let mut l = Lines::new(bytes);
    let mut section = Section::None;
    let mut units = AsfUnits::default();
    let mut root = AsfRoot::default();
    let mut name = String::new();
    let mut bones: Vec<AsfBone> = Vec::new();
    let mut bone: Option<(usize, AsfBone)> = None;
    let mut limits_needed = 0usize;
    let mut by_name: HashMap<String, usize> = HashMap::new();
    let mut hierarchy_open = false;
    let mut has_parent: Vec<bool> = Vec::new();
    let mut root_children = Vec::new();
    let mut children: Vec<Vec<usize>> = Vec::new();
    let mut hierarchy_end = 0;

    while l.next_line() {
        let Some(&(at, first)) = l.tokens.first() else {
            continue;
        };
        if first.starts_with(b":") {
            if bone.is_some() {
                return Err(l.unexpected(at, "'end' of the bone", first));
            }
            if section == Section::Hierarchy {
                return Err(l.unexpected(at, "'end' of the hierarchy", first));
            }
            if section == Section::Done {
                // Sections after the hierarchy (rare) are skipped.
                section = Section::Skip;
                continue;
            }
            section = match first {
                b":version" | b":documentation" => Section::Skip,
                b":name" => {
                    name = l.tokens[1..]
                        .iter()
                        .map(|(_, t)| String::from_utf8_lossy(t))
                        .collect::<Vec<_>>()
                        .join(" ");
                    Section::Skip
                }
                b":units" => Section::Units,
                b":root" => Section::Root,
                b":bonedata" => Section::BoneData,
                b":hierarchy" => {
                    children = vec![Vec::new(); bones.len()];
                    has_parent = vec![false; bones.len()];
                    Section::Hierarchy
                }
                _ => Section::Skip,
            };
            continue;
        }
        match section {
            Section::None => return Err(l.unexpected(at, "a ':keyword' section", first)),
            Section::Skip | Section::Done => {}
            Section::Units => {
                let (vat, v) = l.token(1, "a value")?;
                match first {
                    b"mass" => units.mass = positive(&l, 1)?,
                    b"length" => units.length = positive(&l, 1)?,
                    b"angle" => {
                        units.angle = match v.to_ascii_lowercase().as_slice() {
                            b"deg" | b"degree" | b"degrees" => AngleUnit::Degrees,
                            b"rad" | b"radian" | b"radians" => AngleUnit::Radians,
                            _ => return Err(l.unexpected(vat, "'deg' or 'rad'", v)),
                        }
                    }
                    _ => return Err(l.unexpected(at, "'mass', 'length' or 'angle'", first)),
                }
                l.expect_len(2, "the unit")?;
            }
            Section::Root => match first {
                b"order" => {
                    root.order.clear();
                    for &(dat, d) in &l.tokens[1..] {
                        let dof = Dof::from_name(d)
                            .ok_or_else(|| l.unexpected(dat, "a root dof (TX … RZ)", d))?;
                        if root.order.contains(&dof) {
                            return Err(l.unexpected(dat, "each root dof once", d));
                        }
                        root.order.push(dof);
                    }
                }
                b"axis" => {
                    root.axis = order(&l, 1)?;
                    l.expect_len(2, "the axis order")?;
                }
                b"position" => root.position = vec3(&l, 1)?,
                b"orientation" => root.orientation = vec3(&l, 1)?,
                _ => {
                    return Err(l.unexpected(
                        at,
                        "'order', 'axis', 'position' or 'orientation'",
                        first,
                    ));
                }
            },
            Section::BoneData => {
                let Some((begin_at, b)) = bone.as_mut() else {
                    if first != b"begin" {
                        return Err(l.unexpected(at, "'begin'", first));
                    }
                    bone = Some((at, new_bone()));
                    continue;
                };
                if limits_needed > 0 {
                    limit_values(&l, 0, &mut b.limits, &mut limits_needed)?;
                    continue;
                }
                match first {
                    b"id" => {
                        let (iat, t) = l.token(1, "a bone id")?;
                        let id = parse_usize(t)
                            .and_then(|v| u32::try_from(v).ok())
                            .ok_or_else(|| l.unexpected(iat, "a bone id", t))?;
                        b.id = Some(id);
                    }
                    b"name" => {
                        let (nat, t) = l.token(1, "a bone name")?;
                        let n = String::from_utf8_lossy(t).into_owned();
                        if n == "root" || by_name.contains_key(&n) {
                            return Err(l.error(
                                nat,
                                ParseErrorKind::Invalid(format!("bone name '{n}' used twice")),
                            ));
                        }
                        b.name = n;
                    }
                    b"direction" => b.direction = vec3(&l, 1)?,
                    b"length" => b.length = l.number(1)?,
                    b"axis" => {
                        b.axis = vec3(&l, 1)?;
                        b.axis_order = order(&l, 4)?;
                    }
                    b"dof" => {
                        b.dof.clear();
                        for &(dat, d) in &l.tokens[1..] {
                            let dof = Dof::from_name(d)
                                .ok_or_else(|| l.unexpected(dat, "a dof (rx, ry, rz)", d))?;
                            if !dof.is_rotation() {
                                return Err(l.error(
                                    dat,
                                    ParseErrorKind::Invalid(
                                        "translation dofs on bones are not supported".into(),
                                    ),
                                ));
                            }
                            if b.dof.contains(&dof) {
                                return Err(l.unexpected(dat, "each dof once", d));
                            }
                            b.dof.push(dof);
                        }
                    }
                    b"limits" => {
                        b.limits.clear();
                        limits_needed = b.dof.len();
                        limit_values(&l, 1, &mut b.limits, &mut limits_needed)?;
                    }
                    b"bodymass" | b"cofmass" => {}
                    b"end" => {
                        let begin_at = *begin_at;
                        let Some((_, done)) = bone.take() else {
                            continue;
                        };
                        if done.name.is_empty() {
                            return Err(l.error(
                                begin_at,
                                ParseErrorKind::Invalid("bone without a name".into()),
                            ));
                        }
                        by_name.insert(done.name.clone(), bones.len());
                        bones.push(done);
                    }
                    _ => {
                        return Err(l.unexpected(
                            at,
                            "a bone field (id, name, direction, length, axis, dof, limits) or 'end'",
                            first,
                        ));
                    }
                }
            }
            Section::Hierarchy => {
                if !hierarchy_open {
                    if first != b"begin" {
                        return Err(l.unexpected(at, "'begin'", first));
                    }
                    hierarchy_open = true;
                    continue;
                }
                if first == b"end" {
                    hierarchy_end = at;
                    section = Section::Done;
                    continue;
                }
                let lookup = |at: usize, t: &[u8]| -> Result<Option<usize>, ParseError> {
                    if t == b"root" {
                        return Ok(None);
                    }
                    let n = String::from_utf8_lossy(t);
                    by_name.get(n.as_ref()).copied().map(Some).ok_or_else(|| {
                        l.error(
                            at,
                            ParseErrorKind::UnknownName {
                                what: "bone",
                                name: n.into(),
                            },
                        )
                    })
                };
                let parent = lookup(at, first)?;
                for &(cat, t) in &l.tokens[1..] {
                    let Some(child) = lookup(cat, t)? else {
                        return Err(l.unexpected(cat, "a bone name", t));
                    };
                    if has_parent[child] {
                        return Err(l.error(
                            cat,
                            ParseErrorKind::Invalid(format!(
                                "bone '{}' has a second parent",
                                bones[child].name
                            )),
                        ));
                    }
                    has_parent[child] = true;
                    bones[child].parent = parent;
                    match parent {
                        Some(p) => children[p].push(child),
                        None => root_children.push(child),
                    }
                }
            }
        }
    }
    let eof = bytes.len();
    if bone.is_some() {
        return Err(l.unexpected(eof, "'end' of the bone", b""));
    }
    match section {
        Section::Done => {}
        Section::Hierarchy => return Err(l.unexpected(eof, "'end' of the hierarchy", b"")),
        _ => return Err(l.unexpected(eof, "':hierarchy'", b"")),
    }
    // Every bone must hang from the root (this also rules out cycles).
    let mut reached = vec![false; bones.len()];
    let mut stack = root_children.clone();
    while let Some(b) = stack.pop() {
        if !reached[b] {
            reached[b] = true;
            stack.extend_from_slice(&children[b]);
        }
    }
    if let Some(b) = reached.iter().position(|r| !r) {
        return Err(l.error(
            hierarchy_end,
            ParseErrorKind::Invalid(format!(
                "bone '{}' is not connected to the root",
                bones[b].name
            )),
        ));
    }
    Ok(Asf {
        name,
        units,
        root,
        bones,
        root_children,
        children,
    })
}

fn new_bone() -> AsfBone {
    AsfBone {
        id: None,
        name: String::new(),
        direction: DVec3::ZERO,
        length: 0.0,
        axis: DVec3::ZERO,
        axis_order: EulerOrder::XYZ,
        dof: Vec::new(),
        limits: Vec::new(),
        parent: None,
    }
}

fn positive(l: &Lines<'_>, i: usize) -> Result<f64, ParseError> {
    let v = l.number(i)?;
    if v <= 0.0 {
        let (at, t) = l.token(i, "a positive number")?;
        return Err(l.unexpected(at, "a positive number", t));
    }
    Ok(v)
}

fn vec3(l: &Lines<'_>, i: usize) -> Result<DVec3, ParseError> {
    Ok(DVec3::new(l.number(i)?, l.number(i + 1)?, l.number(i + 2)?))
}

fn order(l: &Lines<'_>, i: usize) -> Result<EulerOrder, ParseError> {
    let (at, t) = l.token(i, "an axis order (XYZ, ZYX, ...)")?;
    std::str::from_utf8(t)
        .ok()
        .and_then(EulerOrder::from_name)
        .ok_or_else(|| l.unexpected(at, "an axis order (XYZ, ZYX, ...)", t))
}

/// Reads `(min max)` pairs from token `from` on; `needed` counts the pairs still missing.
fn limit_values(
    l: &Lines<'_>,
    from: usize,
    limits: &mut Vec<(f64, f64)>,
    needed: &mut usize,
) -> Result<(), ParseError> {
    let values = &l.tokens[from.min(l.tokens.len())..];
    if !values.len().is_multiple_of(2) || values.len() / 2 > *needed {
        let (at, t) = values.last().copied().unwrap_or((l.end, b""));
        return Err(l.unexpected(at, &format!("{} (min max) limit pairs", *needed), t));
    }
    let limit = |&(at, t): &(usize, &[u8])| -> Result<f64, ParseError> {
        match t.to_ascii_lowercase().as_slice() {
            b"inf" | b"+inf" => Ok(f64::INFINITY),
            b"-inf" => Ok(f64::NEG_INFINITY),
            _ => parse_number_token(t).map_err(|kind| l.error(at, kind)),
        }
    };
    for pair in values.chunks_exact(2) {
        limits.push((limit(&pair[0])?, limit(&pair[1])?));
        *needed -= 1;
    }
    Ok(())
}
