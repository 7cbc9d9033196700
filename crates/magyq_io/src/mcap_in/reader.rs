//! [`McapReader`]: streams IMU and magnetometer messages of an MCAP file as samples.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::{Record as McapRecord, op};

use super::channels::{ChannelInfo, ChannelTable, Encoding, Role, Route};
use super::decode::decode;
use super::feed::{ByteFeed, DriveError, FeedError, Step, describe};
use super::inventory::inventory_with;
use super::merge::Merger;
use super::summary::read_declared;
use crate::error::IoError;
use crate::input_spec::{InputSpec, StampSource};
use crate::record::Record;
use crate::stats::ReaderStats;

/// Streaming reader of ROS 2 `sensor_msgs/msg/Imu` and `sensor_msgs/msg/MagneticField`
/// messages (CDR or JSON) from an MCAP file, one [`Record`] per distinct time stamp.
///
/// The file is read front to back through `mcap`'s sans-io reader in bounded pieces (memory: one
/// chunk plus the re-order window), never loaded whole. Units follow ROS (rad/s, m/s², tesla →
/// µT). Readings of different topics are merged by time ([`crate::SyncPolicy::Exact`]): readings
/// with the same stamp share a sample, the other sensors are `None`. Time stamps are the header
/// stamps or the log times ([`StampSource`]); messages up to `reorder_window_s` out of order are
/// re-ordered, later ones are an error. Chunk, data and summary CRCs are checked unless
/// `[input] mcap_crc = "skip"` (a chunk's before any of its messages is used; errors name the
/// chunk's index and offset). Messages on other topics are skipped and counted. A
/// truncated or corrupt file, an undecodable message, a topic that is missing or has the wrong
/// schema: errors naming the file and the position (byte offset, message index, topic).
pub struct McapReader {
    path: PathBuf,
    feed: ByteFeed,
    state: State,
    input_done: bool,
    done: bool,
}

/// Everything but the byte source, so records borrowed from the reader can update it.
struct State {
    path: PathBuf,
    table: ChannelTable,
    merger: Merger,
    stamp: StampSource,
    window_s: f64,
    stats: ReaderStats,
    offset: u64,
    message_records: u64,
}

impl McapReader {
    /// Opens an MCAP file and checks the topic mapping right away, before any message is
    /// read: from the summary section and its statistics, or else from a first streaming pass
    /// over the file (a file too broken for that pass fails where the data breaks).
    pub fn open(path: impl AsRef<Path>, spec: &InputSpec) -> Result<Self, IoError> {
        let path = path.as_ref();
        let file = File::open(path)
            .map_err(|source| IoError::Open { path: path.to_path_buf(), source })?;
        let mut r = Self::from_reader(path, file, spec)?;
        let topic_err = |reason| IoError::McapTopic { path: path.to_path_buf(), reason };
        let table = &mut r.state.table;
        match read_declared(path) {
            Some(declared) if declared.message_counts.is_some() => {
                for (id, name, enc) in &declared.schemas {
                    table.add_schema(*id, name, enc);
                }
                for ch in &declared.channels {
                    table.add_channel(ch).map_err(topic_err)?;
                }
                if let Some(counts) = &declared.message_counts {
                    table.set_message_counts(counts);
                }
            }
            _ => {
                let Ok(inv) = inventory_with(path, spec.mcap_crc) else { return Ok(r) };
                for c in &inv.channels {
                    let info = ChannelInfo {
                        id: c.id,
                        topic: c.topic.clone(),
                        schema_id: 0,
                        message_encoding: c.message_encoding.clone(),
                    };
                    table.add_resolved(&info, &c.schema_name).map_err(topic_err)?;
                }
                let counts = inv.channels.iter().map(|c| (c.id, c.messages)).collect();
                table.set_message_counts(&counts);
            }
        }
        table.check_complete().map_err(topic_err)?;
        Ok(r)
    }

    /// The sensors the mapped topics deliver, known at [`Self::open`] (`None` for a stream or
    /// a file whose channels could not be listed before reading).
    pub fn sensors(&self) -> Option<magyq_sensors::SensorSet> {
        self.state.table.sensors()
    }

