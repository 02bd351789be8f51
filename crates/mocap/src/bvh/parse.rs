//! BVH reader: HIERARCHY (ROOT / JOINT / End Site, any channels per joint, several roots) and
//! MOTION, in one pass over the bytes.
//!
//! The MOTION section is the bulk of every file, so it is read by a tight loop: a byte offset, a
//! hand-written float parser ([`crate::number`]), and the line and column computed only when an
//! error is reported. Each frame is one line; values on it are separated by spaces or tabs, blank
//! lines between frames are skipped. Lines of the usual shape are read two at a time (see
//! [`read_two_frames`]); anything else, errors included, one at a time ([`read_frame`]).
//!
//! Two stages: text to channel values ([`parse_bvh_channels`] stops there, into one pre-sized
//! matrix), and channel values to a [`Clip`] ([`parse_bvh`] converts blocks of frames while they
//! are in cache: half-angle sines and cosines of a whole block in one vectorized loop, then the
//! closed-form quaternion of each joint).

use glam::{DQuat, DVec3};

use super::BvhOptions;
use crate::euler::{Axis, EulerOrder};
use crate::number::{self, MAX_MAGNITUDE, number_error};
use crate::text::{Cursor, is_blank, is_space, parse_usize, quote};
use crate::units::{detect_unit_m, rest_extent};
use crate::{Animation, Channel, Clip, Joint, ParseError, ParseErrorKind, Skeleton};

/// Where the per-frame values of one joint go: up to three rotation channels (in multiplication
/// order) and up to three position channels, as column indices into a frame line.
#[derive(Clone, Copy, Debug)]
struct JointPlan {
    rot: [(Axis, u32); 3],
    num_rot: u8,
    pos: [(u8, u32); 3],
    num_pos: u8,
    /// Set when the joint has all three rotation channels: the closed-form conversion.
    order: Option<EulerOrder>,
    offset_m: DVec3,
}

/// Parses a BVH file. See [`BvhOptions`] for unit handling and lenient reading.
pub fn parse_bvh(text: &str, options: &BvhOptions) -> Result<Animation, ParseError> {
    parse_bvh_bytes(text.as_bytes(), options)
}

/// Parses a BVH file given as bytes (names that are not UTF-8 are decoded lossily).
pub fn parse_bvh_bytes(bytes: &[u8], options: &BvhOptions) -> Result<Animation, ParseError> {
    let (mut c, header) = parse_header(bytes, options)?;
    let mut warnings = Vec::new();
    let clip = parse_frames(&mut c, &header, options, &mut warnings)?;
    Ok(Animation {
        skeleton: header.skeleton,
        clip,
        warnings,
    })
}

/// The MOTION values of a BVH file as written, before any conversion: what
/// [`parse_bvh_channels`] returns. [`BvhChannels::to_clip`] gives the [`Clip`] that
/// [`parse_bvh`] would.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhChannels {
    /// The hierarchy, offsets in metres (as in [`Animation::skeleton`]);
    /// `skeleton.source_unit_m` converts the position values below to metres.
    pub skeleton: Skeleton,
    /// Seconds between frames.
    pub frame_time_s: f64,
    /// Frame-major: frame `f` is `values[f * n..(f + 1) * n]` with `n =
    /// skeleton.channel_count()`, in the order of the joints' channel lists; positions in file
    /// units, rotations in degrees.
    pub values: Vec<f64>,
    /// Problems tolerated by [`BvhOptions::lenient`] reading.
    pub warnings: Vec<ParseError>,
}

impl BvhChannels {
    /// Values per frame.
    pub fn num_channels(&self) -> usize {
        self.skeleton.channel_count()
    }

    /// Number of frames.
    pub fn num_frames(&self) -> usize {
        self.values
            .len()
            .checked_div(self.num_channels())
            .unwrap_or(0)
    }

    /// The values of `frame`.
    pub fn frame(&self, frame: usize) -> &[f64] {
        let n = self.num_channels();
        &self.values[frame * n..(frame + 1) * n]
    }

    /// Local rotations and translations in metres: the clip [`parse_bvh`] returns for the same
    /// file.
    pub fn to_clip(&self) -> Clip {
        let plans = plans(&self.skeleton);
        let capacity = self.num_frames() * self.skeleton.len();
        let mut rotations = Vec::with_capacity(capacity);
        let mut translations = Vec::with_capacity(capacity);
        FrameConverter::new(&plans, &self.skeleton).convert(
            &self.values,
            &mut rotations,
            &mut translations,
        );
        Clip {
            frame_time_s: self.frame_time_s,
            num_joints: self.skeleton.len(),
            rotations,
            translations,
        }
    }
}

