//! Small JSON-encoded MCAP files for CLI tests: channels by topic and schema name, messages
//! with a ROS 2 header stamp.
#![allow(clippy::expect_used)]

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// The IMU message of a sensor at rest (a small gyro rate, gravity tilted by 2°).
pub const REST_IMU: &str = "\"angular_velocity\":{\"x\":0.001,\"y\":0,\"z\":0},\
                            \"linear_acceleration\":{\"x\":0.3,\"y\":0,\"z\":9.8}";

/// The magnetometer message of sample `k` at rest (tesla; alternating ±1e-10 so that no two
/// readings repeat).
pub fn rest_mag(k: u32) -> String {
    let mx = 2e-5 + if k.is_multiple_of(2) { 1e-10 } else { -1e-10 };
    format!("\"magnetic_field\":{{\"x\":{mx},\"y\":1e-6,\"z\":4e-5}}")
}

/// An MCAP being written with JSON message encoding.
pub struct JsonMcap {
    writer: mcap::Writer<BufWriter<File>>,
}

impl JsonMcap {
    pub fn create(path: &Path) -> Self {
        Self::with_options(path, mcap::WriteOptions::new())
    }

    /// With the writer's options (compression, chunk CRCs).
    pub fn with_options(path: &Path, options: mcap::WriteOptions) -> Self {
        let file = File::create(path).expect("create");
        Self { writer: options.create(BufWriter::new(file)).expect("writer") }
    }

    /// A channel on `topic` with schema `schema` (JSON encoding); returns its id.
    pub fn channel(&mut self, topic: &str, schema: &str) -> u16 {
        let s = self.writer.add_schema(schema, "jsonschema", b"{}").expect("schema");
        self.writer.add_channel(s, topic, "json", &BTreeMap::new()).expect("channel")
    }

    /// One message logged at `t_ns`: `{"header":{"stamp":…},<fields>}`.
    pub fn message(&mut self, channel: u16, sequence: u32, t_ns: u64, fields: &str) {
        let stamp =
            format!("{{\"sec\":{},\"nanosec\":{}}}", t_ns / 1_000_000_000, t_ns % 1_000_000_000);
        let body = format!("{{\"header\":{{\"stamp\":{stamp}}},{fields}}}");
        let h = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.writer.write_to_known_channel(&h, body.as_bytes()).expect("message");
    }

    /// Sample `k` of a rest recording at `t_ns`: [`REST_IMU`] on `imu`, [`rest_mag`] on `mag`.
    pub fn rest_sample(&mut self, imu: u16, mag: u16, k: u32, t_ns: u64) {
        self.message(imu, k, t_ns, REST_IMU);
        self.message(mag, k, t_ns, &rest_mag(k));
    }

    pub fn finish(mut self) {
        self.writer.finish().expect("finish");
    }
}
