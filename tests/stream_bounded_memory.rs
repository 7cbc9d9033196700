//! Streaming with bounded memory: a 10-hour, 100 Hz ROS 2 recording (IMU at 100 Hz,
//! magnetometer at 25 Hz) is generated on the fly as MCAP bytes — an `io::Read`, never a file or
//! a buffer of the whole recording — read by `McapReader` and run through GyInt and MAGYQ. The
//! peak resident set (VmHWM) after 1 hour and after 10 hours must be the same to within a few MiB.
//!
//! `cargo test --release --test stream_bounded_memory -- --nocapture` prints the numbers.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

use std::io::Read;

use magyq::eval::FilterConfig;
use magyq::eval::run_filter;
use magyq::io::{InputSpec, McapReader};

/// Samples per second and hours of the generated recording.
const RATE_HZ: i64 = 100;
const HOURS: i64 = 10;
const DT_NS: i64 = 1_000_000_000 / RATE_HZ;
const START_NS: i64 = 1_700_000_000_000_000_000;

/// An MCAP byte stream generated record by record: magic, header, schemas, channels, then one
/// `Imu` message per sample and a `MagneticField` message every 4th, then data end, footer and
/// magic (no chunks, no summary). One reused buffer; nothing grows with the length.
struct GeneratedBag {
    samples: i64,
    next: i64,
    buf: Vec<u8>,
    pos: usize,
    stage: u8,
}

fn put_str(b: &mut Vec<u8>, s: &str) {
    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
}

/// Opcode, length and body of one record; `body` writes the body.
fn record(b: &mut Vec<u8>, op: u8, body: impl FnOnce(&mut Vec<u8>)) {
    b.push(op);
    let at = b.len();
    b.extend_from_slice(&0u64.to_le_bytes());
    body(b);
    let len = (b.len() - at - 8) as u64;
    b[at..at + 8].copy_from_slice(&len.to_le_bytes());
}

fn f64s(b: &mut Vec<u8>, v: &[f64]) {
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
}

/// CDR (little endian) of a `std_msgs/Header` with frame id "imu".
fn cdr_header(b: &mut Vec<u8>, t_ns: i64) {
    b.extend_from_slice(&[0, 1, 0, 0]);
    b.extend_from_slice(&((t_ns / 1_000_000_000) as i32).to_le_bytes());
    b.extend_from_slice(&((t_ns % 1_000_000_000) as u32).to_le_bytes());
    b.extend_from_slice(&4u32.to_le_bytes());
    b.extend_from_slice(b"imu\0");
}

impl GeneratedBag {
    fn new(samples: i64) -> Self {
        Self { samples, next: 0, buf: Vec::with_capacity(1024), pos: 0, stage: 0 }
    }

    fn message(&mut self, channel: u16, t_ns: i64, body: impl FnOnce(&mut Vec<u8>)) {
        let seq = self.next as u32;
        record(&mut self.buf, 0x05, |b| {
            b.extend_from_slice(&channel.to_le_bytes());
            b.extend_from_slice(&seq.to_le_bytes());
            b.extend_from_slice(&(t_ns as u64).to_le_bytes());
            b.extend_from_slice(&(t_ns as u64).to_le_bytes());
            body(b);
        });
    }

