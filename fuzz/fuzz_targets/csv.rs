//! Bytes as a CSV recording through `open_input_with`, the entry point of `magyq run`: layout
//! sniffing (BROAD, tyrex, x-io, simulator CSV), spreadsheet quirks, gzip (a file starting
//! with the gzip magic is named `.csv.gz`), and mapped CSV.
//!
//! Input: `[input] TOML` NUL `file bytes`, or just `file bytes` (default mapping: sniffing).
#![no_main]

use libfuzzer_sys::fuzz_target;
use magyq_io::{InputSpec, open_input_with};

fuzz_target!(|data: &[u8]| {
    let (spec, file) = match data.iter().position(|&b| b == 0) {
        Some(i) => {
            let text = String::from_utf8_lossy(&data[..i]);
            let Ok(spec) = toml::from_str::<InputSpec>(&text) else { return };
            (spec, &data[i + 1..])
        }
        None => (InputSpec::default(), data),
    };
    let name = if file.starts_with(&[0x1f, 0x8b]) { "rec.csv.gz" } else { "rec.csv" };
    let path = magyq_fuzz::scratch_file(name, file);
    if let Ok(source) = open_input_with(&path, &spec) {
        magyq_fuzz::drain(source, 100_000);
    }
});
