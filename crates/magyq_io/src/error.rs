//! Typed errors of every reader and writer in this crate.

use std::path::PathBuf;

/// An input or output failure, naming the file and, where it applies, the line and column.
///
/// Line numbers are 1-based physical lines of the (decompressed) text file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened.
    #[error("{}: cannot open: {source}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// Underlying cause.
        source: std::io::Error,
    },
    /// The comment line or the header is missing or does not have the expected content.
    #[error("{}:{line}: bad header: {reason}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// Line of the offending comment or header line (the last line read if the file ended).
        line: u64,
        /// What is wrong.
        reason: String,
    },
    /// The layout of the file was not recognised.
    #[error("{}: unknown input layout, header line is {header:?}", path.display())]
    UnknownLayout {
        /// The file.
        path: PathBuf,
        /// The header line found (first non-comment line).
        header: String,
    },
    /// A field is not a valid value for its column.
    #[error("{}:{line}: column {column}: cannot parse {text:?}{}", path.display(),
        if reason.is_empty() { String::new() } else { format!(" ({reason})") })]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// Column name from the header.
        column: String,
        /// The offending text (shortened if very long).
        text: String,
        /// Why the text was rejected, empty when it is simply not a number.
        reason: String,
    },
    /// A row does not have as many fields as the header.
    #[error("{}:{line}: expected {expected} fields, got {got}", path.display())]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// Number of header columns.
        expected: usize,
        /// Number of fields in the row.
        got: usize,
    },
    /// Time stamps must strictly increase from row to row.
    #[error("{}:{line}: time does not increase: t = {t} s after {t_prev} s", path.display())]
    NonMonotonicTime {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// Time of the previous row, s.
        t_prev: f64,
        /// Time of this row, s.
        t: f64,
    },
    /// The gzip stream is corrupt or truncated.
    #[error("{}:{line}: gzip stream is corrupt or truncated: {source}", path.display())]
    Gzip {
        /// The file.
        path: PathBuf,
        /// The line being read when the stream failed.
        line: u64,
        /// Underlying cause.
        source: std::io::Error,
    },
    /// Reading failed (I/O error or text that is not UTF-8).
    #[error("{}:{line}: read failed: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The line being read.
        line: u64,
        /// Underlying cause.
        source: std::io::Error,
    },
    /// Creating, writing or persisting an output failed.
    #[error("{}: write failed: {source}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// Underlying cause.
        source: std::io::Error,
    },
    /// An output path that cannot be written (found before the run: no such folder, a folder
    /// in its place, the same file as another output).
    #[error("{}: {reason}", path.display())]
    OutputPath {
        /// The output as given.
        path: PathBuf,
        /// What is wrong (names the folder where it helps).
        reason: String,
    },
    /// An output is one of the inputs (the same file, also through a link): refused before
    /// anything is read or written.
    #[error(
        "output {} is the input {} (the same file): refusing to overwrite an input, choose another output",
        output.display(),
        input.display()
    )]
    OutputIsInput {
        /// The output as given.
        output: PathBuf,
        /// The input as given.
        input: PathBuf,
    },
    /// Renaming a finished output onto its target failed (after every output was written).
    #[error("{}: cannot put the finished output in place: {source}{}", path.display(), published_note(published))]
    Publish {
        /// The target.
        path: PathBuf,
        /// Underlying cause.
        source: std::io::Error,
        /// Outputs of the same run already in place when it failed.
        published: Vec<PathBuf>,
    },
    /// The caller handed the writer something the output contract cannot hold.
    #[error("{}: invalid output: {reason}", path.display())]
    InvalidOutput {
        /// The output file.
        path: PathBuf,
        /// What is wrong (names the column or row).
        reason: String,
    },
    /// An MCAP file is malformed or truncated.
    #[error("{}: {reason} (at byte {offset}, after {messages} messages)", path.display())]
    McapFormat {
        /// The file.
        path: PathBuf,
        /// Bytes read from the file when the problem was found.
        offset: u64,
        /// Message records read before it.
        messages: u64,
        /// What is wrong.
        reason: String,
    },
    /// The `[input] topics` mapping does not fit the channels of an MCAP file.
    #[error("{}: {reason}", path.display())]
    McapTopic {
        /// The file.
        path: PathBuf,
        /// Which topic and why (lists the file's channels where it helps).
        reason: String,
    },
    /// A message on a mapped topic could not be decoded.
    #[error("{}: message {index} on {topic} (log time {log_time_ns} ns): {reason}", path.display())]
    McapMessage {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// 0-based index of the message record in the file.
        index: u64,
        /// Its log time, ns.
        log_time_ns: u64,
        /// What is wrong.
        reason: String,
    },
    /// A message arrived later than the re-order window allows.
    #[error(
        "{}: message {index} on {topic}: time {t_ns} ns is not after {delivered_ns} ns, which was \
         already delivered (more than input.reorder_window_s = {window_s} s out of order)",
        path.display()
    )]
    McapTimeOrder {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// 0-based index of the message record in the file.
        index: u64,
        /// The message's time, ns.
        t_ns: i64,
        /// Time of the last delivered sample, ns.
        delivered_ns: i64,
        /// The configured window, s.
        window_s: f64,
    },
    /// A ROS 2 bag folder that cannot be read as one (no MCAP files, sqlite3 storage, a file
    /// its metadata lists that is missing, files that overlap in time).
    #[error("{}: {reason}", path.display())]
    Bag {
        /// The folder or file.
        path: PathBuf,
        /// What is wrong and what to do.
        reason: String,
    },
    /// The `[input] sync` policy does not fit the recording's stamps.
    #[error("{}: {reason}", path.display())]
    Sync {
        /// The file or bag folder.
        path: PathBuf,
        /// What the stamps show and which policy fits.
        reason: String,
    },
    /// The `[input]` table is invalid.
    #[error("{0}")]
    InputSpec(magyq_spec::SpecError),
    /// The file needs a format this build of magyq_io leaves out.
    #[error("{}: {what} needs magyq_io's `{feature}` feature, which this build leaves out", path.display())]
    FeatureOff {
        /// The input or output.
        path: PathBuf,
        /// What it is.
        what: &'static str,
        /// The Cargo feature that reads or writes it.
        feature: &'static str,
    },
}

/// "; already in place: a, b" for [`IoError::Publish`].
fn published_note(published: &[PathBuf]) -> String {
    if published.is_empty() {
        return String::new();
    }
    let names: Vec<String> = published.iter().map(|p| p.display().to_string()).collect();
    format!(" (already in place: {})", names.join(", "))
}