    /// Refills the buffer with the next records; false at the end.
    fn refill(&mut self) -> bool {
        self.buf.clear();
        self.pos = 0;
        match self.stage {
            0 => {
                self.buf.extend_from_slice(b"\x89MCAP0\r\n");
                record(&mut self.buf, 0x01, |b| {
                    put_str(b, "ros2");
                    put_str(b, "magyq stream test");
                });
                for (id, name) in
                    [(1u16, "sensor_msgs/msg/Imu"), (2, "sensor_msgs/msg/MagneticField")]
                {
                    record(&mut self.buf, 0x03, |b| {
                        b.extend_from_slice(&id.to_le_bytes());
                        put_str(b, name);
                        put_str(b, "ros2msg");
                        b.extend_from_slice(&0u32.to_le_bytes());
                    });
                }
                for (id, topic) in [(1u16, "/imu/data"), (2, "/imu/mag")] {
                    record(&mut self.buf, 0x04, |b| {
                        b.extend_from_slice(&id.to_le_bytes());
                        b.extend_from_slice(&id.to_le_bytes());
                        put_str(b, topic);
                        put_str(b, "cdr");
                        b.extend_from_slice(&0u32.to_le_bytes());
                    });
                }
                self.stage = 1;
            }
            1 if self.next < self.samples => {
                let k = self.next;
                let t_ns = START_NS + k * DT_NS;
                let t = k as f64 / RATE_HZ as f64;
                // 2 s at rest, then a slow, bounded rotation
                let w = if t < 2.0 { 0.0 } else { 0.3 * (0.05 * t).sin() };
                let gyro = [0.001 + 0.2 * w, -0.002 + 0.1 * w, 0.5 * w];
                let acc = [0.05 * (0.3 * t).sin(), 0.05 * (0.2 * t).cos(), 9.81];
                self.message(1, t_ns, |b| {
                    cdr_header(b, t_ns);
                    f64s(b, &[0.0, 0.0, 0.0, 1.0]);
                    let mut oc = [0.0; 9];
                    oc[0] = -1.0;
                    f64s(b, &oc);
                    f64s(b, &gyro);
                    f64s(b, &[0.0; 9]);
                    f64s(b, &acc);
                    f64s(b, &[0.0; 9]);
                });
                if k % 4 == 0 {
                    let m = [20e-6 * (0.01 * t).cos(), 20e-6 * (0.01 * t).sin(), 43e-6];
                    self.message(2, t_ns, |b| {
                        cdr_header(b, t_ns);
                        f64s(b, &m);
                        f64s(b, &[0.0; 9]);
                    });
                }
                self.next += 1;
            }
            1 => {
                record(&mut self.buf, 0x0F, |b| b.extend_from_slice(&0u32.to_le_bytes()));
                record(&mut self.buf, 0x02, |b| b.extend_from_slice(&[0u8; 20]));
                self.buf.extend_from_slice(b"\x89MCAP0\r\n");
                self.stage = 2;
            }
            _ => return false,
        }
        true
    }
}

impl Read for GeneratedBag {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let mut n = 0;
        while n < out.len() {
            if self.pos == self.buf.len() && !self.refill() {
                break;
            }
            let k = (self.buf.len() - self.pos).min(out.len() - n);
            out[n..n + k].copy_from_slice(&self.buf[self.pos..self.pos + k]);
            self.pos += k;
            n += k;
        }
        Ok(n)
    }
}

/// Peak resident set size of this process, KiB (`VmHWM` in /proc/self/status).
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn ten_hours_at_100_hz_stream_with_bounded_memory() {
    magyq::link_all_parts();
    let samples = HOURS * 3600 * RATE_HZ;
    let hour = 3600 * RATE_HZ as u64;
    for config in ["gyint.toml", "magyq.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs").join(config);
        let cfg = FilterConfig::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
        let reader = McapReader::from_reader(
            "generated-10h.mcap",
            GeneratedBag::new(samples),
            &InputSpec::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let (mut after_1h, mut estimates) = (None, 0u64);
        let t0 = std::time::Instant::now();
        let report = run_filter(filter.as_mut(), reader, |record, est, _| {
            estimates += u64::from(est.q_nav_from_body.is_some());
            if record.index == hour {
                after_1h = peak_rss_kib();
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{config}: {e}"));
        let after_10h = peak_rss_kib();
        assert_eq!(
            report.rows, samples as u64,
            "{config}: one sample per IMU message (mag merged)"
        );
        assert!(
            estimates > report.rows - 1000,
            "{config}: initialised early, {estimates} estimates"
        );
        println!(
            "{config}: {} samples (10 h at 100 Hz) in {:.1} s; peak RSS after 1 h {} KiB, after 10 h {} KiB",
            report.rows,
            t0.elapsed().as_secs_f64(),
            after_1h.unwrap_or(0),
            after_10h.unwrap_or(0)
        );
        if let (Some(a), Some(b)) = (after_1h, after_10h) {
            assert!(
                b <= a + 4 * 1024,
                "{config}: memory grew from {a} KiB to {b} KiB between hour 1 and 10"
            );
            assert!(b < 256 * 1024, "{config}: peak RSS {b} KiB");
        } else {
            println!(
                "NOTICE: /proc/self/status has no VmHWM here; the memory bound is not checked"
            );
        }
    }
}
