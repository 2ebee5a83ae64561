//! Mapping positions inside a decoded TOML string back to the file.
//!
//! A formula's parse error has a byte span in the *decoded* string; the file holds the
//! string with its quotes and escapes. [`StringMap::new`] decodes the raw token again and
//! records, for every decoded byte, the file offset it came from (TOML 1.0 string forms:
//! basic `"..."`, literal `'...'`, multi-line `"""..."""` and `'''...'''`).

use std::ops::Range;

/// Decoded-byte to file-offset map of one TOML string token.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StringMap {
    /// `offsets[i]` = file byte offset of decoded byte `i`; one extra entry for the end.
    offsets: Vec<usize>,
}

impl StringMap {
    /// Builds the map for the token `text[span]`, provided its decoding equals `value`
    /// (otherwise `None`, and callers point at the whole token).
    #[must_use]
    pub fn new(text: &str, span: Range<usize>, value: &str) -> Option<Self> {
        let raw = text.get(span.clone())?;
        let (decoded, mut offsets) = decode(raw)?;
        if decoded != value {
            return None;
        }
        for o in &mut offsets {
            *o += span.start;
        }
        Some(StringMap { offsets })
    }

    /// The file span of the decoded byte range `r` (clamped).
    #[must_use]
    pub fn file_span(&self, r: Range<usize>) -> Range<usize> {
        let last = self.offsets.len() - 1;
        let start = self.offsets[r.start.min(last)];
        let end = if r.end > r.start {
            // end of the last byte of the range: offset of the byte after it
            self.offsets[r.end.min(last)]
        } else {
            start
        };
        start..end.max(start)
    }
}

/// Decodes a raw TOML string token, returning the value and per-byte raw offsets (plus the
/// end). `None` if the token is not a string.
fn decode(raw: &str) -> Option<(String, Vec<usize>)> {
    let (delim, basic) = if raw.starts_with("\"\"\"") {
        ("\"\"\"", true)
    } else if raw.starts_with("'''") {
        ("'''", false)
    } else if raw.starts_with('"') {
        ("\"", true)
    } else if raw.starts_with('\'') {
        ("'", false)
    } else {
        return None;
    };
    if raw.len() < 2 * delim.len() || !raw.ends_with(delim) {
        return None;
    }
    let multi = delim.len() == 3;
    let mut start = delim.len();
    let end = raw.len() - delim.len();
    if multi {
        // a newline right after the opening delimiter is trimmed
        if raw[start..].starts_with("\r\n") {
            start += 2;
        } else if raw[start..].starts_with('\n') {
            start += 1;
        }
    }
    let body = &raw[start..end];
    let mut out = String::new();
    let mut offsets = Vec::new();
    let push = |out: &mut String, offsets: &mut Vec<usize>, s: &str, at: usize| {
        out.push_str(s);
        offsets.extend(std::iter::repeat_n(at, s.len()));
    };
    if !basic {
        push(&mut out, &mut offsets, body, 0);
        offsets = (start..end).collect();
        offsets.push(end);
        return Some((out, offsets));
    }
    let bytes = body.as_bytes();
    let mut i = 0;
    while i < body.len() {
        let at = start + i;
        if bytes[i] != b'\\' {
            let ch = body[i..].chars().next()?;
            let len = ch.len_utf8();
            out.push(ch);
            offsets.extend(at..at + len);
            i += len;
            continue;
        }
        let esc = *bytes.get(i + 1)?;
        let simple = match esc {
            b'b' => Some("\u{8}"),
            b't' => Some("\t"),
            b'n' => Some("\n"),
            b'f' => Some("\u{c}"),
            b'r' => Some("\r"),
            b'"' => Some("\""),
            b'\\' => Some("\\"),
            b'e' => Some("\u{1b}"),
            _ => None,
        };
        if let Some(s) = simple {
            push(&mut out, &mut offsets, s, at);
            i += 2;
            continue;
        }
        let hex_len = match esc {
            b'u' => 4,
            b'U' => 8,
            b'x' => 2,
            _ => 0,
        };
        if hex_len > 0 {
            let hex = body.get(i + 2..i + 2 + hex_len)?;
            let ch = char::from_u32(u32::from_str_radix(hex, 16).ok()?)?;
            let mut buf = [0u8; 4];
            push(&mut out, &mut offsets, ch.encode_utf8(&mut buf), at);
            i += 2 + hex_len;
            continue;
        }
        if multi {
            // line-ending backslash: skip whitespace and newlines up to the next content
            let rest = &body[i + 1..];
            let trimmed = rest.trim_start_matches([' ', '\t']);
            if trimmed.starts_with('\n') || trimmed.starts_with("\r\n") {
                let after = rest.trim_start_matches([' ', '\t', '\n', '\r']);
                i = body.len() - after.len();
                continue;
            }
        }
        return None;
    }
    offsets.push(start + body.len());
    Some((out, offsets))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(text: &str, value: &str, decoded_range: Range<usize>, expect: &str) {
        let start = text.find(['"', '\'']).unwrap();
        let map = StringMap::new(text, start..text.len(), value).expect("decodes");
        let span = map.file_span(decoded_range);
        assert_eq!(&text[span], expect);
    }

    #[test]
    fn basic_string() {
        check("x = \"a + bb\"", "a + bb", 4..6, "bb");
    }

    #[test]
    fn escapes_shift_positions() {
        // decoded: `\u{e9} + zz` where é is written \u00E9 (6 raw bytes, 2 decoded)
        let text = "x = \"\\u00E9 + zz\"";
        check(text, "\u{e9} + zz", 5..7, "zz");
        let text = "x = \"\\\"a\\\" + zz\"";
        check(text, "\"a\" + zz", 6..8, "zz");
    }

    #[test]
    fn literal_and_multiline() {
        check("x = 'a \\ zz'", "a \\ zz", 4..6, "zz");
        check("x = '''\nab zz'''", "ab zz", 3..5, "zz");
        check("x = \"\"\"\nab \\\n   zz\"\"\"", "ab zz", 3..5, "zz");
    }

    #[test]
    fn mismatch_gives_none() {
        assert!(StringMap::new("x = \"ab\"", 4..8, "abc").is_none());
        assert!(StringMap::new("x = 12", 4..6, "12").is_none());
    }
}
