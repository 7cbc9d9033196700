//! [`inventory`]: what an MCAP file holds — channels, schemas, message counts, metadata — read
//! in one streaming pass (used to check outputs; works on any MCAP file).

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use mcap::records::Record as McapRecord;

use super::feed::{ByteFeed, DriveError, Step, describe};
use crate::error::IoError;
use crate::input_spec::McapCrc;

/// One channel of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSummary {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Schema name (empty without schema).
    pub schema_name: String,
    /// Schema encoding (`jsonschema`, `ros2msg`, …).
    pub schema_encoding: String,
    /// Message encoding (`json`, `cdr`, …).
    pub message_encoding: String,
    /// Messages on the channel.
    pub messages: u64,
    /// Body of its first message.
    pub first_message: Option<Vec<u8>>,
}

/// Contents of an MCAP file.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct McapInventory {
    /// Channels in order of appearance.
    pub channels: Vec<ChannelSummary>,
    /// Metadata records `(name, key → value)` in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// All message records.
    pub messages: u64,
}

impl McapInventory {
    /// The channel on `topic`.
    pub fn channel(&self, topic: &str) -> Option<&ChannelSummary> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    /// The metadata record called `name`.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }
}

/// Reads `path` front to back and lists what it holds; errors name the file and byte offset.
pub fn inventory(path: impl AsRef<Path>) -> Result<McapInventory, IoError> {
    inventory_with(path.as_ref(), McapCrc::Check)
}

/// [`inventory`] with CRC checks on or off.
pub(crate) fn inventory_with(path: &Path, crc: McapCrc) -> Result<McapInventory, IoError> {
    let file =
        File::open(path).map_err(|source| IoError::Open { path: path.to_path_buf(), source })?;
    let mut feed = ByteFeed::new(Box::new(file), crc);
    let mut inv = McapInventory::default();
    let mut schemas: Vec<(u16, String, String)> = Vec::new();
    let format = |offset: u64, messages: u64, reason: String| IoError::McapFormat {
        path: path.to_path_buf(),
        offset,
        messages,
        reason,
    };
    let result = feed.drive(|opcode, data, offset| {
        let record = mcap::parse_record(opcode, data)
            .map_err(|e| format(offset, inv.messages, format!("corrupt MCAP: {e}")))?;
        match record {
            McapRecord::Schema { header, .. } if !schemas.iter().any(|s| s.0 == header.id) => {
                schemas.push((header.id, header.name, header.encoding));
            }
            McapRecord::Channel(c) if !inv.channels.iter().any(|x| x.id == c.id) => {
                let (name, enc) = schemas
                    .iter()
                    .find(|s| s.0 == c.schema_id)
                    .map(|s| (s.1.clone(), s.2.clone()))
                    .unwrap_or_default();
                inv.channels.push(ChannelSummary {
                    id: c.id,
                    topic: c.topic,
                    schema_name: name,
                    schema_encoding: enc,
                    message_encoding: c.message_encoding,
                    messages: 0,
                    first_message: None,
                });
            }
            McapRecord::Message { header, data } => {
                inv.messages += 1;
                let Some(ch) = inv.channels.iter_mut().find(|c| c.id == header.channel_id) else {
                    let reason =
                        format!("message on channel {} without channel record", header.channel_id);
                    return Err(format(offset, inv.messages, reason));
                };
                ch.messages += 1;
                if ch.first_message.is_none() {
                    ch.first_message = Some(data.into_owned());
                }
            }
            McapRecord::Metadata(m) => inv.metadata.push((m.name, m.metadata)),
            _ => {}
        }
        Ok(Step::Continue)
    });
    match result {
        Ok(_) => Ok(inv),
        Err(DriveError::Handler(e)) => Err(e),
        Err(DriveError::Feed(e, offset)) => Err(format(offset, inv.messages, describe(&e))),
    }
}
