//! Error reports that point into a problem file, rendered like rustc's:
//!
//! ```text
//! error: unknown symbol `x3` in the dynamics of `x2`
//!   --> bad.toml:12:12
//!    |
//! 12 | x2 = "x1 + x3"
//!    |            ^^ not declared
//!    |
//!    = help: did you mean `x2`?
//! ```

use std::fmt;
use std::ops::Range;

/// One problem found in a file: a message, the byte span it points at (if any), a short
/// label under the caret line, and notes/help lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The headline, after `error: `.
    pub message: String,
    /// Byte range in the source text (`None`: the whole file, no snippet).
    pub span: Option<Range<usize>>,
    /// Text printed after the carets.
    pub label: String,
    /// `= note: ...` lines.
    pub notes: Vec<String>,
    /// `= help: ...` line.
    pub help: Option<String>,
    /// Further places shown after the main one (`::: file:line:col`), each with a label:
    /// e.g. where a definition used at the main span says the offending thing.
    pub secondary: Vec<(Range<usize>, String)>,
}

impl Diagnostic {
    /// A diagnostic with a message and no location yet.
    #[must_use]
    pub fn new(message: impl Into<String>) -> Self {
        Diagnostic {
            message: message.into(),
            span: None,
            label: String::new(),
            notes: Vec::new(),
            help: None,
            secondary: Vec::new(),
        }
    }
    /// Adds a further place with its label.
    #[must_use]
    pub fn also_at(mut self, span: Range<usize>, label: impl Into<String>) -> Self {
        self.secondary.push((span, label.into()));
        self
    }
    /// Sets the span and its label.
    #[must_use]
    pub fn at(mut self, span: Range<usize>, label: impl Into<String>) -> Self {
        self.span = Some(span);
        self.label = label.into();
        self
    }
    /// Adds a note line.
    #[must_use]
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    /// Sets the help line.
    #[must_use]
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// A named source text (the problem file) against which spans are rendered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceFile {
    /// The name printed in `--> name:line:col` (the path as given by the user).
    pub name: String,
    /// The full text.
    pub text: String,
}

impl SourceFile {
    /// A source file from its name and text.
    #[must_use]
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }

    /// 1-based line and column (in chars) of byte offset `pos` (clamped to the text).
    #[must_use]
    pub fn line_col(&self, pos: usize) -> (usize, usize) {
        let pos = floor_char_boundary(&self.text, pos.min(self.text.len()));
        let before = &self.text[..pos];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = self.text[line_start..pos].chars().count() + 1;
        (line, col)
    }

    /// Renders `diag` as text (several lines, ending with a newline).
    #[must_use]
    pub fn render(&self, diag: &Diagnostic) -> String {
        let mut out = format!("error: {}\n", diag.message);
        // one gutter width for every snippet: that of the largest line number shown
        let width = diag
            .span
            .iter()
            .chain(diag.secondary.iter().map(|(s, _)| s))
            .map(|s| self.line_col(s.start).0.to_string().len())
            .max();
        let gutter = " ".repeat(width.unwrap_or(0));
        match &diag.span {
            Some(span) => out += &self.snippet(span, &diag.label, &gutter, "-->"),
            None => out += &format!("{gutter}--> {}\n", self.name),
        }
        for (span, label) in &diag.secondary {
            out += &format!("{gutter} |\n");
            out += &self.snippet(span, label, &gutter, ":::");
        }
        if !diag.notes.is_empty() || diag.help.is_some() {
            out += &format!("{gutter} |\n");
        }
        for note in &diag.notes {
            out += &format!("{gutter} = note: {note}\n");
        }
        if let Some(help) = &diag.help {
            out += &format!("{gutter} = help: {help}\n");
        }
        out
    }

    /// `--> file:line:col`, the source line and carets under `span` with `label`.
    fn snippet(&self, span: &Range<usize>, label: &str, gutter: &str, arrow: &str) -> String {
        let start = floor_char_boundary(&self.text, span.start.min(self.text.len()));
        let (line, col) = self.line_col(start);
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = self.text[start..].find('\n').map_or(self.text.len(), |i| start + i);
        let line_text = self.text[line_start..line_end].trim_end_matches('\r');
        let end = floor_char_boundary(&self.text, span.end.clamp(start, line_end));
        let mut width = self.text[start..end].chars().count().max(1);
        let chars: Vec<char> = line_text.chars().collect();
        // The span's first character, as an index into the line's characters.
        let c0 = self.text[line_start..start].chars().count().min(chars.len());
        let (lo, hi) = if chars.len() > SNIPPET_MAX_CHARS {
            // A span longer than the window shows its first 2 SNIPPET_CONTEXT characters.
            let shown = if width > 2 * SNIPPET_CONTEXT { 2 * SNIPPET_CONTEXT } else { width + SNIPPET_CONTEXT };
            (c0.saturating_sub(SNIPPET_CONTEXT), (c0 + shown).min(chars.len()))
        } else {
            (0, chars.len())
        };
        width = width.min(hi.saturating_sub(c0)).max(1);
        let cut_left = if lo > 0 { CUT } else { "" };
        let cut_right = if hi < chars.len() { CUT } else { "" };
        let line_text: String = cut_left.chars().chain(chars[lo..hi].iter().copied()).chain(cut_right.chars()).collect();
        let pad: String = cut_left
            .chars()
            .map(|_| ' ')
            .chain(chars[lo..c0].iter().map(|&ch| if ch == '\t' { '\t' } else { ' ' }))
            .collect();
        let num = format!("{line:<w$}", w = gutter.len());
        let label = if label.is_empty() { String::new() } else { format!(" {label}") };
        let mut out = format!("{gutter}{arrow} {}:{line}:{col}\n", self.name);
        out += &format!("{gutter} |\n");
        out += &format!("{num} | {line_text}\n");
        out += &format!("{gutter} | {pad}{}{label}\n", "^".repeat(width));
        out
    }
}

