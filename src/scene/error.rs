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

/// `literal` as a message says it: as it is up to `longest` characters; beyond, a number in
/// scientific notation and anything else cut in the middle (a refused value is echoed, and
/// may be of any length).
pub fn shortened(literal: &str, longest: usize) -> String {
    let chars: Vec<char> = literal.chars().collect();
    if chars.len() <= longest {
        return literal.to_string();
    }
    match literal.parse::<f64>() {
        Ok(v) => format!("{v:e}"),
        Err(_) => {
            let head: String = chars[..longest / 2].iter().collect();
            let tail: String = chars[chars.len() - longest / 4..].iter().collect();
            format!("{head}…{tail}")
        }
    }
}

/// serde echoes a value it refuses in full between backticks (1e300 as 301 digits): a long
/// number is said in scientific notation, any other long literal cut in the middle. The column
/// still points at the value itself.
pub(super) fn shortened_literals(message: &str) -> String {
    // A string is echoed in double quotes: `invalid type: string "…", expected …`.
    let string = "invalid type: string \"";
    if let (Some(rest), Some(end)) = (message.strip_prefix(string), message.rfind("\", expected")) {
        if end >= string.len() {
            let value = &rest[..end - string.len()];
            return format!("{string}{}{}", shortened(value, 32), &message[end..]);
        }
    }
    let parts: Vec<&str> = message.split('`').collect();
    let short = parts.iter().enumerate().map(|(k, part)| {
        let inside = k % 2 == 1 && k + 1 < parts.len();
        match inside {
            true => shortened(part, 32),
            false => part.to_string(),
        }
    });
    short.collect::<Vec<_>>().join("`")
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
        assert_eq!(shortened("12345", 4), "1e4");
        assert_eq!(shortened("1234", 4), "1234");
        assert_eq!(shortened(&"ab".repeat(10), 8), "abab…ab");
        // A character is one, whatever its bytes.
        assert_eq!(shortened(&"é".repeat(9), 8), "éééé…éé");
    }

    #[test]
    fn display_is_one_line() {
        let e = SceneError::at(Path::new("s.toml"), "x\ny", 2..3, "bad\nthing");
        assert_eq!(e.to_string(), "s.toml:2:1: bad thing");
    }
}