/// Parses a BVH file into its hierarchy and its raw channel values, without converting the
/// angles to rotations (the errors, positions and options are those of [`parse_bvh_bytes`]).
pub fn parse_bvh_channels(bytes: &[u8], options: &BvhOptions) -> Result<BvhChannels, ParseError> {
    let (mut c, header) = parse_header(bytes, options)?;
    let width = header.skeleton.channel_count();
    // Zeroed memory straight from the allocator (fresh pages, not a second pass), read into in
    // place: one block with room for every frame the input can hold, so it is never reused.
    let mut values = vec![0.0; frames_capacity(&c, width, header.declared) * width];
    let mut warnings = Vec::new();
    let frames = read_frames(
        &mut c,
        width,
        header.declared,
        options,
        &mut warnings,
        &mut values,
        |_| {},
    )?;
    values.truncate(frames * width);
    Ok(BvhChannels {
        skeleton: header.skeleton,
        frame_time_s: header.frame_time_s,
        values,
        warnings,
    })
}

/// Everything before the frame lines.
struct Header {
    /// Offsets in metres.
    skeleton: Skeleton,
    /// The `Frames:` count.
    declared: usize,
    frame_time_s: f64,
}

/// HIERARCHY and the MOTION header; the cursor is left before the first frame line.
fn parse_header<'a>(
    bytes: &'a [u8],
    options: &BvhOptions,
) -> Result<(Cursor<'a>, Header), ParseError> {
    let mut c = Cursor::new(bytes);
    if bytes.starts_with(b"\xef\xbb\xbf") {
        c.pos = 3;
    }
    let joints = parse_hierarchy(&mut c)?;
    let mut skeleton = Skeleton {
        joints,
        source_unit_m: 1.0,
    };
    let unit_m = options
        .unit_m
        .unwrap_or_else(|| detect_unit_m(rest_extent(&rest_points(&skeleton))));
    for j in &mut skeleton.joints {
        j.offset *= unit_m;
        if let Some(e) = &mut j.end_site {
            *e *= unit_m;
        }
    }
    skeleton.source_unit_m = unit_m;

    // MOTION header.
    let (frames_at, frames_text) = labelled(&mut c, b"Frames:", "'Frames:'")?;
    let declared = parse_usize(frames_text)
        .ok_or_else(|| c.unexpected(frames_at, "a frame count", frames_text))?;
    let (at, t) = c.token();
    if t != b"Frame" {
        return Err(c.unexpected(at, "'Frame Time:'", t));
    }
    let (time_at, time_text) = labelled(&mut c, b"Time:", "'Time:'")?;
    let frame_time_s =
        crate::number::parse_number_token(time_text).map_err(|kind| c.error_at(time_at, kind))?;
    if frame_time_s <= 0.0 {
        return Err(c.error_at(
            time_at,
            ParseErrorKind::Invalid(format!(
                "frame time must be positive, found {}",
                quote(time_text)
            )),
        ));
    }

    if declared > 0 && skeleton.channel_count() == 0 {
        return Err(c.error_at(
            frames_at,
            ParseErrorKind::Invalid("frames declared but the hierarchy has no channels".into()),
        ));
    }
    Ok((
        c,
        Header {
            skeleton,
            declared,
            frame_time_s,
        },
    ))
}

/// The token after `label` (`Frames:`, `Time:`), written with or without space after the colon,
/// and its offset.
fn labelled<'a>(
    c: &mut Cursor<'a>,
    label: &[u8],
    expected: &str,
) -> Result<(usize, &'a [u8]), ParseError> {
    let (at, t) = c.token();
    match t.strip_prefix(label) {
        Some(rest) if !rest.is_empty() => Ok((at + label.len(), rest)),
        Some(_) => Ok(c.token()),
        None => Err(c.unexpected(at, expected, t)),
    }
}

/// Rest positions of the joints below the roots and of every end site (all joints when there
/// is only a root), in file units.
fn rest_points(skeleton: &Skeleton) -> Vec<DVec3> {
    let world = skeleton.rest_positions();
    let mut points = Vec::with_capacity(world.len() * 2);
    for (j, &p) in skeleton.joints.iter().zip(&world) {
        if j.parent.is_some() {
            points.push(p);
        }
        points.extend(j.end_site.map(|e| p + e));
    }
    if points.is_empty() { world } else { points }
}

