//! Key-time annotations of an example action clip: the `.keys` file stored beside a clip
//! (`assets/clips/jab.bvh` + `assets/clips/jab.keys`).
//!
//! One entry per line, `#` starts a comment, blank lines are ignored:
//!
//! ```text
//! # jab.keys: annotations of jab.bvh
//! effector hand.l     # hand.l, hand.r, paddle.l or paddle.r
//! start    0.20       # s from the start of the clip: the action leaves its rest pose
//! hit      0.45       # s: the effector reaches its target (contact)
//! end      0.80       # s: the action is back at rest
//! tip      0.09 0 0   # optional: the effector point in the hand joint's frame, m
//! ```
//!
//! `tip` places the effector: without it a hand's is the middle of the hand bone; a paddle
//! needs it (the paddle's face, where the hand holds it). The other four entries are required;
//! each entry comes once, in any order; times are seconds from the start of
//! the clip with `0 ≤ start < hit < end`, and [`ClipKeys::check_duration`] checks them against
//! the clip (the end no later than the clip's last frame). Errors carry a 1-based line and
//! column, what was expected and what was found ([`mocap::ParseError`]); the library loader adds
//! the file name ([`mocap::LoadError`]).

use glam::DVec3;
use mocap::ParseError;

use crate::anatomy::Side;

/// What an action reaches its target with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Effector {
    /// The hand of that side (the middle of the hand bone).
    Hand(Side),
    /// A paddle held in the hand of that side (the paddle's face, a prop).
    Paddle(Side),
}

impl Effector {
    /// The label of the file format (`hand.l`, `paddle.r`, …).
    pub fn label(self) -> &'static str {
        match self {
            Effector::Hand(Side::Left) => "hand.l",
            Effector::Hand(Side::Right) => "hand.r",
            Effector::Paddle(Side::Left) => "paddle.l",
            Effector::Paddle(Side::Right) => "paddle.r",
        }
    }

    /// Parses a label of the file format.
    pub fn from_label(label: &str) -> Option<Effector> {
        Some(match label {
            "hand.l" => Effector::Hand(Side::Left),
            "hand.r" => Effector::Hand(Side::Right),
            "paddle.l" => Effector::Paddle(Side::Left),
            "paddle.r" => Effector::Paddle(Side::Right),
            _ => return None,
        })
    }

    /// The side of the hand doing the action.
    pub fn side(self) -> Side {
        match self {
            Effector::Hand(s) | Effector::Paddle(s) => s,
        }
    }
}

/// The annotations of one example clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipKeys {
    /// What reaches the target.
    pub effector: Effector,
    /// When the action leaves its rest pose, s from the start of the clip.
    pub start_s: f64,
    /// When the effector reaches its target (contact, hit), s.
    pub hit_s: f64,
    /// When the action is back at rest, s.
    pub end_s: f64,
    /// The effector point in the hand joint's frame, m (`None`: the middle of the hand bone).
    pub tip: Option<DVec3>,
    /// 1-based line and column of the `end` value, for [`ClipKeys::check_duration`].
    end_at: (usize, usize),
}

/// A tip farther than this from the hand joint is not a hand-held point, m.
const MAX_TIP_M: f64 = 3.0;

/// A key time may be later than the clip's duration by this much (a rounded frame time), s.
const DURATION_SLACK_S: f64 = 1e-6;

impl ClipKeys {
    /// Keys from times, checked for `0 ≤ start < hit < end` (all finite); `None` otherwise.
    pub fn new(effector: Effector, start_s: f64, hit_s: f64, end_s: f64) -> Option<ClipKeys> {
        let ordered = start_s.is_finite()
            && end_s.is_finite()
            && 0.0 <= start_s
            && start_s < hit_s
            && hit_s < end_s;
        ordered.then_some(ClipKeys {
            effector,
            start_s,
            hit_s,
            end_s,
            tip: None,
            end_at: (0, 0),
        })
    }

    /// The keys with the effector point `tip` (hand joint frame, m); `None` unless finite and
    /// within 3 m of the joint.
    pub fn with_tip(self, tip: DVec3) -> Option<ClipKeys> {
        (tip.is_finite() && tip.length() <= MAX_TIP_M).then_some(ClipKeys {
            tip: Some(tip),
            ..self
        })
    }

