//! Decimal numbers: a hand-written parser for the motion data, bit-identical to
//! `str::parse::<f64>`.
//!
//! Clinger (1990), "How to read floating point numbers accurately": when the decimal mantissa `m`
//! is below 2^53 and the power of ten `|e| ≤ 22`, both `m` and `10^|e|` are exact doubles, so one
//! IEEE multiplication or division gives the correctly rounded result. Mocap numbers (a few
//! integer digits, up to a dozen decimals, small exponents) take that path; anything else (more
//! than 2^53 in the mantissa, large exponents) is handed to the standard library.
//!
//! The usual shape, `[+-]d{0,7}[.d{0,7}]`, is read without loops from an 18-byte window: each
//! run of digits is found and valued eight bytes at a time (SWAR), so the only branches left are
//! ones the predictor gets right.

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
#[inline(always)]
pub(crate) fn parse_f64(b: &[u8], start: usize) -> Result<(f64, usize), NumError> {
    let window = b
        .get(start..start + SHORT_WINDOW)
        .and_then(|w| w.as_array());
    if let Some(&window) = window
        && let Some((v, len)) = parse_short(window)
    {
        return Ok((v, start + len));
    }
    parse_general(b, start)
}

/// A number that fills a whitespace-delimited field: [`parse_f64`] followed by whitespace or
/// the end of the input. `None` when the field is not exactly a number.
#[inline(always)]
pub(crate) fn parse_field(b: &[u8], start: usize) -> Option<(f64, usize)> {
    let window = b
        .get(start..start + SHORT_WINDOW)
        .and_then(|w| w.as_array());
    if let Some(&window) = window
        && let Some((v, len)) = parse_short(window)
        && crate::text::is_space(window[len.min(SHORT_WINDOW - 1)])
    {
        return Some((v, start + len));
    }
    match parse_general(b, start) {
        Ok((v, end)) if b.get(end).is_none_or(|&t| crate::text::is_space(t)) => Some((v, end)),
        _ => None,
    }
}

/// Bytes [`parse_short`] looks at: a sign, 7 digits, a point, 7 digits, and the byte after.
const SHORT_WINDOW: usize = 18;

/// Eight bytes from `w[at..]` as a little-endian word, digits mapped to 0..=9.
#[inline(always)]
fn word(w: &[u8; SHORT_WINDOW], at: usize) -> u64 {
    let mut bytes = [0u8; 8];
    // `at` ≤ 9 by construction; the mask lets the compiler drop the bounds check.
    let at = at.min(SHORT_WINDOW - 8);
    bytes.copy_from_slice(&w[at..at + 8]);
    u64::from_le_bytes(bytes) ^ 0x3030_3030_3030_3030
}

/// Number of leading digit bytes (0..=8) of a [`word`]: a byte x is a digit iff x < 10, i.e.
/// x + 0x76 stays below 0x80 (carry-free: the high bit is masked first and ORed back).
#[inline(always)]
fn leading_digits(x: u64) -> usize {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let non_digit = (((x & LOW7) + 0x7676_7676_7676_7676) | x) & HIGH;
    (non_digit.trailing_zeros() / 8) as usize
}

/// The value of the first `count` (0..=7) digits of a [`word`] (Lemire's SWAR: move them to the
/// high bytes, then combine pairs, quads and octets with three multiplications).
#[inline(always)]
fn digits_value(x: u64, count: usize) -> u64 {
    // Two shifts so that count = 0 shifts everything out (a single shift by 64 would not).
    let v = (x << (8 * (7 - count))) << 8;
    let v = (v & 0x0f0f_0f0f_0f0f_0f0f).wrapping_mul(2561) >> 8;
    let v = (v & 0x00ff_00ff_00ff_00ff).wrapping_mul(6_553_601) >> 16;
    (v & 0x0000_ffff_0000_ffff).wrapping_mul(42_949_672_960_001) >> 32
}

/// The common case, without loops: `[+-]d{0,7}[.d{0,7}]` with at least one digit and no
/// exponent, where the mantissa has at most 14 digits so the Clinger fast path applies. Returns
/// the value and the length, or `None` to take the general path.
#[inline(always)]
fn parse_short(w: [u8; SHORT_WINDOW]) -> Option<(f64, usize)> {
    let neg = w[0] == b'-';
    let s = usize::from(neg || w[0] == b'+');
    let x = word(&w, s);
    let int_digits = leading_digits(x);
    if int_digits == 8 {
        return None;
    }
    let int = digits_value(x, int_digits);
    let mut end = s + int_digits;
    let mut value = int as f64;
    let mut digits = int_digits;
    if w[end.min(SHORT_WINDOW - 1)] == b'.' {
        let y = word(&w, end + 1);
        let frac_digits = leading_digits(y);
        if frac_digits == 8 {
            return None;
        }
        let mant = int * POW10_U64[frac_digits] + digits_value(y, frac_digits);
        value = mant as f64 / POW10[frac_digits];
        end += 1 + frac_digits;
        digits += frac_digits;
    }
    if digits == 0 || (w[end.min(SHORT_WINDOW - 1)] | 0x20) == b'e' {
        return None;
    }
    // `value` is non-negative: setting the sign bit negates it (and gives -0.0 for "-0").
    Some((
        f64::from_bits(value.to_bits() | (u64::from(neg) << 63)),
        end,
    ))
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