/// Reads `HIERARCHY` up to and including `MOTION`; offsets stay in file units.
fn parse_hierarchy(c: &mut Cursor<'_>) -> Result<Vec<Joint>, ParseError> {
    c.keyword("HIERARCHY")?;
    let mut joints: Vec<Joint> = Vec::new();
    // Open joints, innermost last; an explicit stack so that deep nesting cannot overflow.
    let mut open: Vec<usize> = Vec::new();
    let mut has_offset: Vec<bool> = Vec::new();
    loop {
        let (at, t) = c.token();
        let Some(&top) = open.last() else {
            match t {
                b"ROOT" => {
                    open_joint(c, &mut joints, None)?;
                    has_offset.push(false);
                    open.push(joints.len() - 1);
                }
                b"MOTION" if !joints.is_empty() => return Ok(joints),
                _ if joints.is_empty() => return Err(c.unexpected(at, "'ROOT'", t)),
                _ => return Err(c.unexpected(at, "'ROOT' or 'MOTION'", t)),
            }
            continue;
        };
        match t {
            b"OFFSET" => {
                if has_offset[top] {
                    return Err(invalid(c, at, "a second OFFSET for this joint"));
                }
                joints[top].offset = vec3(c)?;
                has_offset[top] = true;
            }
            b"CHANNELS" => {
                if !joints[top].channels.is_empty() {
                    return Err(invalid(c, at, "a second CHANNELS line for this joint"));
                }
                joints[top].channels = channels(c)?;
            }
            b"JOINT" => {
                open_joint(c, &mut joints, Some(top))?;
                has_offset.push(false);
                open.push(joints.len() - 1);
            }
            b"End" => {
                let (sat, s) = c.token();
                if s != b"Site" {
                    return Err(c.unexpected(sat, "'Site'", s));
                }
                // Some exporters name the end site; the name is not kept.
                let (_, _) = c.rest_of_line();
                c.keyword("{")?;
                c.keyword("OFFSET")?;
                let e = vec3(c)?;
                c.keyword("}")?;
                if joints[top].end_site.is_some() {
                    return Err(invalid(c, at, "a second End Site for this joint"));
                }
                joints[top].end_site = Some(e);
            }
            b"}" => {
                open.pop();
            }
            _ => {
                return Err(c.unexpected(
                    at,
                    "'OFFSET', 'CHANNELS', 'JOINT', 'End Site' or '}'",
                    t,
                ));
            }
        }
    }
}

fn invalid(c: &Cursor<'_>, at: usize, what: &str) -> ParseError {
    c.error_at(at, ParseErrorKind::Invalid(format!("unexpected {what}")))
}

/// After `ROOT` or `JOINT`: the name (the rest of the line, so it may hold spaces) and `{`.
fn open_joint(
    c: &mut Cursor<'_>,
    joints: &mut Vec<Joint>,
    parent: Option<usize>,
) -> Result<(), ParseError> {
    let (at, mut name) = c.rest_of_line();
    let mut brace_on_name_line = false;
    // `JOINT Chest {` puts the brace on the name line; `Chest{` is a name (so names round-trip).
    if let Some(n) = name.strip_suffix(b"{")
        && n.last().is_none_or(|&b| is_blank(b))
    {
        name = n.trim_ascii_end();
        brace_on_name_line = true;
    }
    if name.is_empty() {
        let (at2, t) = if brace_on_name_line {
            (at, &b"{"[..])
        } else {
            c.peek_token()
        };
        return Err(c.unexpected(at2, "a joint name", t));
    }
    if !brace_on_name_line {
        c.keyword("{")?;
    }
    joints.push(Joint {
        name: String::from_utf8_lossy(name).into_owned(),
        parent,
        offset: DVec3::ZERO,
        channels: Vec::new(),
        end_site: None,
    });
    Ok(())
}

fn vec3(c: &mut Cursor<'_>) -> Result<DVec3, ParseError> {
    Ok(DVec3::new(c.number()?, c.number()?, c.number()?))
}

