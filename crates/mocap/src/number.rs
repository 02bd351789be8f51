//! Decimal numbers: a hand-written parser for the motion data, bit-identical to
//! `str::parse::<f64>`.
//!
//! Clinger (1990), "How to read floating point numbers accurately": when the decimal mantissa `m`
//! is below 2^53 and the power of ten `|e| ≤ 22`, both `m` and `10^|e|` are exact doubles, so one
//! IEEE multiplication or division gives the correctly rounded result. Mocap numbers (a few
//! integer digits, up to a dozen decimals, small exponents) take that path; anything else (more
//! than 2^53 in the mantissa, large exponents) is handed to the standard library.
//!
//! The motion-data shape, `-?d{1,7}[.d{1,7}]` followed by whitespace, is read without loops from
//! a 24-byte window ([`parse_short_number`]): each run of digits is found and valued eight bytes
//! at a time (SWAR), so the only branches left are ones the predictor gets right.

use crate::ParseErrorKind;

/// Largest magnitude accepted for a coordinate or an angle; beyond it a value is taken as
/// corrupt data (`BadNumber`).
pub const MAX_MAGNITUDE: f64 = 1e7;

/// Exact powers of ten representable as `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Why a number did not parse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum NumError {
    /// No number starts here.
    NotANumber,
}

/// Parses the decimal number starting at `start`: `[+-]digits[.digits][(e|E)[+-]digits]`, at least
/// one mantissa digit. Returns the value and the offset just past the number; the caller checks
/// what follows. The value equals `str::parse::<f64>` of the same text, bit for bit.
#[inline]
pub(crate) fn parse_f64(b: &[u8], start: usize) -> Result<(f64, usize), NumError> {
    parse_general(b, start)
}

/// A number that fills a whitespace-delimited field: [`parse_f64`] followed by whitespace or
/// the end of the input. `None` when the field is not exactly a number. (The BVH reader inlines
/// the same two steps to reuse the window for the separator.)
#[cfg(test)]
pub(crate) fn parse_field(b: &[u8], start: usize) -> Option<(f64, usize)> {
    if let Some(w) = window(b, start)
        && let Some((v, len)) = parse_short_field(w)
    {
        return Some((v, start + len));
    }
    parse_general_field(b, start)
}

/// A field past the short path: the general grammar, then whitespace or the end.
#[inline(never)]
pub(crate) fn parse_general_field(b: &[u8], start: usize) -> Option<(f64, usize)> {
    match parse_general(b, start) {
        Ok((v, end)) if b.get(end).is_none_or(|&t| crate::text::is_space(t)) => Some((v, end)),
        _ => None,
    }
}

/// Bytes [`parse_short_number`] and its caller may look at: a sign, 7 digits, a point, 7 digits, the whitespace
/// after them and the byte after that (which the BVH reader checks for the next value), rounded
/// up so that every eight-byte load is in bounds by construction.
pub(crate) const SHORT_WINDOW: usize = 24;

/// The [`SHORT_WINDOW`] bytes from `start`, if the input has that many.
#[inline(always)]
pub(crate) fn window(b: &[u8], start: usize) -> Option<&[u8; SHORT_WINDOW]> {
    b.get(start..)?.first_chunk::<SHORT_WINDOW>()
}

/// Eight bytes from `w[at..]` as a little-endian word, digits mapped to 0..=9.
#[inline(always)]
fn word(w: &[u8; SHORT_WINDOW], at: usize) -> u64 {
    // `at` ≤ 9 by construction; the clamp lets the compiler drop the bounds check.
    let at = at.min(SHORT_WINDOW - 8);
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(&w[at..at + 8]);
    u64::from_le_bytes(bytes) ^ 0x3030_3030_3030_3030
}

/// Number of leading digit bytes (0..=8) of a [`word`]: a byte x is a digit iff x < 10, i.e.
/// x + 0x76 stays below 0x80 and x itself is below 0x80. The bytewise sums may carry into the
/// next byte, but only out of a byte ≥ 0x8a, which is flagged itself: bytes after the first
/// non-digit may be misjudged, the count is exact.
#[inline(always)]
fn leading_digits(x: u64) -> usize {
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let non_digit = (x.wrapping_add(0x7676_7676_7676_7676) | x) & HIGH;
    // The extra top bit makes the word non-zero (a plain `bsf`) and changes no count below 8.
    ((non_digit | 1 << 63).trailing_zeros() / 8) as usize
}