    /// The key times `[start, hit, end]`, s.
    pub fn times(&self) -> [f64; 3] {
        [self.start_s, self.hit_s, self.end_s]
    }

    /// Parses a `.keys` file (see the module docs).
    pub fn parse(text: &str) -> Result<ClipKeys, ParseError> {
        let mut effector: Option<Effector> = None;
        // Per key (start, hit, end): value and its line:column.
        let mut times: [Option<(f64, usize, usize)>; 3] = [None; 3];
        let mut tip: Option<DVec3> = None;
        let mut last_line = 1;
        for (i, raw) in split_lines(text).enumerate() {
            let line = i + 1;
            last_line = line;
            let content = raw.split('#').next().unwrap_or("");
            let tokens = tokens(content);
            let Some(&(_, name)) = tokens.first() else {
                continue;
            };
            let end_col = content.chars().count() + 1;
            let at = |k: usize| {
                tokens
                    .get(k)
                    .map_or((end_col, "end of line".to_string()), |&(c, t)| {
                        (c, format!("'{t}'"))
                    })
            };
            let err = |k: usize, expected: &str| {
                let (column, found) = at(k);
                ParseError::unexpected(line, column, expected, found)
            };
            if name == "tip" {
                if tip.is_some() {
                    return Err(err(0, "one 'tip' line only"));
                }
                let mut xyz = [0.0; 3];
                for (k, v) in xyz.iter_mut().enumerate() {
                    *v = tokens
                        .get(1 + k)
                        .and_then(|&(_, t)| t.parse::<f64>().ok())
                        .filter(|x| x.is_finite() && x.abs() <= MAX_TIP_M)
                        .ok_or_else(|| err(1 + k, "a number of metres (|x| ≤ 3)"))?;
                }
                if tokens.len() > 4 {
                    return Err(err(4, "end of line"));
                }
                tip = Some(DVec3::from_array(xyz));
                continue;
            }
            let slot = match name {
                "effector" => None,
                "start" => Some(0),
                "hit" => Some(1),
                "end" => Some(2),
                _ => return Err(err(0, "'effector', 'start', 'hit', 'end' or 'tip'")),
            };
            let value = tokens.get(1).map(|&(_, t)| t);
            match slot {
                None => {
                    if effector.is_some() {
                        return Err(err(0, "one 'effector' line only"));
                    }
                    let label = value.ok_or_else(|| err(1, "an effector label"))?;
                    effector = Some(Effector::from_label(label).ok_or_else(|| {
                        err(
                            1,
                            "an effector label (hand.l, hand.r, paddle.l or paddle.r)",
                        )
                    })?);
                }
                Some(k) => {
                    if times[k].is_some() {
                        return Err(err(0, &format!("one '{name}' line only")));
                    }
                    let t = value
                        .and_then(|v| v.parse::<f64>().ok())
                        .filter(|t| t.is_finite() && (0.0..1e6).contains(t))
                        .ok_or_else(|| err(1, "a time in seconds (0 ≤ t < 1e6)"))?;
                    let (c, _) = at(1);
                    times[k] = Some((t, line, c));
                }
            }
            if tokens.len() > 2 {
                return Err(err(2, "end of line"));
            }
        }
        // A missing entry is reported at the end of the file.
        let missing = |what: &str| ParseError::unexpected(last_line + 1, 1, what, "end of file");
        let effector = effector.ok_or_else(|| missing("an 'effector' line"))?;
        if matches!(effector, Effector::Paddle(_)) && tip.is_none() {
            return Err(missing(
                "a 'tip' line (a paddle's face in the hand's frame)",
            ));
        }
        let [start, hit, end] = [("start", 0), ("hit", 1), ("end", 2)]
            .map(|(name, k)| times[k].ok_or_else(|| missing(&format!("a '{name}' line"))));
        let (start, hit, end) = (start?, hit?, end?);
        if hit.0 <= start.0 {
            return Err(ParseError::unexpected(
                hit.1,
                hit.2,
                format!("a hit time after the start ({} s)", start.0),
                format!("'{}'", hit.0),
            ));
        }
        if end.0 <= hit.0 {
            return Err(ParseError::unexpected(
                end.1,
                end.2,
                format!("an end time after the hit ({} s)", hit.0),
                format!("'{}'", end.0),
            ));
        }
        Ok(ClipKeys {
            effector,
            start_s: start.0,
            hit_s: hit.0,
            end_s: end.0,
            tip,
            end_at: (end.1, end.2),
        })
    }