/// After `CHANNELS`: the count and the channel names.
fn channels(c: &mut Cursor<'_>) -> Result<Vec<Channel>, ParseError> {
    let (at, t) = c.token();
    let n = parse_usize(t)
        .filter(|&n| n <= 6)
        .ok_or_else(|| c.unexpected(at, "a channel count from 0 to 6", t))?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let (at, t) = c.token();
        let ch = std::str::from_utf8(t)
            .ok()
            .and_then(Channel::from_name)
            .ok_or_else(|| c.unexpected(at, &format!("{} channel names", n), t))?;
        if out.contains(&ch) {
            return Err(c.error_at(
                at,
                ParseErrorKind::Invalid(format!("channel {} listed twice", ch.name())),
            ));
        }
        out.push(ch);
    }
    Ok(out)
}

fn plans(skeleton: &Skeleton) -> Vec<JointPlan> {
    let mut col = 0u32;
    skeleton
        .joints
        .iter()
        .map(|j| {
            let mut p = JointPlan {
                rot: [(Axis::X, 0); 3],
                num_rot: 0,
                pos: [(0, 0); 3],
                num_pos: 0,
                order: None,
                offset_m: j.offset,
            };
            for &ch in &j.channels {
                let axis = match ch {
                    Channel::Xposition | Channel::Xrotation => Axis::X,
                    Channel::Yposition | Channel::Yrotation => Axis::Y,
                    Channel::Zposition | Channel::Zrotation => Axis::Z,
                };
                // At most three of each: `channels` rejects duplicates.
                if ch.is_position() && p.num_pos < 3 {
                    p.pos[p.num_pos as usize] = (axis.index() as u8, col);
                    p.num_pos += 1;
                } else if !ch.is_position() && p.num_rot < 3 {
                    p.rot[p.num_rot as usize] = (axis, col);
                    p.num_rot += 1;
                }
                col += 1;
            }
            if p.num_rot == 3 {
                p.order = EulerOrder::from_axes([p.rot[0].0, p.rot[1].0, p.rot[2].0]);
            }
            p
        })
        .collect()
}

/// Values per block of frames handed from the line reader to the conversion: small enough that
/// a block, its sines and its cosines stay in the L2 cache, large enough that a block's
/// vectorized sine loop amortizes its set-up.
const BLOCK_VALUES: usize = 4096;

/// Room for the frames: each value takes at least two bytes, so a lying `Frames:` cannot make us
/// over-allocate.
fn frames_capacity(c: &Cursor<'_>, width: usize, declared: usize) -> usize {
    let left = c.bytes.len() - c.pos.min(c.bytes.len());
    declared.min(left / (2 * width.max(1)) + 1)
}

/// The frame lines: `declared` lines of `width` numbers each, read into `block` (whole frames,
/// frame-major, `width` values a frame), which is handed to `sink` and reused whenever it is
/// full, and once more at the end with the frames it then holds. Returns the number of frames
/// read.
fn read_frames(
    c: &mut Cursor<'_>,
    width: usize,
    declared: usize,
    options: &BvhOptions,
    warnings: &mut Vec<ParseError>,
    block: &mut [f64],
    mut sink: impl FnMut(&[f64]),
) -> Result<usize, ParseError> {
    let b = c.bytes;
    let n = b.len();
    let mut p = c.pos;
    let per_block = block.len() / width.max(1);
    let mut filled = 0;
    let mut frames = 0;
    let mut pair_from = 0;
    // `declared > 0` implies `width > 0` (checked with the header).
    while frames < declared && per_block > 0 {
        while p < n && is_space(b[p]) {
            p += 1;
        }
        if p >= n {
            let err = c.error_at(
                n,
                ParseErrorKind::FrameCount {
                    declared,
                    found: frames,
                },
            );
            if options.lenient {
                warnings.push(err);
                break;
            }
            return Err(err);
        }
        if frames + 1 < declared && filled + 1 < per_block && frames >= pair_from {
            let rows = &mut block[filled * width..(filled + 2) * width];
            let (row_a, row_b) = rows.split_at_mut(width);
            if let Some(end) = read_two_frames(b, p, row_a, row_b) {
                p = end;
                filled += 2;
                frames += 2;
                if filled == per_block {
                    sink(block);
                    filled = 0;
                }
                continue;
            }
            // Something unusual on one of the two lines: read them one at a time, which also
            // reports any error exactly, and try pairs again a while later.
            pair_from = frames + PAIR_BACKOFF;
        }
        let row = &mut block[filled * width..(filled + 1) * width];
        p = read_frame(c, p, frames, row)?;
        filled += 1;
        frames += 1;
        if filled == per_block {
            sink(block);
            filled = 0;
        }
    }
    sink(&block[..filled * width]);

    while p < n && is_space(b[p]) {
        p += 1;
    }
    if p < n {
        let mut end = p;
        while end < n && b[end] != b'\n' && b[end] != b'\r' {
            end += 1;
        }
        let err = c.error_at(
            p,
            ParseErrorKind::TrailingData {
                found: format!("{} (Frames: {declared})", quote(&b[p..end])),
            },
        );
        if !options.lenient {
            return Err(err);
        }
        warnings.push(err);
    }
    c.pos = n;
    Ok(frames)
}

