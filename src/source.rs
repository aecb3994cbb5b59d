//! Positions in input files, and the error that points at one.
//!
//! Every reader (XML trees, the TOML manifest) and the lowering report bad input as
//! an [`InputError`]: a message plus, where there is one, the file, line and column
//! it is about. The command line prints it as `file:line:column: message` and
//! exits with code 2.
//!
//! [`read_text`] is how every input file is read: at most [`MAX_FILE_BYTES`],
//! valid UTF-8, no NUL character, so that a hostile file is refused before any
//! parser sees it and memory stays bounded.

use std::fmt;
use std::io::Read;
use std::path::Path;
use std::sync::Arc;

/// The largest input file read (16 MiB). Real behavior trees and manifests are
/// a few kilobytes; the cap bounds the memory a hostile file can make the
/// readers use.
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// Read the text file at `path` (named `file` in errors): refused if it cannot
/// be read, is larger than [`MAX_FILE_BYTES`], is not UTF-8 or holds a NUL
/// character (neither XML nor TOML allows one).
pub fn read_text(path: &Path, file: &Arc<str>) -> Result<String, InputError> {
    let cannot = |e: std::io::Error| InputError::in_file(file, format!("cannot read file: {e}"));
    // Opened without blocking, then checked: opening a FIFO would wait for a
    // writer for ever, and a device may never end.
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let handle = options.open(path).map_err(cannot)?;
    if !handle.metadata().map_err(cannot)?.is_file() {
        return Err(InputError::in_file(
            file,
            "not a regular file (a FIFO, device or folder): input files must be regular files",
        ));
    }
    // Room for the file as the file system reports it (and one byte more, to
    // see the end in the same call), so a project of many small files does
    // not touch a large fresh buffer for each; the size is only a hint.
    let hint = handle.metadata().map(|m| m.len()).unwrap_or(0);
    let mut bytes = Vec::with_capacity(hint.min(MAX_FILE_BYTES) as usize + 1);
    // One byte past the cap tells a file at the cap from a larger one, without
    // trusting the size the file system reports (a device or a growing file).
    handle
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(InputError::in_file(
            file,
            format!(
                "file larger than {} MiB ({MAX_FILE_BYTES} bytes), the limit for an input file",
                MAX_FILE_BYTES >> 20
            ),
        ));
    }
    decode(bytes, file)
}

/// The text of `bytes`, the contents of `file`: UTF-8 without NUL, else an
/// error at the first offending character.
pub fn decode(bytes: Vec<u8>, file: &Arc<str>) -> Result<String, InputError> {
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let bytes = e.as_bytes();
            let at = e.utf8_error().valid_up_to();
            // The prefix is valid UTF-8 by definition of `valid_up_to`.
            let before = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
            let pos = SourcePos::at_offset(file, before, at);
            return Err(InputError::at(
                pos,
                format!(
                    "invalid UTF-8 (byte 0x{:02X}): input files must be UTF-8",
                    bytes[at]
                ),
            ));
        }
    };
    if let Some(at) = text.find('\0') {
        return Err(InputError::at(
            SourcePos::at_offset(file, &text, at),
            "NUL character: not allowed in XML or TOML",
        ));
    }
    Ok(text)
}

/// A place in an input file: 1-based line and column (the column counts
/// characters, not bytes).
#[derive(
    Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct SourcePos {
    /// The file as it was named to the reader (not canonicalised).
    pub file: Arc<str>,
    pub line: usize,
    pub column: usize,
}

impl SourcePos {
    /// Line and column (1-based) in `file`.
    pub fn new(file: &Arc<str>, line: usize, column: usize) -> Self {
        SourcePos {
            file: Arc::clone(file),
            line,
            column,
        }
    }

    /// The position of byte offset `offset` of `text`, the contents of `file`.
    pub fn at_offset(file: &Arc<str>, text: &str, offset: usize) -> Self {
        let (line, column) = crate::ltl::parse::line_column(text, offset);
        SourcePos::new(file, line, column)
    }
}

/// Line starts of a text, so that many offsets can be turned into line and
/// column without rescanning the text for each (a manifest has thousands).
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    /// The position of byte offset `offset` of `text` (the text this index
    /// was built from): 1-based line, and column in characters.
    pub fn pos(&self, file: &Arc<str>, text: &str, offset: usize) -> SourcePos {
        let offset = offset.min(text.len());
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let column = text
            .get(start..offset)
            .map_or(offset - start, |t| t.chars().count())
            + 1;
        SourcePos::new(file, line, column)
    }
}

impl fmt::Display for SourcePos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// Bad input: what is wrong, and where when that is known.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    pub pos: Option<SourcePos>,
    pub message: String,
}

impl InputError {
    /// An error at `pos`.
    pub fn at(pos: SourcePos, message: impl Into<String>) -> Self {
        InputError {
            pos: Some(pos),
            message: message.into(),
        }
    }

    /// An error about a file as a whole (it cannot be read, it does not exist).
    pub fn in_file(file: &Arc<str>, message: impl Into<String>) -> Self {
        InputError {
            pos: Some(SourcePos::new(file, 1, 1)),
            message: message.into(),
        }
    }

    /// An error with no position (for example about a missing tree ID given on
    /// the command line).
    pub fn general(message: impl Into<String>) -> Self {
        InputError {
            pos: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.pos {
            Some(pos) => write!(f, "{pos}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for InputError {}

/// Several input errors, reported together (a manifest is checked as a whole so
/// that one run shows every mistake).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct InputErrors(pub Vec<InputError>);

impl InputErrors {
    /// Whether no error was collected.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Collect one more error.
    pub fn push(&mut self, e: InputError) {
        self.0.push(e);
    }

    /// `Ok(value)` when no error was collected.
    pub fn into_result<T>(self, value: T) -> Result<T, InputErrors> {
        if self.0.is_empty() {
            Ok(value)
        } else {
            Err(self)
        }
    }
}

impl From<InputError> for InputErrors {
    fn from(e: InputError) -> Self {
        InputErrors(vec![e])
    }
}

impl fmt::Display for InputErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputErrors {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index agrees with the direct scan on every offset, multi-byte
    /// characters included.
    #[test]
    fn line_index_matches_the_scan() {
        let text = "ab\nc\u{e9}d\n\nx\u{1F600}y\nlast";
        let file: Arc<str> = Arc::from("f");
        let index = LineIndex::new(text);
        for (offset, _) in text.char_indices().chain([(text.len(), ' ')]) {
            assert_eq!(
                index.pos(&file, text, offset),
                SourcePos::at_offset(&file, text, offset),
                "offset {offset}"
            );
        }
    }
}
