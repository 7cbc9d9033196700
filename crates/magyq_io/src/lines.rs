//! Streaming line source over a plain or gzip text file (gzip chosen by the `.gz` extension).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;

use crate::error::IoError;
use crate::spreadsheet::{separator_line, strip_bom};

/// One line of text with where it came from.
pub(crate) struct Line<'a> {
    /// The file.
    pub(crate) path: &'a Path,
    /// 1-based line number.
    pub(crate) number: u64,
    /// The text without its terminator.
    pub(crate) text: &'a str,
    /// The separator a `sep=X` first line declared.
    pub(crate) separator: Option<char>,
}

/// Reads a text file line by line into one reused buffer, counting physical lines.
pub(crate) struct LineSource {
    path: PathBuf,
    reader: Box<dyn BufRead + Send>,
    gzip: bool,
    buf: String,
    line: u64,
    separator: Option<char>,
}

impl LineSource {
    /// Opens `path`; a name ending in `.gz` (any case) is decompressed while streaming.
    pub(crate) fn open(path: &Path) -> Result<Self, IoError> {
        let file = File::open(path)
            .map_err(|source| IoError::Open { path: path.to_path_buf(), source })?;
        let gzip = is_gzip_name(path);
        let reader: Box<dyn BufRead + Send> = if gzip {
            Box::new(BufReader::new(MultiGzDecoder::new(BufReader::new(file))))
        } else {
            Box::new(BufReader::new(file))
        };
        Ok(Self {
            path: path.to_path_buf(),
            reader,
            gzip,
            buf: String::new(),
            line: 0,
            separator: None,
        })
    }

    /// Reads from any buffered source; `path` names it in errors, `gzip` says whether read
    /// errors are reported as a corrupt gzip stream.
    pub(crate) fn from_reader(path: PathBuf, reader: Box<dyn BufRead + Send>, gzip: bool) -> Self {
        Self { path, reader, gzip, buf: String::new(), line: 0, separator: None }
    }

    /// The file being read.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Number of the line returned last (1-based; 0 before the first read).
    pub(crate) fn line(&self) -> u64 {
        self.line
    }

    /// Next line without its `\n` / `\r\n` terminator, `None` at end of file.
    pub(crate) fn next_line(&mut self) -> Result<Option<&str>, IoError> {
        Ok(self.next_located()?.map(|l| l.text))
    }

    /// Like [`Self::next_line`], with the file and line number alongside the text.
    ///
    /// A UTF-8 byte order mark before the first line is dropped, and a first line `sep=X`
    /// (a spreadsheet's separator declaration) is taken as [`Self::declared_separator`] and
    /// not returned; line numbers still count it.
    pub(crate) fn next_located(&mut self) -> Result<Option<Line<'_>>, IoError> {
        if !self.read_raw()? {
            return Ok(None);
        }
        if self.line == 1 {
            if self.buf.starts_with('\u{feff}') {
                self.buf = strip_bom(&self.buf).to_owned();
            }
            if let Some(sep) = separator_line(&self.buf) {
                self.separator = Some(sep);
                if !self.read_raw()? {
                    return Ok(None);
                }
            }
        }
        let text = self.buf.strip_suffix('\n').unwrap_or(&self.buf);
        let text = text.strip_suffix('\r').unwrap_or(text);
        let separator = self.separator;
        Ok(Some(Line { path: &self.path, number: self.line, text, separator }))
    }

    /// The separator a `sep=X` first line declared (known once the first line is read).
    pub(crate) fn declared_separator(&self) -> Option<char> {
        self.separator
    }

    /// Reads the next physical line into the buffer; false at end of file.
    fn read_raw(&mut self) -> Result<bool, IoError> {
        self.buf.clear();
        self.line += 1;
        match self.reader.read_line(&mut self.buf) {
            Ok(0) => {
                self.line -= 1;
                Ok(false)
            }
            Ok(_) => Ok(true),
            Err(source) => {
                let path = self.path.clone();
                let line = self.line;
                Err(if self.gzip && !is_utf8_error(&source) {
                    IoError::Gzip { path, line, source }
                } else {
                    IoError::Read { path, line, source }
                })
            }
        }
    }
}

/// True for a file name ending in `.gz`, case-insensitively.
pub(crate) fn is_gzip_name(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// `read_line` reports text that is not UTF-8 as `InvalidData` mentioning UTF-8.
fn is_utf8_error(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::InvalidData && e.to_string().contains("UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn strips_terminators_and_counts_lines() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("a.csv");
        std::fs::File::create(&path)?.write_all(b"one\r\ntwo\nthree")?;
        let mut src = LineSource::open(&path)?;
        assert_eq!(src.next_line()?, Some("one"));
        assert_eq!(src.next_line()?, Some("two"));
        assert_eq!(src.next_line()?, Some("three"));
        assert_eq!(src.line(), 3);
        assert_eq!(src.next_line()?, None);
        assert_eq!(src.line(), 3);
        Ok(())
    }

    #[test]
    fn a_bom_and_a_separator_line_are_not_data() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("a.csv");
        std::fs::File::create(&path)?.write_all("\u{feff}sep=;\r\nt;gx\n1;2\n".as_bytes())?;
        let mut src = LineSource::open(&path)?;
        let first = src.next_located()?.map(|l| (l.number, l.text.to_owned()));
        assert_eq!(first, Some((2, "t;gx".to_owned())));
        assert_eq!(src.declared_separator(), Some(';'));
        std::fs::File::create(&path)?.write_all("\u{feff}t,gx\n".as_bytes())?;
        let mut src = LineSource::open(&path)?;
        assert_eq!(src.next_line()?, Some("t,gx"));
        assert_eq!(src.declared_separator(), None);
        Ok(())
    }

    #[test]
    fn gz_extension_is_case_insensitive() {
        assert!(is_gzip_name(Path::new("x.csv.GZ")));
        assert!(!is_gzip_name(Path::new("x.csv")));
    }
}