/// One frame line from `p` (on its first value) into `row` (at least one value); returns the
/// offset of the line end (or of the end of the input).
#[inline(always)]
fn read_frame(
    c: &Cursor<'_>,
    mut p: usize,
    frame: usize,
    row: &mut [f64],
) -> Result<usize, ParseError> {
    let b = c.bytes;
    let n = b.len();
    let width = row.len();
    let (head, last) = row.split_at_mut(width - 1);
    for (k, slot) in head.iter_mut().enumerate() {
        let (v, end, value_follows) = field(c, p)?;
        *slot = v;
        if value_follows {
            p = end + 1;
            continue;
        }
        p = end;
        while p < n && is_blank(b[p]) {
            p += 1;
        }
        if p >= n || b[p] == b'\n' || b[p] == b'\r' {
            return Err(short_line(c, p, width, frame, k + 1));
        }
    }
    let (v, end, _) = field(c, p)?;
    last[0] = v;
    p = end;
    while p < n && is_blank(b[p]) {
        p += 1;
    }
    if p < n && b[p] != b'\n' && b[p] != b'\r' {
        return Err(long_line(c, p, width, frame));
    }
    Ok(p)
}

/// Frames read two at a time after a failed pair are read one at a time for this many frames.
const PAIR_BACKOFF: usize = 64;

/// Two frame lines at once, the first from `pa` (on its first value), in the common shape only:
/// short numbers ([`number::parse_short_number`]) separated by single spaces. The next line is
/// found by a scan for the line end, and the two lines are then read value by value side by
/// side: each line is a chain of dependent steps (where a value ends decides where the next
/// begins), and two independent chains keep the core busy where one leaves it waiting. Returns
/// the offset of the second line's end, or `None` (for [`read_frame`] to read both and report
/// any error) when anything differs from that shape, including a first line that does not end
/// at the line end found.
#[inline(always)]
fn read_two_frames(b: &[u8], mut pa: usize, row_a: &mut [f64], row_b: &mut [f64]) -> Option<usize> {
    let n = b.len();
    let line_end = find_newline(b, pa)?;
    let mut pb = line_end + 1;
    while pb < n && is_space(b[pb]) {
        pb += 1;
    }
    let width = row_a.len();
    if width == 0 || row_b.len() != width {
        return None;
    }
    let (head_a, last_a) = row_a.split_at_mut(width - 1);
    let (head_b, last_b) = row_b.split_at_mut(width - 1);
    for (slot_a, slot_b) in head_a.iter_mut().zip(head_b.iter_mut()) {
        let (va, ea, follows_a) = short_field(b, pa)?;
        let (vb, eb, follows_b) = short_field(b, pb)?;
        if !(follows_a && follows_b) {
            return None;
        }
        *slot_a = va;
        *slot_b = vb;
        pa = ea + 1;
        pb = eb + 1;
    }
    let (va, ea, _) = short_field(b, pa)?;
    let (vb, eb, _) = short_field(b, pb)?;
    last_a[0] = va;
    last_b[0] = vb;
    pa = ea;
    while pa < n && is_blank(b[pa]) {
        pa += 1;
    }
    // The first line ends at the LF found (or the CR of a CRLF there).
    if !(pa == line_end || (pa + 1 == line_end && b[pa] == b'\r')) {
        return None;
    }
    pb = eb;
    while pb < n && is_blank(b[pb]) {
        pb += 1;
    }
    if pb < n && b[pb] != b'\n' && b[pb] != b'\r' {
        return None;
    }
    Some(pb)
}

