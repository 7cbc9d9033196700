//! Bytes through the MCAP reader (`open_input_with` on a `.mcap` file, and
//! `McapReader::from_reader` on the bytes in memory), with ROS 2 CDR and JSON decoding.
//!
//! The first byte chooses the options: bit 0 stamps from log times, bit 1 `sync = "imu"`,
//! bit 2 explicit topics. Bit 7 clear: the rest is the file. Bit 7 set: the rest is message
//! payloads, wrapped here into a valid MCAP (so mutations reach the message decoders past
//! the container): bit 3 JSON instead of CDR, bits 4-5 compression/chunking; then records
//! `[selector u8][len u16 LE][payload]`, selector's low 2 bits the channel (IMU, magnetometer,
//! another topic), its high bits the log-time step.
#![no_main]

use std::collections::BTreeMap;
use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use magyq_io::{InputSpec, McapReader, StampSource, SyncPolicy, open_input_with};

fn wrap(flags: u8, mut rest: &[u8]) -> Option<Vec<u8>> {
    let json = flags & 0x08 != 0;
    let (encoding, schema_encoding) = if json { ("json", "jsonschema") } else { ("cdr", "ros2msg") };
    let compression = match (flags >> 4) & 3 {
        0 => None,
        1 => Some(mcap::Compression::Zstd),
        _ => Some(mcap::Compression::Lz4),
    };
    let options = mcap::WriteOptions::new()
        .compression(compression)
        .use_chunks((flags >> 4) & 3 != 3);
    let mut w = options.create(Cursor::new(Vec::new())).ok()?;
    let meta = BTreeMap::new();
    let mut channels = [0u16; 3];
    for (k, (topic, schema)) in [
        ("/imu/data", "sensor_msgs/msg/Imu"),
        ("/imu/mag", "sensor_msgs/msg/MagneticField"),
        ("/chatter", "std_msgs/msg/String"),
    ]
    .into_iter()
    .enumerate()
    {
        let s = w.add_schema(schema, schema_encoding, b"").ok()?;
        channels[k] = w.add_channel(s, topic, encoding, &meta).ok()?;
    }
    let mut t = 1_000_000_000u64;
    let mut sequence = 0;
    while let [sel, lo, hi, tail @ ..] = rest {
        let n = usize::from(u16::from_le_bytes([*lo, *hi])).min(tail.len());
        let (payload, after) = tail.split_at(n);
        t += u64::from(sel >> 2) * 1_000_000;
        let header = mcap::records::MessageHeader {
            channel_id: channels[usize::from(sel & 3) % 3],
            sequence,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header, payload).ok()?;
        sequence += 1;
        rest = after;
    }
    w.finish().ok()?;
    Some(w.into_inner().into_inner())
}

fuzz_target!(|data: &[u8]| {
    let Some((&flags, rest)) = data.split_first() else { return };
    let mut spec = InputSpec::default();
    if flags & 1 != 0 {
        spec.stamp = StampSource::LogTime;
    }
    if flags & 2 != 0 {
        spec.sync = SyncPolicy::Imu;
    }
    if flags & 4 != 0 {
        spec.topics.imu = Some("/imu/data".into());
        spec.topics.mag = Some("/imu/mag".into());
    }
    let file = if flags & 0x80 != 0 {
        match wrap(flags, rest) {
            Some(f) => f,
            None => return,
        }
    } else {
        rest.to_vec()
    };
    let path = magyq_fuzz::scratch_file("rec.mcap", &file);
    if let Ok(source) = open_input_with(&path, &spec) {
        magyq_fuzz::drain(source, 100_000);
    }
    if let Ok(reader) = McapReader::from_reader("stream.mcap", Cursor::new(file), &spec) {
        magyq_fuzz::drain(Box::new(reader), 100_000);
    }
});
