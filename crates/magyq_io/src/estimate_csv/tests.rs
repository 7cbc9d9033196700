//! Round trip, atomicity and validation of the estimate CSV contract.

use std::error::Error;

use magyq_geometry::{Frame, quat};

use super::*;
use crate::error::IoError;

type TestResult = Result<(), Box<dyn Error>>;

fn header<'a>(extra: &'a [String]) -> EstimateCsvHeader<'a> {
    EstimateCsvHeader { version: "0.1.0", filter: "magyq", frame: Frame::Ned, extra_columns: extra }
}

#[test]
fn round_trip_keeps_every_bit() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    let extra = vec!["nis_mag".to_string(), "bias_x".to_string()];
    let mut w = EstimateCsvWriter::create(&path, &header(&extra))?;
    let q = quat(0.1_f64.sqrt(), -0.3, 1.0 / 3.0, 0.0);
    // a bag's stamps: 1.7e9 s, which an f64 of absolute seconds holds to 0.24 µs only
    let t0 = 1_700_000_000_123_456_789;
    w.write_row(t0, Some(&q), &[1e-300, -0.0])?;
    w.write_row(t0 + 3_500_000, None, &[f64::NAN, f64::INFINITY])?;
    w.write_row(t0 + 142_857_143, Some(&q), &[123_456_789.123_456_78, f64::MIN_POSITIVE])?;
    assert_eq!(w.rows_written(), 3);
    w.finish()?;

    let text = std::fs::read_to_string(&path)?;
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("# magyq 0.1.0; filter=magyq; frame=ned; t0_ns=1700000000123456789")
    );
    assert_eq!(lines.next(), Some("t_s,qw,qx,qy,qz,nis_mag,bias_x"));
    assert_eq!(lines.nth(1), Some("0.0035,NaN,NaN,NaN,NaN,NaN,inf"));

    let t = read_estimate_csv(&path)?;
    assert_eq!((t.version.as_str(), t.filter.as_str(), t.frame), ("0.1.0", "magyq", Frame::Ned));
    assert_eq!(t.columns, ["t_s", "qw", "qx", "qy", "qz", "nis_mag", "bias_x"]);
    assert_eq!(t.rows.len(), 3);
    assert_eq!(t.rows[0][..5], [0.0, q[0], q[1], q[2], q[3]]);
    assert_eq!(t.rows[0][5], 1e-300);
    assert!(t.rows[0][6] == 0.0 && t.rows[0][6].is_sign_negative());
    assert!(t.rows[1][1..6].iter().all(|v| v.is_nan()));
    assert_eq!(t.rows[1][6], f64::INFINITY);
    assert_eq!(
        t.rows[2],
        [0.142_857_143, q[0], q[1], q[2], q[3], 123_456_789.123_456_78, f64::MIN_POSITIVE]
    );
    assert_eq!(t.t0_ns, t0);
    let stamps: Vec<Option<i64>> = (0..4).map(|i| t.t_ns(i)).collect();
    assert_eq!(stamps, [Some(t0), Some(t0 + 3_500_000), Some(t0 + 142_857_143), None]);
    assert_eq!(t.quat(0), Some(q));
    assert_eq!(t.quat(1), None);
    assert_eq!(t.column_index("bias_x"), Some(6));

    let info = read_estimate_header(&path)?;
    assert_eq!(
        (info.version.as_str(), info.filter.as_str(), info.frame),
        ("0.1.0", "magyq", Frame::Ned)
    );
    assert_eq!(info.columns, t.columns);
    Ok(())
}

#[test]
fn header_reader_reads_two_lines_only_and_validates_them() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    // rows that would not parse are never read; further `; key=value` items are ignored
    std::fs::write(
        &path,
        "# magyq 0.1.0; filter=vqf; frame=enu; producer=x\nt_s,qw,qx,qy,qz\nbad\n",
    )?;
    let info = read_estimate_header(&path)?;
    assert_eq!((info.filter.as_str(), info.frame), ("vqf", Frame::Enu));
    assert!(read_estimate_csv(&path).is_err());
    std::fs::write(&path, "# magyq 0.1.0; frame=ned\nt_s,qw,qx,qy,qz\n")?;
    assert!(matches!(read_estimate_header(&path), Err(IoError::Header { line: 1, .. })));
    std::fs::write(&path, "# magyq 0.1.0; filter=a; frame=ned\nt,qw,qx,qy,qz\n")?;
    assert!(matches!(read_estimate_header(&path), Err(IoError::Header { line: 2, .. })));
    Ok(())
}

#[test]
fn dropped_writer_leaves_existing_file_untouched() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    std::fs::write(&path, "good output\n")?;
    {
        let mut w = EstimateCsvWriter::create(&path, &header(&[]))?;
        w.write_row(0, None, &[])?;
        // dropped: the run failed
    }
    assert_eq!(std::fs::read_to_string(&path)?, "good output\n");
    let leftovers = std::fs::read_dir(dir.path())?.count();
    assert_eq!(leftovers, 1, "temporary file must be removed");
    Ok(())
}