/// The offset of the first LF at or after `from`, eight bytes at a time (a zero-byte test on
/// the word XOR the LF pattern: exact for the lowest zero byte).
#[inline(always)]
fn find_newline(b: &[u8], from: usize) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let rest = b.get(from..)?;
    let mut chunks = rest.chunks_exact(8);
    for (i, chunk) in chunks.by_ref().enumerate() {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let t = u64::from_le_bytes(word) ^ (ONES * u64::from(b'\n'));
        let zero = t.wrapping_sub(ONES) & !t & (ONES << 7);
        if zero != 0 {
            return Some(from + 8 * i + (zero.trailing_zeros() / 8) as usize);
        }
    }
    let tail = chunks.remainder();
    let at = tail.iter().position(|&x| x == b'\n')?;
    Some(b.len() - tail.len() + at)
}

/// [`field`] for short numbers only: the value at `p`, the offset after it, and whether one
/// space and the start of the next value follow; `None` for anything else.
#[inline(always)]
fn short_field(b: &[u8], p: usize) -> Option<(f64, usize, bool)> {
    let w = number::window(b, p)?;
    let (v, len) = number::parse_short_number(w)?;
    // `len` ≤ 17 by construction; the clamps let the compiler drop the bounds checks.
    let after = w[len.min(number::SHORT_WINDOW - 1)];
    let next = w[(len + 1).min(number::SHORT_WINDOW - 1)];
    if after == b' ' && !is_space(next) {
        return Some((v, p + len, true));
    }
    if is_space(after) {
        return Some((v, p + len, false));
    }
    None
}

/// The value at `p`, the offset after it, and whether one space and the start of the next
/// value follow (the common case, judged from the number's window of bytes).
#[inline(always)]
fn field(c: &Cursor<'_>, p: usize) -> Result<(f64, usize, bool), ParseError> {
    let b = c.bytes;
    if let Some(r) = short_field(b, p) {
        return Ok(r);
    }
    match number::parse_general_field(b, p) {
        Some((v, end)) if v.abs() <= MAX_MAGNITUDE => Ok((v, end, false)),
        _ => Err(bad_value(c, p)),
    }
}

#[cold]
fn bad_value(c: &Cursor<'_>, p: usize) -> ParseError {
    let b = c.bytes;
    let mut end = p;
    while end < b.len() && !is_space(b[end]) {
        end += 1;
    }
    c.error_at(p, number_error(&b[p..end]))
}

#[cold]
fn short_line(c: &Cursor<'_>, p: usize, width: usize, frame: usize, k: usize) -> ParseError {
    c.error_at(
        p,
        ParseErrorKind::Unexpected {
            expected: format!("{width} values on frame {}", frame + 1),
            found: format!("the end of the line after {k}"),
        },
    )
}

#[cold]
fn long_line(c: &Cursor<'_>, p: usize, width: usize, frame: usize) -> ParseError {
    let b = c.bytes;
    let mut end = p;
    while end < b.len() && !is_space(b[end]) {
        end += 1;
    }
    c.unexpected(
        p,
        &format!("the end of frame {} after {width} values", frame + 1),
        &b[p..end],
    )
}

/// Converts whole frames of channel values (`plans`' columns, file units and degrees) to local
/// rotations and translations in metres, appended to the two arrays. The half-angle sines and
/// cosines of every value are computed first, in one vectorized loop over the block (position
/// columns included: three in a hundred values, cheaper than gathering the angles).
struct FrameConverter<'a> {
    plans: &'a [JointPlan],
    width: usize,
    unit: f64,
    /// Every joint's rest offset, metres: a frame's translations start as a copy of it.
    rest: Vec<DVec3>,
    /// The joints with position channels (usually only the roots).
    moving: Vec<usize>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl<'a> FrameConverter<'a> {
    fn new(plans: &'a [JointPlan], skeleton: &Skeleton) -> Self {
        FrameConverter {
            plans,
            width: skeleton.channel_count(),
            unit: skeleton.source_unit_m,
            rest: plans.iter().map(|p| p.offset_m).collect(),
            moving: (0..plans.len()).filter(|&j| plans[j].num_pos > 0).collect(),
            sin: Vec::new(),
            cos: Vec::new(),
        }
    }

    fn convert(
        &mut self,
        values: &[f64],
        rotations: &mut Vec<DQuat>,
        translations: &mut Vec<DVec3>,
    ) {
        let width = self.width;
        if width == 0 {
            return;
        }
        for block in values.chunks(BLOCK_VALUES.max(width) / width * width) {
            self.sin.resize(block.len(), 0.0);
            self.cos.resize(block.len(), 0.0);
            crate::euler::sin_cos_half_deg_batch(block, &mut self.sin, &mut self.cos);
            let frames = block.chunks_exact(width).zip(
                self.sin
                    .chunks_exact(width)
                    .zip(self.cos.chunks_exact(width)),
            );
            for (vals, (s, c)) in frames {
                rotations.extend(self.plans.iter().map(|plan| match plan.order {
                    Some(order) => {
                        let [(_, a), (_, b), (_, d)] = plan.rot;
                        let (a, b, d) = (a as usize, b as usize, d as usize);
                        order.quat_from_half_sin_cos([s[a], s[b], s[d]], [c[a], c[b], c[d]])
                    }
                    None => plan.rot[..plan.num_rot as usize].iter().fold(
                        DQuat::IDENTITY,
                        |q, &(axis, col)| {
                            let col = col as usize;
                            q * axis.quat_from_half_sin_cos(s[col], c[col])
                        },
                    ),
                }));
                let frame_start = translations.len();
                translations.extend_from_slice(&self.rest);
                let frame = &mut translations[frame_start..];
                for &j in &self.moving {
                    let plan = &self.plans[j];
                    for &(axis, col) in &plan.pos[..plan.num_pos as usize] {
                        frame[j][axis as usize] = vals[col as usize] * self.unit;
                    }
                }
            }
        }
    }
}

