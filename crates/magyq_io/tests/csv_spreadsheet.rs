//! CSV files saved by spreadsheets: a UTF-8 byte order mark, a `sep=;` first line, and cells
//! with a decimal comma (an error that says so, with file, line and column).

use std::io::Write;
use std::path::{Path, PathBuf};

use magyq_io::{CsvMapping, MappedCsvReader, Record, open_input};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn write(dir: &Path, name: &str, text: &str) -> Result<PathBuf, std::io::Error> {
    let p = dir.join(name);
    std::fs::File::create(&p)?.write_all(text.as_bytes())?;
    Ok(p)
}

fn mapping() -> CsvMapping {
    toml::from_str(
        r#"time = { column = "t", unit = "s" }
           gyro = { columns = ["gx", "gy", "gz"], unit = "rad/s" }
           acc = { columns = ["ax", "ay", "az"], unit = "m/s2" }"#,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

const ROWS: &str = "t,gx,gy,gz,ax,ay,az\n0.00,0.1,0,0,0,0,9.81\n0.01,0.2,0,0,0,0,9.80\n";

#[test]
fn a_byte_order_mark_and_a_separator_line_are_read_past() -> TestResult {
    let dir = tempfile::tempdir()?;
    let plain = MappedCsvReader::open(write(dir.path(), "a.csv", ROWS)?, &mapping())?;
    let plain: Vec<Record> = plain.collect::<Result<_, _>>()?;
    assert_eq!(plain.len(), 2);
    let excel = format!("\u{feff}sep=;\r\n{}", ROWS.replace(',', ";").replace('\n', "\r\n"));
    let p = write(dir.path(), "excel.csv", &excel)?;
    let rows: Vec<Record> = MappedCsvReader::open(&p, &mapping())?.collect::<Result<_, _>>()?;
    assert_eq!(rows, plain, "the file's sep=; wins over the mapping's default ','");
    let bom = write(dir.path(), "bom.csv", &format!("\u{feff}{ROWS}"))?;
    let rows: Vec<Record> = MappedCsvReader::open(&bom, &mapping())?.collect::<Result<_, _>>()?;
    assert_eq!(rows, plain, "the header's first name is `t`, not BOM + `t`");
    Ok(())
}

#[test]
fn a_sniffed_layout_is_recognised_behind_a_bom_and_a_separator_line() -> TestResult {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/xio/sensor_data_first300.csv");
    let text = std::fs::read_to_string(&src)?;
    let want: Vec<Record> = open_input(&src)?.collect::<Result<_, _>>()?;
    let dir = tempfile::tempdir()?;
    for (name, variant) in [
        ("bom.csv", format!("\u{feff}{text}")),
        ("semicolon.csv", format!("sep=;\n{}", text.replace(',', ";"))),
    ] {
        let p = write(dir.path(), name, &variant)?;
        let got: Vec<Record> = open_input(&p)?.collect::<Result<_, _>>()?;
        assert_eq!(got, want, "{name}");
    }
    Ok(())
}

#[test]
fn a_decimal_comma_is_named_with_file_line_and_column() -> TestResult {
    let dir = tempfile::tempdir()?;
    let text = "sep=;\nt;gx;gy;gz;ax;ay;az\n0;0;0;0;0;0;9.81\n0.01;0;0;0;0;0;9,81\n";
    let p = write(dir.path(), "comma.csv", text)?;
    let e = MappedCsvReader::open(&p, &mapping())?
        .collect::<Result<Vec<_>, _>>()
        .err()
        .ok_or("a decimal comma must not parse")?
        .to_string();
    assert!(e.contains("comma.csv:4: column az: cannot parse \"9,81\""), "{e}");
    assert!(e.contains("looks like a decimal comma"), "{e}");
    Ok(())
}
