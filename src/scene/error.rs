//! Scene errors that point at the offending file, line and column.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A bad scene: always reported as one line, `file:line:column: message`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line and column, when the error has a place in the file.
    pub location: Option<(usize, usize)>,
    pub message: String,
}

impl SceneError {
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            location: None,
            message: message.into(),
        }
    }

    /// An error at byte offset `span.start` of `text`.
    pub fn at(file: &Path, text: &str, span: Range<usize>, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            location: Some(line_column(text, span.start)),
            message: message.into(),
        }
    }

    pub fn line(&self) -> Option<usize> {
        self.location.map(|(line, _)| line)
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let message = self.message.replace('\n', " ");
        match self.location {
            Some((line, column)) => write!(f, "{}:{line}:{column}: {message}", self.file.display()),
            None => write!(f, "{}: {message}", self.file.display()),
        }
    }
}

impl std::error::Error for SceneError {}

/// A finding that does not stop the load, at the place in the scene file it is of where it has
/// one (the mesh, the OBJ `file`, the `[[imports]]` entry): said as `file:line:column: text`.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub text: String,
    /// 1-based line and column in the scene file.
    pub location: Option<(usize, usize)>,
}

impl Warning {
    pub fn new(text: impl Into<String>) -> Self {
        Warning {
            text: text.into(),
            location: None,
        }
    }

    /// `text` at byte offset `span.start` of the scene file's `source`.
    pub fn at(source: &str, span: Range<usize>, text: impl Into<String>) -> Self {
        Warning {
            text: text.into(),
            location: Some(line_column(source, span.start)),
        }
    }
}

impl std::ops::Deref for Warning {
    type Target = str;
    fn deref(&self) -> &str {
        &self.text
    }
}

impl PartialEq<str> for Warning {
    fn eq(&self, other: &str) -> bool {
        self.text == other
    }
}

impl PartialEq<&str> for Warning {
    fn eq(&self, other: &&str) -> bool {
        self.text == *other
    }
}

impl PartialEq<String> for Warning {
    fn eq(&self, other: &String) -> bool {
        &self.text == other
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// `literal` as a message says it: as it is up to `longest` characters, beyond that its first
/// `longest` and the rest counted, as the log bounds a message (a refused value is echoed, and
/// may be of any length).
pub fn shortened(literal: &str, longest: usize) -> String {
    let mut chars = literal.chars();
    let head: String = chars.by_ref().take(longest).collect();
    match chars.count() {
        0 => head,
        1 => format!("{head} … (1 more character)"),
        rest => format!("{head} … ({rest} more characters)"),
    }
}

/// A number serde echoes (1e300 as 301 digits) in scientific notation where it is long.
fn shortened_number(literal: &str, longest: usize) -> String {
    match literal.parse::<f64>() {
        Ok(v) if literal.chars().count() > longest => {
            let exact = format!("{v:e}");
            if exact.len() <= 16 {
                return exact;
            }
            // Six significant digits, the mantissa's trailing zeros dropped.
            let rounded = format!("{v:.5e}");
            let (mantissa, exponent) = rounded.split_once('e').unwrap_or((&rounded, "0"));
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => shortened(literal, longest),
    }
}

/// serde echoes a value it refuses in full, a number between backticks and a string in quotes:
/// a long number is said in scientific notation, anything else long cut. The column still
/// points at the value itself.
pub(super) fn shortened_literals(message: &str) -> String {
    const LONGEST: usize = 32;
    let string = "invalid type: string \"";
    if let (Some(rest), Some(end)) = (message.strip_prefix(string), message.rfind("\", expected")) {
        if end >= string.len() {
            let value = &rest[..end - string.len()];
            return format!("{string}{}{}", shortened(value, LONGEST), &message[end..]);
        }
    }
    let parts: Vec<&str> = message.split('`').collect();
    let short = parts.iter().enumerate().map(|(k, part)| {
        let inside = k % 2 == 1 && k + 1 < parts.len();
        let before = if k > 0 { parts[k - 1] } else { "" };
        let number = before.ends_with("integer ") || before.ends_with("floating point ");
        match (inside, number) {
            (true, true) => shortened_number(part, LONGEST),
            (true, false) => shortened(part, LONGEST),
            (false, _) => part.to_string(),
        }
    });
    short.collect::<Vec<_>>().join("`")
}

/// serde's words for Rust's types in the format's: `map` is what the format calls a map, with
/// its article ("a table" in TOML, "an object" in JSON).
pub(super) fn in_format_words(message: &str, map: &str) -> String {
    let mut m = message.to_string();
    for (rust, words) in [
        ("expected u64", "expected a whole number, 0 or more"),
        ("expected u32", "expected a whole number, 0 or more"),
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        // serde's data model names arrays and maps sequences and maps.
        ("invalid type: sequence", "invalid type: an array"),
        ("expected a sequence", "expected an array"),
    ] {
        m = m.replace(rust, words);
    }
    m.replace("invalid type: map", &format!("invalid type: {map}"))
        .replace("expected a map", &format!("expected {map}"))
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 8), (2, 3));
        assert_eq!(line_column(text, 999), (3, 1));
    }

    #[test]
    fn long_literals_are_said_short() {
        assert_eq!(shortened("1234", 4), "1234");
        assert_eq!(
            shortened(&"ab".repeat(10), 8),
            "abababab … (12 more characters)"
        );
        // A character is one, whatever its bytes.
        assert_eq!(
            shortened(&"é".repeat(9), 8),
            "éééééééé … (1 more character)"
        );
        assert_eq!(shortened_number("12345", 4), "1.2345e4");
        assert_eq!(
            shortened_number(&format!("1{}.0", "0".repeat(300)), 32),
            "1e300"
        );
        assert_eq!(
            shortened_number(&std::f64::consts::PI.to_string(), 8),
            "3.14159e0"
        );
        // Only what serde echoes as a number is said as one: digits in quotes are a string.
        let m = format!(
            "invalid type: string \"{}\", expected a number",
            "1".repeat(40)
        );
        let said = format!(
            "invalid type: string \"{} … (8 more characters)\", expected a number",
            "1".repeat(32)
        );
        assert_eq!(shortened_literals(&m), said);
        let m = format!(
            "invalid type: floating point `{}`, expected a whole number",
            "9".repeat(40)
        );
        assert_eq!(
            shortened_literals(&m),
            "invalid type: floating point `1e40`, expected a whole number"
        );
        let m = format!("unknown variant `{}`, expected `grid`", "7".repeat(40));
        assert!(
            shortened_literals(&m).contains("(8 more characters)"),
            "{m}"
        );
    }

    #[test]
    fn display_is_one_line() {
        let e = SceneError::at(Path::new("s.toml"), "x\ny", 2..3, "bad\nthing");
        assert_eq!(e.to_string(), "s.toml:2:1: bad thing");
    }
}
