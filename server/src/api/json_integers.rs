//! Integral numbers as integers. JSON has one number type, and JSON Schema (so the
//! OpenAPI document) counts `2.0` and `2e0` as the integer 2; serde refuses them for a
//! `u32`. [`rewrite`] turns each such literal of a body into plain digits before the body
//! is parsed — exactly, from the literal's digits, never through a float — and leaves
//! everything else byte for byte (strings, fractions, integers out of `i64`/`u64`
//! range), so parsing stays as strict as before (duplicate fields, unknown fields).

use std::borrow::Cow;

/// `body` with every integral non-integer number literal written as an integer.
pub fn rewrite(body: &[u8]) -> Cow<'_, [u8]> {
    let mut out: Option<Vec<u8>> = None;
    let (mut i, mut copied) = (0, 0);
    while i < body.len() {
        match body[i] {
            b'"' => i = skip_string(body, i),
            b'-' | b'0'..=b'9' => {
                let end = i + body[i..].iter().take_while(|b| b"+-.eE0123456789".contains(b)).count();
                let token = &body[i..end];
                if token.iter().any(|b| matches!(b, b'.' | b'e' | b'E'))
                    && let Some(int) = integral(token)
                {
                    let o = out.get_or_insert_with(|| Vec::with_capacity(body.len()));
                    o.extend_from_slice(&body[copied..i]);
                    o.extend_from_slice(int.as_bytes());
                    copied = end;
                }
                i = end;
            }
            _ => i += 1,
        }
    }
    match out {
        None => Cow::Borrowed(body),
        Some(mut o) => {
            o.extend_from_slice(&body[copied..]);
            Cow::Owned(o)
        }
    }
}

/// The index just past the string starting at `start` (a `"`), escapes skipped.
fn skip_string(body: &[u8], start: usize) -> usize {
    let mut i = start + 1;
    while i < body.len() {
        match body[i] {
            b'\\' => i += 2,
            b'"' => return i + 1,
            _ => i += 1,
        }
    }
    body.len()
}

/// The integer a JSON number literal equals, if it is integral and an `i64` or `u64`
/// holds it; `None` for fractions, malformed tokens (left to the parser) and the rest.
fn integral(token: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(token).ok()?;
    let (negative, unsigned) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    let (mantissa, exponent) = match unsigned.find(['e', 'E']) {
        Some(p) => (&unsigned[..p], unsigned[p + 1..].parse::<i64>().ok()?),
        None => (unsigned, 0),
    };
    let (int_part, frac_part) = match mantissa.split_once('.') {
        Some((_, "")) => return None, // `1.` is not JSON: leave it to the parser to refuse
        Some(parts) => parts,
        None => (mantissa, ""),
    };
    let digits_only = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    // JSON's own grammar (no `01`, no `+1`), so nothing invalid is made valid.
    let json_int = digits_only(int_part) && (int_part == "0" || !int_part.starts_with('0'));
    if !json_int || !(frac_part.is_empty() || digits_only(frac_part)) {
        return None;
    }
    let digits = format!("{int_part}{frac_part}");
    // Where the decimal point falls in `digits` once the exponent is applied.
    let point = (int_part.len() as i64).checked_add(exponent)?;
    let int_digits = if point >= digits.len() as i64 {
        if point > 40 {
            return None; // far beyond u64: leave it to the parser
        }
        format!("{digits}{}", "0".repeat((point - digits.len() as i64) as usize))
    } else {
        let cut = point.max(0) as usize;
        if !digits[cut..].bytes().all(|b| b == b'0') {
            return None; // a fraction
        }
        digits[..cut].to_string()
    };
    let magnitude: i128 =
        if int_digits.is_empty() { 0 } else { int_digits.trim_start_matches('0').parse().unwrap_or(0) };
    let value = if negative { -magnitude } else { magnitude };
    (i128::from(i64::MIN)..=i128::from(u64::MAX)).contains(&value).then(|| value.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(s: &str) -> String {
        String::from_utf8(rewrite(s.as_bytes()).into_owned()).unwrap()
    }

    #[test]
    fn integral_literals_become_integers_exactly() {
        assert_eq!(
            r(r#"{"a": 2.0, "b": 1722762403922.0, "c": 1.5e1, "d": -3e0, "e": 0.0, "f": -0.0}"#),
            r#"{"a": 2, "b": 1722762403922, "c": 15, "d": -3, "e": 0, "f": 0}"#
        );
        assert_eq!(
            r("[9007199254740993.0, 18446744073709551615.0, 1e2, 100E-2]"),
            "[9007199254740993, 18446744073709551615, 100, 1]"
        );
    }

    #[test]
    fn everything_else_is_left_as_it_was() {
        for s in [
            r#"{"a": 2.5, "b": 1e-3, "c": 7, "d": -12}"#,
            r#"{"s": "2.0 and 1e3", "t": "a \"3.0\" b", "u": "\\", "v": 4.25}"#,
            "[18446744073709551616.0, -9223372036854775809.0, 1e400]",
            "[1., 01.0, 1.0.0, 1e, 1e5e5, .5, -, 1e-9223372036854775808, 5e9223372036854775807]",
        ] {
            assert_eq!(r(s), s, "{s}");
        }
        assert!(matches!(rewrite(b"{\"a\": 1}"), Cow::Borrowed(_)), "no copy when nothing changes");
    }
}