    /// Reads from any byte source (a pipe, a generated stream); `name` names it in errors.
    pub fn from_reader(
        name: impl Into<PathBuf>,
        source: impl Read + Send + 'static,
        spec: &InputSpec,
    ) -> Result<Self, IoError> {
        let path = name.into();
        spec.validate().map_err(IoError::InputSpec)?;
        Ok(Self {
            path: path.clone(),
            feed: ByteFeed::new(Box::new(source), spec.mcap_crc),
            state: State {
                path,
                table: ChannelTable::new(&spec.topics),
                merger: Merger::new(spec.reorder_window_ns()),
                stamp: spec.stamp,
                window_s: spec.reorder_window_s,
                stats: ReaderStats::default(),
                offset: 0,
                message_records: 0,
            },
            input_done: false,
            done: false,
        })
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Counts of samples and messages so far.
    pub fn stats(&self) -> ReaderStats {
        let mut s = self.state.stats;
        s.duplicate_readings = self.state.merger.duplicates;
        s
    }

    /// The topics feeding the IMU and the magnetometer (known once their channels were read).
    pub fn topics(&self) -> [Option<&str>; 2] {
        self.state.table.bound_topics()
    }

    /// Pulls records until one message was handled or the input ended.
    fn pump(&mut self) -> Result<(), IoError> {
        let state = &mut self.state;
        let paused = self.feed.drive(|opcode, data, offset| {
            state.offset = offset;
            state.handle(opcode, data)?;
            Ok(if opcode == op::MESSAGE { Step::Pause } else { Step::Continue })
        });
        let paused = paused.map_err(|e| match e {
            DriveError::Handler(e) => e,
            DriveError::Feed(e, offset) => IoError::McapFormat {
                path: self.path.clone(),
                offset,
                messages: self.state.message_records,
                reason: describe(&e),
            },
        })?;
        if !paused {
            self.input_done = true;
            let path = self.state.path.clone();
            return self
                .state
                .table
                .check_end()
                .map_err(|reason| IoError::McapTopic { path, reason });
        }
        Ok(())
    }
}

/// Where a message record is.
#[derive(Debug, Clone, Copy)]
struct MessageAt {
    channel: u16,
    index: u64,
    log_time: u64,
}

impl State {
    fn format_error(&self, e: mcap::McapError) -> IoError {
        let reason = describe(&FeedError::Mcap(e));
        IoError::McapFormat {
            path: self.path.clone(),
            offset: self.offset,
            messages: self.message_records,
            reason,
        }
    }

    /// Handles one record of the data section.
    fn handle(&mut self, opcode: u8, data: &[u8]) -> Result<(), IoError> {
        let record = mcap::parse_record(opcode, data).map_err(|e| self.format_error(e))?;
        match record {
            McapRecord::Schema { header, .. } => {
                self.table.add_schema(header.id, &header.name, &header.encoding);
            }
            McapRecord::Channel(c) => {
                let info = ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    schema_id: c.schema_id,
                    message_encoding: c.message_encoding,
                };
                self.table
                    .add_channel(&info)
                    .map_err(|reason| IoError::McapTopic { path: self.path.clone(), reason })?;
            }
            McapRecord::Message { header, data } => {
                let index = self.message_records;
                self.message_records += 1;
                let route =
                    self.table.route(header.channel_id).map_err(|reason| IoError::McapFormat {
                        path: self.path.clone(),
                        offset: self.offset,
                        messages: index,
                        reason,
                    })?;
                let Some(&Route { role, encoding, .. }) = route else {
                    self.stats.skipped_messages += 1;
                    return Ok(());
                };
                let at = MessageAt { channel: header.channel_id, index, log_time: header.log_time };
                self.message(role, encoding, at, &data)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The topic of a channel, for messages.
    fn topic(&self, channel: u16) -> String {
        self.table.route(channel).ok().flatten().map(|r| r.topic.clone()).unwrap_or_default()
    }

    /// Decodes a message of a mapped channel and hands its reading to the merger.
    fn message(
        &mut self,
        role: Role,
        encoding: Encoding,
        at: MessageAt,
        data: &[u8],
    ) -> Result<(), IoError> {
        let MessageAt { channel, index, log_time } = at;
        let msg_err = |s: &Self, reason: String| IoError::McapMessage {
            path: s.path.clone(),
            topic: s.topic(channel),
            index,
            log_time_ns: log_time,
            reason,
        };
        let reading = decode(role, encoding, data).map_err(|r| msg_err(self, r))?;
        self.stats.messages += 1;
        self.table.count_delivered(role);
        self.stats.flagged_unavailable += reading.flagged;
        if reading.is_empty() {
            return Ok(());
        }
        let t_ns = match self.stamp {
            StampSource::Header if reading.stamp_ns == 0 => {
                let reason = "header stamp is 0 (not set by the publisher?): use [input] stamp = \"log_time\"";
                return Err(msg_err(self, reason.to_owned()));
            }
            StampSource::Header => reading.stamp_ns,
            StampSource::LogTime => i64::try_from(log_time)
                .map_err(|_| msg_err(self, format!("log time {log_time} ns is out of range")))?,
        };
        self.merger.push(t_ns, &reading).map_err(|late| IoError::McapTimeOrder {
            path: self.path.clone(),
            topic: self.topic(channel),
            index,
            t_ns,
            delivered_ns: late.delivered_ns,
            window_s: self.window_s,
        })
    }

    fn emit(&mut self, sample: magyq_sensors::ImuSample) -> Record {
        let record = Record { index: self.stats.rows, sample, truth: None };
        self.stats.count(&record);
        record
    }
}

impl Iterator for McapReader {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        loop {
            if let Some(s) = self.state.merger.pop_ready() {
                return Some(Ok(self.state.emit(s)));
            }
            if self.input_done {
                let s = self.state.merger.pop_any();
                self.done = s.is_none();
                return s.map(|s| Ok(self.state.emit(s)));
            }
            if let Err(e) = self.pump() {
                self.done = true;
                return Some(Err(e));
            }
        }
    }
}