/// The frame lines, converted to a [`Clip`] a block at a time (while the block is in cache).
fn parse_frames(
    c: &mut Cursor<'_>,
    header: &Header,
    options: &BvhOptions,
    warnings: &mut Vec<ParseError>,
) -> Result<Clip, ParseError> {
    let skeleton = &header.skeleton;
    let width = skeleton.channel_count();
    let num_joints = skeleton.len();
    let plans = plans(skeleton);
    let capacity = frames_capacity(c, width, header.declared).saturating_mul(num_joints);
    let mut rotations: Vec<DQuat> = Vec::with_capacity(capacity);
    let mut translations: Vec<DVec3> = Vec::with_capacity(capacity);
    let mut converter = FrameConverter::new(&plans, skeleton);
    let per_block = (BLOCK_VALUES / width.max(1)).clamp(1, header.declared.max(1));
    let mut block = vec![0.0; per_block * width];
    read_frames(
        c,
        width,
        header.declared,
        options,
        warnings,
        &mut block,
        |frames| converter.convert(frames, &mut rotations, &mut translations),
    )?;
    Ok(Clip {
        frame_time_s: header.frame_time_s,
        num_joints,
        rotations,
        translations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Chest\n  {\n    OFFSET 0 -85 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 170 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n1 2 3 90 0 0 0 0 0\n-1 -2 -3 0 0 0 0 0 45\n";

    #[test]
    fn small_file_parses_with_units_detected_as_centimetres() -> Result<(), ParseError> {
        let a = parse_bvh(SMALL, &BvhOptions::default())?;
        assert_eq!(a.skeleton.len(), 2);
        assert_eq!(a.skeleton.source_unit_m, 0.01);
        assert_eq!(a.clip.num_frames(), 2);
        assert!((a.clip.translation(0, 0) - DVec3::new(0.01, 0.02, 0.03)).length() < 1e-15);
        assert!((a.clip.translation(0, 1) - DVec3::new(0.0, -0.85, 0.0)).length() < 1e-15);
        let q = a.clip.rotation(0, 0);
        assert!(
            crate::euler::rotation_angle_between(
                q,
                DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2)
            ) < 1e-15
        );
        let q = a.clip.rotation(1, 1);
        assert!(
            crate::euler::rotation_angle_between(
                q,
                DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4)
            ) < 1e-15
        );
        Ok(())
    }

    #[test]
    fn trailing_lines_are_an_error_or_a_warning_when_lenient() -> Result<(), ParseError> {
        let text = format!("{SMALL}0 0 0 0 0 0 0 0 0\n");
        let Err(err) = parse_bvh(&text, &BvhOptions::default()) else {
            panic!("accepted")
        };
        assert_eq!((err.line, err.column), (21, 1));
        assert!(matches!(err.kind, ParseErrorKind::TrailingData { .. }));
        let lenient = BvhOptions {
            lenient: true,
            ..BvhOptions::default()
        };
        let a = parse_bvh(&text, &lenient)?;
        assert_eq!(a.clip.num_frames(), 2);
        assert_eq!(a.warnings.len(), 1);
        Ok(())
    }
}
