//! [`ByteFeed`]: drives `mcap`'s sans-io [`LinearReader`] from any byte source, in bounded reads.

use std::io::{ErrorKind, Read};

use mcap::records::op;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::input_spec::McapCrc;

/// Smallest and largest read handed to the sans-io reader, bytes.
const READ_MIN: usize = 64 * 1024;
const READ_MAX: usize = 8 << 20;
/// Largest record accepted (a corrupt length fails instead of allocating), bytes.
const RECORD_LIMIT: usize = 1 << 29;

/// What the record handler wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Step {
    /// Hand over the next record.
    Continue,
    /// Return to the caller (records stay where they are in the file).
    Pause,
}

/// Why the byte stream stopped.
#[derive(Debug)]
pub(crate) enum FeedError {
    /// The MCAP structure is broken (or the file ends inside a record).
    Mcap(mcap::McapError),
    /// A chunk is broken: its CRC does not match, or its records do not parse.
    Chunk {
        /// 0-based index of the chunk among the file's chunks.
        index: u64,
        /// What is wrong.
        error: mcap::McapError,
    },
    /// Reading the source failed.
    Io(std::io::Error),
}

/// Why [`ByteFeed::drive`] stopped early.
#[derive(Debug)]
pub(crate) enum DriveError<E> {
    /// The byte stream failed at this offset (a chunk's start for [`FeedError::Chunk`]).
    Feed(FeedError, u64),
    /// The record handler failed.
    Handler(E),
}

/// Bytes of a record's opcode and length fields.
const RECORD_PREFIX: u64 = 9;

/// The records of one chunk, read by a reader of their own (so errors can name the chunk).
struct ChunkFeed {
    reader: LinearReader,
    /// 0-based index among the file's chunks.
    index: u64,
    /// File offset of the chunk record, bytes.
    offset: u64,
}

/// A linear MCAP reader over a byte source; memory is one record (a chunk: twice, plus its
/// decompressed records) plus one read.
///
/// With [`McapCrc::Check`] each chunk's `uncompressed_crc` is checked before any of its records
/// is handed over, and the data and summary section CRCs at their end; a stored CRC of 0 means
/// "not computed" (MCAP spec) and is accepted.
pub(crate) struct ByteFeed {
    reader: LinearReader,
    chunk: Option<ChunkFeed>,
    source: Box<dyn Read + Send>,
    crc: McapCrc,
    /// Bytes read from the source so far.
    pub(crate) offset: u64,
    /// File offset of the next top-level record, bytes.
    record_at: u64,
    /// Chunks met so far.
    chunks: u64,
}

impl ByteFeed {
    /// A feed over `source`, which must start with the MCAP magic.
    pub(crate) fn new(source: Box<dyn Read + Send>, crc: McapCrc) -> Self {
        let check = crc == McapCrc::Check;
        let options = LinearReaderOptions::default()
            .with_record_length_limit(RECORD_LIMIT)
            .with_emit_chunks(true)
            .with_validate_data_section_crc(check)
            .with_validate_summary_section_crc(check);
        Self {
            reader: LinearReader::new_with_options(options),
            chunk: None,
            source,
            crc,
            offset: 0,
            record_at: super::MCAP_MAGIC.len() as u64,
            chunks: 0,
        }
    }