    /// Checks that the keys lie within a clip of `duration_s` seconds; the error points at the
    /// `end` value of the parsed file (line 0 for keys made with [`ClipKeys::new`]).
    pub fn check_duration(&self, duration_s: f64) -> Result<(), ParseError> {
        if self.end_s <= duration_s + DURATION_SLACK_S {
            return Ok(());
        }
        Err(ParseError::unexpected(
            self.end_at.0,
            self.end_at.1,
            format!("an end time within the clip ({duration_s:.4} s)"),
            format!("'{}'", self.end_s),
        ))
    }

    /// Writes the keys in the file format (times to 0.1 ms).
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "effector {}\nstart {:.4}\nhit {:.4}\nend {:.4}\n",
            self.effector.label(),
            self.start_s,
            self.hit_s,
            self.end_s
        );
        if let Some(t) = self.tip {
            s.push_str(&format!("tip {:.4} {:.4} {:.4}\n", t.x, t.y, t.z));
        }
        s
    }
}

/// Lines ended by LF, CRLF or a lone CR (as mocap's readers count them).
fn split_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(text);
    std::iter::from_fn(move || {
        let s = rest?;
        match s.find(['\n', '\r']) {
            Some(i) => {
                let skip = if s[i..].starts_with("\r\n") { 2 } else { 1 };
                rest = Some(&s[i + skip..]);
                Some(&s[..i])
            }
            None => {
                rest = None;
                (!s.is_empty()).then_some(s)
            }
        }
    })
}