#[test]
fn dropped_writer_creates_no_file() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    drop(EstimateCsvWriter::create(&path, &header(&[]))?);
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(dir.path())?.count(), 0);
    Ok(())
}

#[test]
fn finish_replaces_existing_file() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    std::fs::write(&path, "old\n")?;
    let mut w = EstimateCsvWriter::create(&path, &header(&[]))?;
    w.write_row(500_000_000, None, &[])?;
    w.finish()?;
    assert_eq!(read_estimate_csv(&path)?.rows.len(), 1);
    assert_eq!(std::fs::read_dir(dir.path())?.count(), 1);
    Ok(())
}

#[test]
fn extras_length_must_match_header() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    let extra = vec!["a".to_string()];
    let mut w = EstimateCsvWriter::create(&path, &header(&extra))?;
    assert!(matches!(w.write_row(0, None, &[]), Err(IoError::InvalidOutput { .. })));
    assert!(matches!(w.write_row(0, None, &[1.0, 2.0]), Err(IoError::InvalidOutput { .. })));
    w.write_row(0, None, &[1.0])?;
    assert_eq!(w.rows_written(), 1);
    Ok(())
}

#[test]
fn names_that_would_break_the_format_are_rejected() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    let bad_extras: [&[&str]; 5] = [&["a,b"], &[""], &["qw"], &["x", "x"], &["line\nbreak"]];
    for extra in bad_extras {
        let extra: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        let r = EstimateCsvWriter::create(&path, &header(&extra));
        assert!(matches!(r, Err(IoError::InvalidOutput { .. })), "{extra:?}");
    }
    let h = EstimateCsvHeader { filter: "a;b", ..header(&[]) };
    assert!(matches!(EstimateCsvWriter::create(&path, &h), Err(IoError::InvalidOutput { .. })));
    let h = EstimateCsvHeader { version: "0.1 beta", ..header(&[]) };
    assert!(matches!(EstimateCsvWriter::create(&path, &h), Err(IoError::InvalidOutput { .. })));
    assert_eq!(std::fs::read_dir(dir.path())?.count(), 0);
    Ok(())
}

#[test]
fn missing_directory_is_a_write_error() {
    let path = std::path::Path::new("/nonexistent-magyq-dir/est.csv");
    assert!(matches!(EstimateCsvWriter::create(path, &header(&[])), Err(IoError::Write { .. })));
}

/// Writes `text` to a file and returns the reader's error.
fn read_error(text: &str) -> Result<IoError, Box<dyn Error>> {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    std::fs::write(&path, text)?;
    match read_estimate_csv(&path) {
        Ok(t) => Err(format!("expected an error, read {t:?}").into()),
        Err(e) => {
            assert!(e.to_string().contains("est.csv"), "{e}");
            Ok(e)
        }
    }
}

#[test]
fn reader_errors_name_line_and_column() -> TestResult {
    let ok_head = "# magyq 0.1.0; filter=f; frame=enu\nt_s,qw,qx,qy,qz,k\n";
    assert!(matches!(read_error("")?, IoError::Header { line: 1, .. }));
    assert!(matches!(read_error("t_s,qw,qx,qy,qz\n")?, IoError::Header { line: 1, .. }));
    let e = read_error("# magyq 0.1.0; filter=f; frame=up\nt_s,qw,qx,qy,qz\n")?;
    assert!(matches!(&e, IoError::Header { line: 1, reason, .. } if reason.contains("up")), "{e}");
    assert!(matches!(read_error("# magyq 0.1.0; frame=ned\n")?, IoError::Header { line: 1, .. }));
    assert!(matches!(
        read_error("# magyq 0.1.0; filter=f; frame=ned\n")?,
        IoError::Header { line: 2, .. }
    ));
    let e = read_error("# magyq 0.1.0; filter=f; frame=ned\nt_s,qx,qw,qy,qz\n")?;
    assert!(matches!(e, IoError::Header { line: 2, .. }));
    let e = read_error(&format!("{ok_head}0,1,0,0,0,1\n0.1,1,0,x0,0,2\n"))?;
    assert!(
        matches!(&e, IoError::Parse { line: 4, column, text, .. } if column == "qy" && text == "x0"),
        "{e}"
    );
    let e = read_error(&format!("{ok_head}0,1,0,0,0\n"))?;
    assert!(matches!(e, IoError::FieldCount { line: 3, expected: 6, got: 5, .. }));
    Ok(())
}

#[test]
fn reader_accepts_later_comment_items() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("est.csv");
    std::fs::write(
        &path,
        "# magyq 0.2.0; filter=x; frame=enu; seed=3\nt_s,qw,qx,qy,qz\n0,1,0,0,0\n",
    )?;
    let t = read_estimate_csv(&path)?;
    assert_eq!(t.frame, Frame::Enu);
    assert_eq!(t.rows, vec![vec![0.0, 1.0, 0.0, 0.0, 0.0]]);
    Ok(())
}
