//! Running the `magyq` binary in tests: output text and exit-code checks.
#![allow(clippy::expect_used)]

use assert_cmd::Command;

pub fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs and checks the exit code; a one-line error on stderr for codes 1 and 2.
pub fn code(cmd: &mut Command, expected: i32) -> std::process::Output {
    let out = cmd.output().expect("runs");
    assert_eq!(
        out.status.code(),
        Some(expected),
        "stdout:\n{}\nstderr:\n{}",
        stdout(&out),
        stderr(&out)
    );
    if expected != 0 {
        let err = stderr(&out);
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
        assert!(err.starts_with("error: "), "{err}");
        assert!(!err.contains("backtrace") && !err.contains("panicked"), "{err}");
    }
    out
}
