//! The channel list of an MCAP file from its summary section (footer → summary, by seeking),
//! so a bad topic mapping fails before any message is read.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek};
use std::path::Path;

use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use super::channels::ChannelInfo;

/// Schemas `(id, name, encoding)` and channels declared in the summary.
#[derive(Debug, Clone, Default)]
pub(crate) struct DeclaredChannels {
    pub(crate) schemas: Vec<(u16, String, String)>,
    pub(crate) channels: Vec<ChannelInfo>,
    /// Messages per channel id, from the statistics record (`None` without one).
    pub(crate) message_counts: Option<BTreeMap<u16, u64>>,
}

/// Reads the summary; `None` when the file has none or it cannot be read (a truncated file:
/// the data section is then read without it and the error comes where the data ends).
pub(crate) fn read_declared(path: &Path) -> Option<DeclaredChannels> {
    let mut file = File::open(path).ok()?;
    let size = file.metadata().ok()?.len();
    let opts =
        SummaryReaderOptions::default().with_file_size(size).with_record_length_limit(1 << 28);
    let mut reader = SummaryReader::new_with_options(opts);
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(n) => {
                let k = file.read(reader.insert(n)).ok()?;
                reader.notify_read(k);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).ok()?;
                reader.notify_seeked(pos);
            }
        }
    }
    let summary = reader.finish()?;
    let mut out = DeclaredChannels {
        message_counts: summary.stats.as_ref().map(|s| s.channel_message_counts.clone()),
        ..DeclaredChannels::default()
    };
    let mut schemas: Vec<_> = summary.schemas.values().collect();
    schemas.sort_by_key(|s| s.id);
    out.schemas = schemas.iter().map(|s| (s.id, s.name.clone(), s.encoding.clone())).collect();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    out.channels = channels
        .iter()
        .map(|c| ChannelInfo {
            id: c.id,
            topic: c.topic.clone(),
            schema_id: c.schema.as_ref().map_or(0, |s| s.id),
            message_encoding: c.message_encoding.clone(),
        })
        .collect();
    Some(out)
}