/// The value of the first `count` (1..=7) digits of a [`word`] (Lemire's SWAR: move them to the
/// high bytes, shifting the other bytes out, then combine pairs, quads and octets with three
/// multiplications; the digit bytes are already 0..=9, so the first combination needs no mask).
#[inline(always)]
fn digits_value(x: u64, count: usize) -> u64 {
    let v = x << ((8 * (8 - count)) & 63);
    let v = v.wrapping_mul(2561) >> 8;
    let v = (v & 0x00ff_00ff_00ff_00ff).wrapping_mul(6_553_601) >> 16;
    (v & 0x0000_ffff_0000_ffff).wrapping_mul(42_949_672_960_001) >> 32
}

/// The motion-data case, without loops: `-?d{1,7}` or `-?d{1,7}.d{1,7}`, where the mantissa has
/// at most 14 digits so the Clinger fast path applies, and the magnitude is below 10^7 =
/// [`MAX_MAGNITUDE`]. Returns the value and the length, or `None` to take the general path. The
/// caller checks that whitespace follows (so that it was not, say, `1.5e3`).
#[inline(always)]
pub(crate) fn parse_short_number(w: &[u8; SHORT_WINDOW]) -> Option<(f64, usize)> {
    // The sign is dropped by a shift of the loaded word rather than by loading again at an
    // offset that depends on it (one step less in the chain from one value to the next). The
    // byte shifted in becomes 0x30, a non-digit, so a signed number has at most 7 digits here.
    // An explicit `+` is rare enough for the general path.
    let neg = w[0] == b'-';
    let s = usize::from(neg);
    let x = (word(w, 0) ^ 0x3030_3030_3030_3030) >> (8 * s) ^ 0x3030_3030_3030_3030;
    let int_digits = leading_digits(x);
    let dot = s + int_digits;
    // 1..=7 integer digits, then a point or (an integer) the end.
    let sign = u64::from(neg) << 63;
    if int_digits.wrapping_sub(1) >= 7 {
        return None;
    }
    if w[dot.min(SHORT_WINDOW - 1)] != b'.' {
        let value = digits_value(x, int_digits) as i64 as f64;
        return Some((f64::from_bits(value.to_bits() | sign), dot));
    }
    let y = word(w, dot + 1);
    let frac_digits = leading_digits(y);
    if frac_digits.wrapping_sub(1) >= 7 {
        return None;
    }
    let mant = digits_value(x, int_digits) * POW10_U64[frac_digits] + digits_value(y, frac_digits);
    // Through i64: the unsigned conversion is a multi-instruction sequence on x86-64.
    let value = mant as i64 as f64 / POW10[frac_digits];
    // `value` is non-negative: setting the sign bit negates it (and gives -0.0 for "-0.0").
    Some((
        f64::from_bits(value.to_bits() | sign),
        dot + 1 + frac_digits,
    ))
}

/// [`parse_short_number`] followed by whitespace: the length up to the whitespace.
#[cfg(test)]
fn parse_short_field(w: &[u8; SHORT_WINDOW]) -> Option<(f64, usize)> {
    parse_short_number(w).filter(|&(_, len)| crate::text::is_space(w[len.min(SHORT_WINDOW - 1)]))
}

/// Any number the grammar allows (see [`parse_f64`]).
fn parse_general(b: &[u8], start: usize) -> Result<(f64, usize), NumError> {
    let n = b.len();
    let mut i = start;
    // Branch-free sign: random signs would defeat the branch predictor.
    let first = b.get(i).copied().unwrap_or(0);
    let neg = first == b'-';
    i += usize::from(neg || first == b'+');
    let int_start = i;
    let (mut mant, end) = digit_run(b, i, 0);
    i = end;
    let mut digits = i - int_start;
    let mut frac = 0usize;
    if i < n && b[i] == b'.' {
        let frac_start = i + 1;
        (mant, i) = digit_run(b, frac_start, mant);
        frac = i - frac_start;
        digits += frac;
    }
    if digits == 0 {
        return Err(NumError::NotANumber);
    }
    let mut exp: i64 = 0;
    if i < n && (b[i] | 0x20) == b'e' {
        let mut j = i + 1;
        let eneg = match b.get(j) {
            Some(b'-') => {
                j += 1;
                true
            }
            Some(b'+') => {
                j += 1;
                false
            }
            _ => false,
        };
        let exp_start = j;
        while j < n && b[j].is_ascii_digit() {
            // Saturate: anything this large goes to the slow path anyway.
            exp = (exp * 10 + i64::from(b[j] - b'0')).min(1 << 40);
            j += 1;
        }
        if j == exp_start {
            return Err(NumError::NotANumber);
        }
        if eneg {
            exp = -exp;
        }
        i = j;
    }
    let e10 = exp - frac as i64;
    // 19 digits always fit a u64 without wrapping.
    if digits <= 19 && mant < (1u64 << 53) && (-22..=22).contains(&e10) {
        let m = mant as f64;
        let v = if e10 >= 0 {
            m * POW10[e10 as usize]
        } else {
            m / POW10[(-e10) as usize]
        };
        // `v` is non-negative: setting the sign bit negates it (and gives -0.0 for "-0").
        return Ok((f64::from_bits(v.to_bits() | (u64::from(neg) << 63)), i));
    }
    slow(b, start, i)
}