/// Whitespace-separated tokens with their 1-based character columns.
fn tokens(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    for (k, (byte, c)) in line.char_indices().enumerate() {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some((byte, k + 1)),
            (true, Some((b0, col))) => {
                out.push((col, &line[b0..byte]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some((b0, col)) = start {
        out.push((col, &line[b0..]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocap::ParseErrorKind;

    fn found(e: &ParseError) -> (usize, usize, String, String) {
        match &e.kind {
            ParseErrorKind::Unexpected { expected, found } => {
                (e.line, e.column, expected.clone(), found.clone())
            }
            other => panic!("unexpected kind {other:?}"),
        }
    }

    #[test]
    fn a_keys_file_parses_in_any_order_with_comments_and_crlf() {
        let k =
            ClipKeys::parse("# jab\r\nhit 0.45\r\n\r\neffector hand.l # lead\rstart 0.2\nend 0.8")
                .expect("valid");
        assert_eq!(k.effector, Effector::Hand(Side::Left));
        assert_eq!(k.times(), [0.2, 0.45, 0.8]);
        let back = ClipKeys::parse(&k.to_text()).expect("own output parses");
        assert_eq!(back.times(), k.times());
        assert_eq!(back.effector, k.effector);
    }

    #[test]
    fn errors_give_line_column_expected_and_found() {
        let ok = "effector hand.r\nstart 0.1\nhit 0.3\nend 0.6\n";
        assert!(ClipKeys::parse(ok).is_ok());
        let (l, c, _, f) = found(&ClipKeys::parse("effector  fist\n").expect_err("bad label"));
        assert_eq!((l, c, f.as_str()), (1, 11, "'fist'"));
        let (l, c, _, f) =
            found(&ClipKeys::parse("effector hand.r\nstart x\n").expect_err("bad number"));
        assert_eq!((l, c, f.as_str()), (2, 7, "'x'"));
        let (l, c, _, f) = found(&ClipKeys::parse("effector hand.r\nhit\n").expect_err("no value"));
        assert_eq!((l, c, f.as_str()), (2, 4, "end of line"));
        let (l, c, _, f) =
            found(&ClipKeys::parse("effector hand.r\nhit 0.3 0.4\n").expect_err("extra"));
        assert_eq!((l, c, f.as_str()), (2, 9, "'0.4'"));
        let (l, c, _, f) = found(&ClipKeys::parse("punch 0.3\n").expect_err("unknown"));
        assert_eq!((l, c, f.as_str()), (1, 1, "'punch'"));
        let (l, c, _, _) =
            found(&ClipKeys::parse("start 0.1\nstart 0.2\n").expect_err("duplicate"));
        assert_eq!((l, c), (2, 1));
        let (l, c, e, f) =
            found(&ClipKeys::parse("effector hand.r\nstart 0.1\nhit 0.3\n").expect_err("missing"));
        assert_eq!((l, c, f.as_str()), (4, 1, "end of file"));
        assert!(e.contains("'end'"), "{e}");
        let (l, c, _, f) = found(
            &ClipKeys::parse("effector hand.r\nstart 0.4\nhit  0.3\nend 0.6\n").expect_err("order"),
        );
        assert_eq!((l, c, f.as_str()), (3, 6, "'0.3'"));
        let (l, c, _, _) = found(&ClipKeys::parse("start -1\n").expect_err("negative"));
        assert_eq!((l, c), (1, 7));
        let (l, c, _, _) = found(&ClipKeys::parse("start NaN\n").expect_err("NaN"));
        assert_eq!((l, c), (1, 7));
    }

    #[test]
    fn a_tip_places_the_effector_and_a_paddle_needs_one() {
        let k =
            ClipKeys::parse("effector paddle.r\nstart 0.1\nhit 0.3\nend 0.6\ntip -0.1 0 0.35\n")
                .expect("valid");
        assert_eq!(k.effector, Effector::Paddle(Side::Right));
        assert_eq!(k.tip, Some(DVec3::new(-0.1, 0.0, 0.35)));
        assert_eq!(
            ClipKeys::parse(&k.to_text()).expect("own output").tip,
            k.tip
        );
        let (l, c, e, f) = found(
            &ClipKeys::parse("effector paddle.l\nstart 0.1\nhit 0.3\nend 0.6\n")
                .expect_err("no tip"),
        );
        assert_eq!((l, c, f.as_str()), (5, 1, "end of file"));
        assert!(e.contains("'tip'"), "{e}");
        let (l, c, _, f) = found(&ClipKeys::parse("tip 0 x 0\n").expect_err("bad number"));
        assert_eq!((l, c, f.as_str()), (1, 7, "'x'"));
        let (l, c, _, f) = found(&ClipKeys::parse("tip 0 0\n").expect_err("short"));
        assert_eq!((l, c, f.as_str()), (1, 8, "end of line"));
        let (l, c, _, _) = found(&ClipKeys::parse("tip 0 0 9\n").expect_err("far"));
        assert_eq!((l, c), (1, 9));
        let (l, c, _, f) = found(&ClipKeys::parse("tip 0 0 0 1\n").expect_err("extra"));
        assert_eq!((l, c, f.as_str()), (1, 11, "'1'"));
        let hand = ClipKeys::new(Effector::Hand(Side::Left), 0.1, 0.2, 0.3).expect("keys");
        assert!(hand.with_tip(DVec3::NAN).is_none() && hand.with_tip(DVec3::X * 4.0).is_none());
        assert_eq!(hand.with_tip(DVec3::X).and_then(|k| k.tip), Some(DVec3::X));
    }

    #[test]
    fn keys_past_the_clip_point_at_the_end_value() {
        let k = ClipKeys::parse("effector hand.r\nstart 0.1\nhit 0.3\nend   1.5\n").expect("valid");
        assert!(k.check_duration(1.5).is_ok());
        let (l, c, _, f) = found(&k.check_duration(1.0).expect_err("too long"));
        assert_eq!((l, c, f.as_str()), (4, 7, "'1.5'"));
    }

    #[test]
    fn odd_input_is_an_error_not_a_panic() {
        for text in [
            "",
            "\u{feff}",
            "é",
            "#",
            "\r\r\r",
            "end 1e400",
            "hit 0.2 é",
            "\0",
        ] {
            assert!(ClipKeys::parse(text).is_err(), "{text:?}");
        }
        assert!(ClipKeys::new(Effector::Hand(Side::Left), 0.3, 0.2, 0.5).is_none());
        assert!(ClipKeys::new(Effector::Hand(Side::Left), 0.0, 0.2, f64::NAN).is_none());
    }
}