/// Longest source line a snippet shows whole. A longer one (a generated formula can run to
/// thousands of characters) is cut to [`SNIPPET_CONTEXT`] characters either side of the
/// span, the cuts marked with [`CUT`].
const SNIPPET_MAX_CHARS: usize = 120;
/// See [`SNIPPET_MAX_CHARS`].
const SNIPPET_CONTEXT: usize = 50;
/// Marks where a long line was cut.
const CUT: &str = "...";

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Everything wrong with one problem file: the diagnostics and the source they point into.
/// `Display` renders all of them, separated by blank lines.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct FileError {
    /// The file.
    pub source_file: SourceFile,
    /// At least one diagnostic, in file order where possible.
    pub diagnostics: Vec<Diagnostic>,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}", self.source_file.render(d))?;
        }
        if self.diagnostics.len() > 1 {
            write!(f, "\nerror: {} problems found in {}", self.diagnostics.len(), self.source_file.name)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let src = SourceFile::new("a.toml", "ab\ncdé f\n");
        assert_eq!(src.line_col(0), (1, 1));
        assert_eq!(src.line_col(3), (2, 1));
        // 'f' comes after the 2-byte 'é': byte 8, char column 5
        assert_eq!(src.line_col(8), (2, 5));
    }

    #[test]
    fn render_caret() {
        let src = SourceFile::new("a.toml", "[dynamics]\nx2 = \"x1 + x3\"\n");
        let d = Diagnostic::new("unknown symbol `x3`")
            .at(22..24, "not declared")
            .help("did you mean `x2`?");
        let text = src.render(&d);
        assert_eq!(
            text,
            "error: unknown symbol `x3`\n --> a.toml:2:12\n  |\n2 | x2 = \"x1 + x3\"\n  |            ^^ not declared\n  |\n  = help: did you mean `x2`?\n"
        );
    }

    /// A line longer than SNIPPET_MAX_CHARS is shown as a window around the span, cut on
    /// both sides with `...`, the carets still under the span; the column is the real one.
    #[test]
    fn long_line_is_cut_around_the_span() {
        let formula = format!("{} + y + {}", vec!["x"; 1000].join(" + "), vec!["x"; 1000].join(" + "));
        let text = format!("[dynamics]\nx = \"{formula}\"\n");
        let start = text.find(" y ").unwrap() + 1;
        let src = SourceFile::new("a.toml", &text);
        let out = src.render(&Diagnostic::new("unknown symbol `y`").at(start..start + 1, "not declared"));
        let lines: Vec<&str> = out.lines().collect();
        let col = start - text.find('x').unwrap() + 1;
        assert_eq!(lines[1], format!(" --> a.toml:2:{col}"));
        let (shown, carets) = (lines[3], lines[4]);
        assert!(shown.len() < 2 * SNIPPET_CONTEXT + 20, "{shown}");
        assert!(shown.starts_with("2 | ...") && shown.ends_with("..."), "{shown}");
        let at = carets.find('^').unwrap();
        assert_eq!(&shown[at..at + 1], "y", "{shown}\n{carets}");
        assert!(carets.ends_with("^ not declared"), "{carets}");
        // A span longer than the window (a whole long formula) shows its start, cut.
        let out = src.render(&Diagnostic::new("no control appears").at(text.find('x').unwrap()..text.len() - 2, "here"));
        let lines: Vec<&str> = out.lines().collect();
        assert!(lines[3].len() < 2 * SNIPPET_CONTEXT + 30 && lines[3].ends_with(CUT), "{}", lines[3]);
        assert_eq!(lines[4].matches('^').count(), 2 * SNIPPET_CONTEXT, "{}", lines[4]);
        // A short line is shown whole.
        let src = SourceFile::new("b.toml", "x = \"y\"\n");
        let out = src.render(&Diagnostic::new("unknown symbol `y`").at(5..6, "not declared"));
        assert!(out.contains("1 | x = \"y\"\n") && !out.contains(CUT), "{out}");
    }
}