    /// Hands every record `(opcode, body, offset)` to `handle` until it pauses (`Ok(true)`) or
    /// the file ends cleanly (`Ok(false)`). Records of a chunk come one by one, the chunk
    /// itself is not handed over.
    pub(crate) fn drive<E>(
        &mut self,
        mut handle: impl FnMut(u8, &[u8], u64) -> Result<Step, E>,
    ) -> Result<bool, DriveError<E>> {
        loop {
            if let Some(chunk) = self.chunk.as_mut() {
                let chunk_err = |error| {
                    DriveError::Feed(FeedError::Chunk { index: chunk.index, error }, chunk.offset)
                };
                match chunk.reader.next_event() {
                    None => self.chunk = None,
                    Some(Err(e)) => return Err(chunk_err(e)),
                    // the whole chunk is inserted: more is the end (an error inside a record)
                    Some(Ok(LinearReadEvent::ReadRequest(_))) => chunk.reader.notify_read(0),
                    Some(Ok(LinearReadEvent::Record { opcode, data })) => {
                        if handle(opcode, data, self.offset).map_err(DriveError::Handler)?
                            == Step::Pause
                        {
                            return Ok(true);
                        }
                    }
                }
                continue;
            }
            let event = match self.reader.next_event() {
                None => return Ok(false),
                Some(Err(e)) => return Err(DriveError::Feed(FeedError::Mcap(e), self.offset)),
                Some(Ok(event)) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = self.reader.insert(need.clamp(READ_MIN, READ_MAX));
                    let n = read_some(self.source.as_mut(), buf)
                        .map_err(|e| DriveError::Feed(FeedError::Io(e), self.offset))?;
                    self.reader.notify_read(n);
                    self.offset += n as u64;
                }
                LinearReadEvent::Record { opcode, data } => {
                    let at = self.record_at;
                    self.record_at += RECORD_PREFIX + data.len() as u64;
                    if opcode == op::CHUNK {
                        self.chunk = Some(chunk_feed(opcode, data, self.chunks, at, self.crc));
                        self.chunks += 1;
                        continue;
                    }
                    if handle(opcode, data, self.offset).map_err(DriveError::Handler)?
                        == Step::Pause
                    {
                        return Ok(true);
                    }
                }
            }
        }
    }
}

/// A reader over one chunk record (`data` is its body).
fn chunk_feed(opcode: u8, data: &[u8], index: u64, offset: u64, crc: McapCrc) -> ChunkFeed {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_record_length_limit(RECORD_LIMIT)
        .with_prevalidate_chunk_crcs(crc == McapCrc::Check);
    let mut reader = LinearReader::new_with_options(options);
    let n = data.len() + RECORD_PREFIX as usize;
    let buf = reader.insert(n);
    buf[0] = opcode;
    buf[1..9].copy_from_slice(&(data.len() as u64).to_le_bytes());
    buf[9..].copy_from_slice(data);
    reader.notify_read(n);
    ChunkFeed { reader, index, offset }
}

/// One `read`, retried when interrupted.
fn read_some(source: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match source.read(buf) {
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            other => return other,
        }
    }
}

/// How a user reads a file whose CRCs fail anyway.
const CRC_OPT_OUT: &str = "[input] mcap_crc = \"skip\" reads it without CRC checks";

/// A one-line reason for a feed error.
pub(crate) fn describe(e: &FeedError) -> String {
    match e {
        FeedError::Mcap(mcap::McapError::UnexpectedEof) => {
            "file ends inside a record: truncated MCAP (no footer)".to_owned()
        }
        FeedError::Mcap(mcap::McapError::BadMagic) => {
            "not an MCAP file (bad magic bytes)".to_owned()
        }
        FeedError::Mcap(mcap::McapError::BadDataCrc { saved, calculated }) => format!(
            "data section CRC mismatch: the data end record states {saved:08x}, the data \
             hashes to {calculated:08x} (corrupt file; {CRC_OPT_OUT})"
        ),
        FeedError::Mcap(mcap::McapError::BadSummaryCrc { saved, calculated }) => format!(
            "summary section CRC mismatch: the footer states {saved:08x}, the summary hashes \
             to {calculated:08x} (corrupt file; {CRC_OPT_OUT})"
        ),
        FeedError::Mcap(other) => format!("corrupt MCAP: {other}"),
        FeedError::Chunk { index, error: mcap::McapError::BadChunkCrc { saved, calculated } } => {
            format!(
                "chunk {index}: CRC mismatch: the chunk states uncompressed_crc {saved:08x}, its \
                 records hash to {calculated:08x} (corrupt file; {CRC_OPT_OUT})"
            )
        }
        FeedError::Chunk { index, error } => format!("chunk {index}: corrupt MCAP: {error}"),
        FeedError::Io(e) => format!("read failed: {e}"),
    }
}