/// Powers of ten as integers, for appending up to eight digits to a mantissa.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// Appends the run of decimal digits starting at `i` to `mant` (wrapping past 19 digits, which
/// the caller detects by counting). Reads eight bytes at a time (Lemire's SWAR digit parsing:
/// find the digit bytes with carry-free byte arithmetic, then combine pairs, quads and octets
/// with three multiplications), one byte at a time near the end of the input.
#[inline(always)]
fn digit_run(b: &[u8], mut i: usize, mut mant: u64) -> (u64, usize) {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    while let Some(Ok(chunk)) = b.get(i..i + 8).map(<[u8; 8]>::try_from) {
        // Digit bytes become 0..=9; a byte x is a digit iff x < 10, i.e. x + 0x76 stays below 0x80.
        let x = u64::from_le_bytes(chunk) ^ 0x3030_3030_3030_3030;
        let non_digit = (((x & LOW7) + 0x7676_7676_7676_7676) | x) & HIGH;
        let count = (non_digit.trailing_zeros() / 8) as usize;
        if count == 0 {
            return (mant, i);
        }
        // Keep the `count` leading digits, as the high (least significant in the sum) bytes.
        let v = if count == 8 {
            x
        } else {
            x << (8 * (8 - count))
        };
        let v = (v & 0x0f0f_0f0f_0f0f_0f0f).wrapping_mul(2561) >> 8;
        let v = (v & 0x00ff_00ff_00ff_00ff).wrapping_mul(6_553_601) >> 16;
        let v = (v & 0x0000_ffff_0000_ffff).wrapping_mul(42_949_672_960_001) >> 32;
        mant = mant.wrapping_mul(POW10_U64[count]).wrapping_add(v);
        i += count;
        if count < 8 {
            return (mant, i);
        }
    }
    while i < b.len() {
        let d = b[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        mant = mant.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    (mant, i)
}

#[cold]
#[inline(never)]
fn slow(b: &[u8], start: usize, end: usize) -> Result<(f64, usize), NumError> {
    let text = std::str::from_utf8(&b[start..end]).map_err(|_| NumError::NotANumber)?;
    text.parse::<f64>()
        .map(|v| (v, end))
        .map_err(|_| NumError::NotANumber)
}

/// Classifies a token that failed to parse or parsed to an unacceptable value: `BadNumber` for
/// NaN, infinities and huge magnitudes, `Unexpected` otherwise.
#[cold]
pub(crate) fn number_error(token: &[u8]) -> ParseErrorKind {
    let t = token
        .strip_prefix(b"-")
        .or_else(|| token.strip_prefix(b"+"))
        .unwrap_or(token);
    let lower = t[..t.len().min(8)].to_ascii_lowercase();
    let special = lower.starts_with(b"nan") || lower.starts_with(b"inf");
    let numeric = match parse_f64(token, 0) {
        Ok((_, end)) => end == token.len(),
        Err(_) => false,
    };
    if special || numeric {
        ParseErrorKind::BadNumber {
            found: crate::text::quote(token),
        }
    } else {
        ParseErrorKind::Unexpected {
            expected: "a number".into(),
            found: crate::text::quote(token),
        }
    }
}

/// Parses a whole token as a finite number of magnitude at most [`MAX_MAGNITUDE`].
pub(crate) fn parse_number_token(token: &[u8]) -> Result<f64, ParseErrorKind> {
    match parse_f64(token, 0) {
        Ok((v, end)) if end == token.len() && v.abs() <= MAX_MAGNITUDE => Ok(v),
        _ => Err(number_error(token)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(s: &str) {
        let Ok(expected) = s.parse::<f64>() else {
            panic!("std rejects {s}")
        };
        // Alone (the general path near the end of input) and followed by more text (the
        // short path, which needs a window of bytes).
        for (text, tail) in [(s.to_string(), 0), (format!("{s} 1234567890123456789"), 20)] {
            let Ok((v, end)) = parse_f64(text.as_bytes(), 0) else {
                panic!("rejects {s}")
            };
            assert_eq!(end, text.len() - tail, "{s}");
            assert_eq!(v.to_bits(), expected.to_bits(), "{s}: {v} vs {expected}");
        }
        // As a motion field (the short path when it applies), followed by each kind of
        // whitespace and enough bytes for the window.
        if expected.abs() <= MAX_MAGNITUDE {
            for sep in [" ", "\t", "\n", "\r\n"] {
                let text = format!("{s}{sep}1234567890123456789012345");
                let Some((v, end)) = parse_field(text.as_bytes(), 0) else {
                    panic!("field rejects {s:?}")
                };
                assert_eq!(end, s.len(), "{s}");
                assert_eq!(v.to_bits(), expected.to_bits(), "{s}: {v} vs {expected}");
            }
        }
    }

    #[test]
    fn matches_std_bit_for_bit_on_hand_picked_numbers() {
        for s in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0",
            ".0083333",
            "-.5",
            "5.",
            "1e5",
            "1E-5",
            "2.5e+3",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890123",
            "9007199254740993",
            "0.1",
            "0.30000000000000004",
            "-1.71443",
            "5.1072e-06",
            "-5.51764e-07",
            "7.62852e-016",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "4.9e-324",
            "1.7976931348623157e308",
            "1e400",
            "0.000000000000000762852",
            "-2.4699e-014",
            "179.999999",
            "-90.000001",
        ] {
            check(s);
        }
    }

    #[test]
    fn matches_std_bit_for_bit_on_random_numbers() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..200_000 {
            let r = next();
            let int = next() % 10u64.pow((r % 9) as u32 + 1);
            let frac_digits = (r >> 8) % 18;
            let frac = next() % 10u64.pow(frac_digits.min(18) as u32).max(1);
            let sign = if r & (1 << 20) != 0 { "-" } else { "" };
            let mut s = if frac_digits == 0 {
                format!("{sign}{int}")
            } else {
                format!("{sign}{int}.{frac:0width$}", width = frac_digits as usize)
            };
            if r & (1 << 21) != 0 {
                s.push_str(&format!("e{}", (next() % 60) as i64 - 30));
            }
            check(&s);
            // The shape the motion data has: up to seven digits each side of the point.
            let int = next() % 10u64.pow((r % 8) as u32);
            let frac_digits = (r >> 24) % 8 + 1;
            let frac = next() % 10u64.pow(frac_digits as u32);
            check(&format!(
                "{sign}{int}.{frac:0width$}",
                width = frac_digits as usize
            ));
            // Shortest round-trip output (what the BVH writer prints) parses back exactly.
            let f = f64::from_bits(next() >> 2) % 1e6;
            if f.is_finite() {
                check(&format!("{f}"));
            }
        }
    }

    #[test]
    fn a_field_is_a_number_followed_by_whitespace_or_the_end() {
        let pad = " 1234567890123456789";
        assert_eq!(parse_field(b"1.5", 0), Some((1.5, 3)));
        assert_eq!(
            parse_field(format!("-1.5{pad}").as_bytes(), 0),
            Some((-1.5, 4))
        );
        assert_eq!(
            parse_field(format!("-1e5\t{pad}").as_bytes(), 0),
            Some((-1e5, 4))
        );
        for bad in ["1.5x", "1.2.3", "1e", "nan", "--1"] {
            assert_eq!(parse_field(bad.as_bytes(), 0), None, "{bad}");
            assert_eq!(
                parse_field(format!("{bad}{pad}").as_bytes(), 0),
                None,
                "{bad} (padded)"
            );
        }
    }

    #[test]
    fn rejects_what_is_not_a_number() {
        for s in ["", "-", ".", "e5", "1e", "1e+", "abc", "+-1"] {
            let ok = matches!(parse_f64(s.as_bytes(), 0), Ok((_, end)) if end == s.len());
            assert!(!ok, "{s}");
            let padded = format!("{s} 1234567890123456789");
            let ok = matches!(parse_f64(padded.as_bytes(), 0), Ok((_, end)) if end == s.len());
            assert!(!ok, "{s} (padded)");
        }
        assert!(matches!(
            parse_number_token(b"nan"),
            Err(ParseErrorKind::BadNumber { .. })
        ));
        assert!(matches!(
            parse_number_token(b"-inf"),
            Err(ParseErrorKind::BadNumber { .. })
        ));
        assert!(matches!(
            parse_number_token(b"1e8"),
            Err(ParseErrorKind::BadNumber { .. })
        ));
        assert!(matches!(
            parse_number_token(b"1.2.3"),
            Err(ParseErrorKind::Unexpected { .. })
        ));
        assert_eq!(parse_number_token(b"-1e7"), Ok(-1e7));
    }
}
