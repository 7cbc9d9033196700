//! MCAP chunk CRCs are checked: a value changed inside a chunk is an error naming the file, the
//! chunk (index and byte offset) and both CRCs; `[input] mcap_crc = "skip"` reads it anyway, and
//! a chunk CRC of 0 ("not computed") is accepted.
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr};
use common::json_mcap::JsonMcap;

/// 3 s at rest, 100 Hz, IMU and magnetometer at the same stamps, in uncompressed chunks of
/// about 4 kB.
fn write(path: &Path, chunk_crcs: bool, data_crc: bool) {
    let options = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(4096))
        .calculate_chunk_crcs(chunk_crcs)
        .calculate_data_section_crc(data_crc);
    let mut w = JsonMcap::with_options(path, options);
    let imu = w.channel("/imu", "sensor_msgs/msg/Imu");
    let mag = w.channel("/imu/mag", "sensor_msgs/msg/MagneticField");
    for k in 0..300u32 {
        let t = 1_000_000_000 + u64::from(k) * 10_000_000;
        w.rest_sample(imu, mag, k, t);
    }
    w.finish();
}

/// File offsets of the top-level chunk records (opcode 0x06).
fn chunk_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut at = 8;
    let mut out = Vec::new();
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8 bytes"));
        if bytes[at] == 0x06 {
            out.push(at);
        }
        if bytes[at] == 0x02 {
            break; // footer
        }
        at += 9 + usize::try_from(len).expect("length");
    }
    out
}

/// Changes the accelerometer's `0.3` to `0.4` in the first message of chunk `k`; returns the
/// chunk's offset.
fn corrupt_chunk(path: &Path, k: usize) -> usize {
    let mut bytes = std::fs::read(path).expect("read");
    let chunks = chunk_offsets(&bytes);
    assert!(chunks.len() > k + 1, "{} chunks", chunks.len());
    let start = chunks[k];
    let pattern = b"\"x\":0.3";
    let at = bytes[start..]
        .windows(pattern.len())
        .position(|w| w == pattern)
        .map(|p| start + p + pattern.len() - 1)
        .expect("an IMU message in the chunk");
    assert!(at < chunks[k + 1], "the change is inside chunk {k}");
    bytes[at] = b'4';
    std::fs::write(path, bytes).expect("write");
    start
}

fn config(dir: &Path, input: &str) -> PathBuf {
    let base = std::fs::read_to_string(common::config("gyint.toml")).expect("gyint.toml");
    let path = dir.join(format!("gyint{}.toml", input.len()));
    std::fs::write(&path, format!("{base}\n[input]\n{input}\n")).expect("config");
    path
}

fn run(config: &Path, input: &Path, output: &Path) -> Command {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--quiet", "--config"]).arg(config);
    cmd.arg("--input").arg(input).arg("--output").arg(output);
    cmd
}

#[test]
fn a_corrupt_chunk_is_an_error_naming_the_chunk_unless_crc_checks_are_skipped() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("rec.mcap");
    write(&input, true, true);
    let out = dir.path().join("out.csv");
    code(&mut run(&config(dir.path(), ""), &input, &out), 0);

    let offset = corrupt_chunk(&input, 2);
    let err = stderr(&code(&mut run(&config(dir.path(), ""), &input, &out), 1));
    assert!(err.contains("rec.mcap") && err.contains("chunk 2: CRC mismatch"), "{err}");
    assert!(err.contains(&format!("at byte {offset}")), "{err}");
    assert!(err.contains("mcap_crc = \"skip\""), "{err}");
    let crc = |s: &str| s.len() == 8 && s.chars().all(|c| c.is_ascii_hexdigit());
    assert_eq!(err.split(|c: char| !c.is_ascii_alphanumeric()).filter(|w| crc(w)).count(), 2);

    let skip = config(dir.path(), "mcap_crc = \"skip\"");
    code(&mut run(&skip, &input, &out), 0);

    // the same in a bag folder
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).expect("dir");
    std::fs::copy(&input, bag.join("part_0.mcap")).expect("copy");
    let err = stderr(&code(&mut run(&config(dir.path(), ""), &bag, &out), 1));
    assert!(err.contains("part_0.mcap") && err.contains("chunk 2: CRC mismatch"), "{err}");
    code(&mut run(&skip, &bag, &out), 0);
}

#[test]
fn a_crc_of_zero_means_not_computed_and_is_accepted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (cfg, out) = (config(dir.path(), ""), dir.path().join("out.csv"));
    // chunk CRCs 0: the data section CRC still finds the change
    let input = dir.path().join("data_crc_only.mcap");
    write(&input, false, true);
    corrupt_chunk(&input, 1);
    let err = stderr(&code(&mut run(&cfg, &input, &out), 1));
    assert!(err.contains("data section CRC mismatch"), "{err}");
    // no CRC at all: read as it is
    let input = dir.path().join("nocrc.mcap");
    write(&input, false, false);
    corrupt_chunk(&input, 1);
    code(&mut run(&cfg, &input, &out), 0);
}
