//! What the `magyq` commands guarantee about their outputs (issue 20, data loss): an output that
//! is one of the inputs is refused before anything is read; every output path is checked before
//! the run; all outputs of a command are published together or not at all; stale temporaries of
//! killed runs are removed, and nothing else.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use assert_cmd::Command;
use common::cli::{code, stderr, stdout};

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A 20-row BROAD CSV (the fast fixture).
const SMALL: &str = "crates/magyq_io/tests/data/broad_20rows.csv";
const TRIAL_15: &str = "tests/data/broad/15_undisturbed_fast_translation_A.csv.gz";
const BAG: &str = "tests/data/mcap/broad01_20s_ros2.mcap";

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `magyq run` with Madgwick (it starts at the first sample, so the 20-row fixture
/// initialises), in `cwd`, with the paths as given (relative to `cwd`).
fn run_in(cwd: &Path, input: &str, output: &str) -> Command {
    let mut cmd = magyq();
    cmd.current_dir(cwd)
        .args(["run", "--config"])
        .arg(common::config("madgwick.toml"))
        .args(["--input", input, "--output", output]);
    cmd
}

/// Checks a refusal: exit 2, both paths named, the input unchanged.
fn assert_refused(cmd: &mut Command, output: &str, input: &str, input_file: &Path, before: &[u8]) {
    let out = code(cmd, 2);
    let err = stderr(&out);
    assert!(err.contains(output) && err.contains(input), "names both paths: {err}");
    assert!(err.contains("input"), "{err}");
    assert!(stdout(&out).is_empty(), "nothing ran: {}", stdout(&out));
    assert_eq!(std::fs::read(input_file).expect("input still there"), before, "input unchanged");
}

#[test]
fn run_refuses_an_output_that_is_its_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let csv = std::fs::read(repo(SMALL)).expect("fixture");
    std::fs::write(d.join("rec.csv"), &csv).expect("write");
    std::fs::create_dir(d.join("sub")).expect("mkdir");
    let rec = d.join("rec.csv");
    // the same name, `./`, a detour through a folder, and an absolute path against a relative one
    for (input, output) in [
        ("rec.csv", "rec.csv"),
        ("rec.csv", "./rec.csv"),
        ("./rec.csv", "sub/../rec.csv"),
        ("rec.csv", rec.to_str().expect("utf-8 path")),
    ] {
        assert_refused(&mut run_in(d, input, output), output, input, &rec, &csv);
    }
    // a symbolic link and a hard link to the input
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("rec.csv", d.join("link.csv")).expect("symlink");
        assert_refused(&mut run_in(d, "rec.csv", "link.csv"), "link.csv", "rec.csv", &rec, &csv);
        assert_refused(&mut run_in(d, "link.csv", "rec.csv"), "rec.csv", "link.csv", &rec, &csv);
        std::fs::hard_link(d.join("rec.csv"), d.join("hard.csv")).expect("hard link");
        assert_refused(&mut run_in(d, "rec.csv", "hard.csv"), "hard.csv", "rec.csv", &rec, &csv);
    }
    // MCAP in = out
    let bag = std::fs::read(repo(BAG)).expect("fixture");
    std::fs::write(d.join("bag.mcap"), &bag).expect("write");
    let bag_path = d.join("bag.mcap");
    assert_refused(
        &mut run_in(d, "bag.mcap", "./bag.mcap"),
        "./bag.mcap",
        "bag.mcap",
        &bag_path,
        &bag,
    );
    // the config is an input too (here named like an output)
    let cfg = std::fs::read(common::config("gyint.toml")).expect("config");
    std::fs::write(d.join("cfg.csv"), &cfg).expect("write");
    let mut cmd = magyq();
    cmd.current_dir(d)
        .args(["run", "--config", "cfg.csv", "--input", "rec.csv", "--output", "cfg.csv"]);
    assert_refused(&mut cmd, "cfg.csv", "cfg.csv", &d.join("cfg.csv"), &cfg);
}

#[test]
fn compare_eval_demo_and_simulate_refuse_outputs_that_hit_inputs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let gz = std::fs::read(repo(TRIAL_15)).expect("fixture");
    std::fs::create_dir_all(d.join("data/csv")).expect("mkdir");
    let rec = d.join("data/csv/15.csv.gz");
    std::fs::write(&rec, &gz).expect("write");
    let cfg_text = std::fs::read(common::config("gyint.toml")).expect("config");
    std::fs::write(d.join("gyint.toml"), &cfg_text).expect("write");
    let cfg = d.join("gyint.toml");

    // compare: --json onto a recording given as a file, or found in a folder, or onto a config
    let mut cmd = magyq();
    cmd.current_dir(d).args([
        "compare",
        "--configs",
        "gyint.toml",
        "--input",
        "data/csv/15.csv.gz",
    ]);
    cmd.args(["--json", "./data/csv/15.csv.gz"]);
    assert_refused(&mut cmd, "./data/csv/15.csv.gz", "data/csv/15.csv.gz", &rec, &gz);
    let mut cmd = magyq();
    cmd.current_dir(d).args(["compare", "--configs", "gyint.toml", "--input", "data/csv"]);
    cmd.args(["--json", "data/csv/15.csv.gz"]);
    assert_refused(&mut cmd, "data/csv/15.csv.gz", "15.csv.gz", &rec, &gz);
    let mut cmd = magyq();
    cmd.current_dir(d).args(["compare", "--configs", "gyint.toml", "--input", "data/csv"]);
    cmd.args(["--json", "gyint.toml"]);
    assert_refused(&mut cmd, "gyint.toml", "gyint.toml", &cfg, &cfg_text);

    // eval: --json onto the dataset's trials.json
    let trials = br#"{"groups": [{"name": "all_trials", "level": 0, "category": ""}],
        "trials": {"15": {"groups": ["all_trials"]}}}"#;
    std::fs::write(d.join("data/trials.json"), trials).expect("write");
    let mut cmd = magyq();
    cmd.current_dir(d).args(["eval", "--dataset", "broad", "--path", "data", "--configs"]);
    cmd.args(["gyint.toml", "--out", "report", "--json", "data/trials.json"]);
    assert_refused(
        &mut cmd,
        "data/trials.json",
        "trials.json",
        &d.join("data/trials.json"),
        trials,
    );
    assert!(!d.join("report/report.md").exists(), "nothing written");

    // demo: an estimate file in --out that would be a recording of --data
    let small = std::fs::read(repo(SMALL)).expect("fixture");
    let inside = d.join("demo/estimates/gyint");
    std::fs::create_dir_all(&inside).expect("mkdir");
    std::fs::write(inside.join("gyint.csv"), &small).expect("write");
    let mut cmd = magyq();
    cmd.current_dir(d).args(["demo", "--only", "gyint", "--no-sim", "--estimates", "csv"]);
    cmd.args(["--out", "demo", "--data", "demo/estimates/gyint"]);
    assert_refused(&mut cmd, "gyint.csv", "gyint.csv", &inside.join("gyint.csv"), &small);
    assert!(!d.join("demo/comparison.md").exists(), "nothing written");
    // demo: --json onto a recording
    let mut cmd = magyq();
    cmd.current_dir(d).args(["demo", "--only", "gyint", "--no-sim", "--data", "data/csv"]);
    cmd.args(["--out", "demo2", "--json", "data/csv/15.csv.gz"]);
    assert_refused(&mut cmd, "data/csv/15.csv.gz", "15.csv.gz", &rec, &gz);

    // simulate: the output is the scenario file
    let scenario = b"name = \"s\"\nseed = 1\n[[phases]]\nkind = \"table\"\nduration_s = 1.0\n";
    std::fs::write(d.join("s.csv"), scenario).expect("write");
    let mut cmd = magyq();
    cmd.current_dir(d).args(["simulate", "--scenario", "s.csv", "--output", "./s.csv"]);
    assert_refused(&mut cmd, "./s.csv", "s.csv", &d.join("s.csv"), scenario);
}

#[test]
fn output_paths_are_checked_before_the_run_and_an_existing_output_is_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("out.csv"), "previous good output\n").expect("write");
    std::fs::create_dir(d.join("folder.svg")).expect("mkdir");
    std::fs::create_dir(d.join("folder.csv")).expect("mkdir");
    let input = repo(SMALL);
    let input = input.to_str().expect("utf-8 path");
    for (output, plot, needle) in [
        ("out.csv", "no/such/dir/p.svg", "no/such/dir"),
        ("out.csv", "folder.svg", "folder.svg"),
        ("out.csv", "p.png", "*.svg"),
        ("folder.csv", "p.svg", "folder.csv"),
        ("no/such/dir/out.csv", "p.svg", "no/such/dir"),
    ] {
        let mut cmd = run_in(d, input, output);
        cmd.args(["--plot", plot]);
        let out = code(&mut cmd, 2);
        assert!(stderr(&out).contains(needle), "{}", stderr(&out));
        assert!(stdout(&out).is_empty(), "the run did not start: {}", stdout(&out));
        assert_eq!(
            std::fs::read_to_string(d.join("out.csv")).expect("kept"),
            "previous good output\n"
        );
        assert_eq!(listing(d), ["folder.csv", "folder.svg", "out.csv"], "nothing else written");
    }
    // simulate: an output name it cannot write
    let scenario = d.join("s.toml");
    std::fs::write(
        &scenario,
        "name = \"s\"\nseed = 1\n[[phases]]\nkind = \"table\"\nduration_s = 1.0\n",
    )
    .expect("write");
    let mut cmd = magyq();
    cmd.current_dir(d).args(["simulate", "--scenario", "s.toml", "--output", "sim.txt"]);
    assert!(stderr(&code(&mut cmd, 2)).contains(".csv"));
    let mut cmd = magyq();
    cmd.current_dir(d).args(["simulate", "--scenario", "s.toml", "--output", "no/dir/sim.csv"]);
    assert!(stderr(&code(&mut cmd, 2)).contains("no/dir"));
    // compare: --json in a folder that does not exist fails before the runs
    let mut cmd = magyq();
    cmd.current_dir(d).args(["compare", "--configs"]).arg(common::config("gyint.toml"));
    cmd.args(["--input", input, "--json", "no/dir/c.json"]);
    let out = code(&mut cmd, 2);
    assert!(stdout(&out).is_empty(), "{}", stdout(&out));
    // --json names a JSON file (or -): another extension is refused, nothing is written
    let mut cmd = magyq();
    cmd.current_dir(d).args(["compare", "--configs"]).arg(common::config("gyint.toml"));
    cmd.args(["--input", input, "--json", "c.csv"]);
    let out = code(&mut cmd, 2);
    assert!(stderr(&out).contains("c.csv") && stderr(&out).contains("*.json"), "{}", stderr(&out));
    assert!(!d.join("c.csv").exists());
}

/// A write that fails after every output was checked (here: a file size limit, so the plot,
/// bigger than the estimate CSV, cannot be written) publishes nothing: the estimate CSV that
/// was written completely is not put in place either.
#[cfg(unix)]
#[test]
fn a_failed_write_publishes_no_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("out.csv"), "previous good output\n").expect("write");
    std::fs::write(d.join("run.svg"), "previous good plot\n").expect("write");
    let bin = assert_cmd::cargo::cargo_bin("magyq");
    // ignore SIGXFSZ so that a write beyond the limit fails with EFBIG instead of killing
    let script = "trap '' XFSZ; ulimit -f 32; exec \"$0\" \"$@\"";
    let out = std::process::Command::new("sh")
        .current_dir(d)
        .args(["-c", script])
        .arg(&bin)
        .args(["run", "--quiet", "--config"])
        .arg(common::config("madgwick.toml"))
        .arg("--input")
        .arg(repo(SMALL))
        .args(["--output", "out.csv", "--plot", "run.svg"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1), "stderr: {}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("run.svg") && err.lines().count() == 1, "{err}");
    assert_eq!(std::fs::read_to_string(d.join("out.csv")).expect("kept"), "previous good output\n");
    assert_eq!(std::fs::read_to_string(d.join("run.svg")).expect("kept"), "previous good plot\n");
    assert_eq!(listing(d), ["out.csv", "run.svg"], "no temporary left behind");
    // without the limit both appear
    code(
        run_in(d, repo(SMALL).to_str().expect("utf-8"), "out.csv")
            .args(["--quiet", "--plot", "run.svg"]),
        0,
    );
    assert!(std::fs::read_to_string(d.join("out.csv")).expect("written").starts_with("# magyq"));
    assert!(std::fs::read_to_string(d.join("run.svg")).expect("written").contains("<svg"));
}

/// The same in the demo: its heading plots cannot be written, so neither its table nor its
/// JSON (written completely, and before the plots) replaces the previous ones.
#[cfg(unix)]
#[test]
fn a_failed_write_in_the_demo_publishes_no_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir(d.join("demo")).expect("mkdir");
    std::fs::write(d.join("demo/comparison.md"), "previous table\n").expect("write");
    let script = "trap '' XFSZ; ulimit -f 32; exec \"$0\" \"$@\"";
    let out = std::process::Command::new("sh")
        .current_dir(d)
        .args(["-c", script])
        .arg(assert_cmd::cargo::cargo_bin("magyq"))
        .args(["demo", "--quiet", "--only", "gyint", "--no-sim", "--estimates", "none"])
        .arg("--data")
        .arg(repo("tests/data/broad"))
        .args(["--out", "demo"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1), "stderr: {}", stderr(&out));
    assert!(stderr(&out).contains("heading_error_"), "{}", stderr(&out));
    let md = std::fs::read_to_string(d.join("demo/comparison.md")).expect("kept");
    assert_eq!(md, "previous table\n");
    assert_eq!(listing(&d.join("demo")), ["comparison.md"], "nothing else, no temporary");
}

/// The pid of a process that has ended.
fn dead_pid() -> u32 {
    let mut child = std::process::Command::new(std::env::current_exe().expect("exe"))
        .arg("--list")
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    child.wait().expect("wait");
    pid
}

/// Creates `dir/name` with some bytes and the given age.
fn file_aged(dir: &Path, name: &str, age: Duration) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, vec![b'x'; 4096]).expect("write");
    let f = std::fs::File::options().write(true).open(&p).expect("open");
    f.set_modified(SystemTime::now() - age).expect("set mtime");
    p
}

#[test]
fn stale_temporaries_of_killed_runs_are_removed_and_nothing_else() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let dead = dead_pid();
    let me = std::process::id();
    let fresh = Duration::from_secs(60);
    let old = Duration::from_secs(48 * 3600);
    // ours and stale: the process is gone (Linux can tell), or it is older than 24 h
    let by_pid = format!(".out.csv.magyq-{dead}-18c2d4e5f6a7b8c9-Ab3dE9.tmp");
    let by_age = format!(".run.svg.magyq-{me}-18c2d4e5f6a7b8c9-zz09QQ.tmp");
    file_aged(d, &by_age, old);
    let can_tell = cfg!(target_os = "linux");
    if can_tell {
        file_aged(d, &by_pid, fresh);
    }
    // not ours, or not stale: all kept
    let kept = [
        format!(".out.csv.magyq-{me}-18c2d4e5f6a7b8c9-Ab3dE9.tmp"), // a live process, recent
        format!(".out.csv.magyq-{dead}-18c2d4e5f6a7b8c9-Ab3dE.tmp"), // 5 random characters
        format!(".out.csv.magyq-{dead}-18c2d4e5f6a7b8c9-Ab3dE9.tmp.bak"),
        format!(".out.csv.magyq-{dead}-18C2D4E5F6A7B8C9-Ab3dE9.tmp"), // upper-case stamp
        format!("out.csv.magyq-{dead}-18c2d4e5f6a7b8c9-Ab3dE9.tmp"),  // no leading dot
        format!(".other.csv.magyq-{dead}-18c2d4e5f6a7b8c9-Ab3dE9.tmp"), // another file's
        format!(".out.csv.magyq-x{dead}-18c2d4e5f6a7b8c9-Ab3dE9.tmp"),
        ".out.csv.Ab3dE9.tmp".to_owned(), // tempfile's plain naming (older magyq)
        ".out.csv.tmp".to_owned(),
    ];
    for k in &kept {
        file_aged(d, k, if k.contains(&me.to_string()) { fresh } else { old });
    }
    let input = repo(SMALL);
    let input = input.to_str().expect("utf-8 path");
    let out = code(run_in(d, input, "out.csv").args(["--plot", "run.svg"]), 0);
    let err = stderr(&out);
    let removed: Vec<&str> = err.lines().filter(|l| l.contains("stale temporary")).collect();
    assert_eq!(removed.len(), if can_tell { 2 } else { 1 }, "one line per removed file: {err}");
    assert!(err.contains(&by_age) && err.contains("24 h"), "{err}");
    if can_tell {
        assert!(err.contains(&by_pid) && err.contains(&format!("process {dead}")), "{err}");
    }
    let mut expected: Vec<String> = kept.to_vec();
    expected.extend(["out.csv".to_owned(), "run.svg".to_owned()]);
    expected.sort();
    assert_eq!(listing(d), expected, "only the stale temporaries of our naming went");

    // --quiet: removed without a word; compare counts them in its JSON
    let stale = format!(".c.json.magyq-{me}-18c2d4e5f6a7b8c9-q1w2e3.tmp");
    file_aged(d, &stale, old);
    let mut cmd = magyq();
    cmd.current_dir(d).args(["compare", "--quiet", "--configs"]);
    // Madgwick starts at the first sample (GyInt would not initialise on 20 rows: a failed run)
    cmd.arg(common::config("madgwick.toml"));
    cmd.args(["--input", input, "--json", "c.json"]);
    let out = code(&mut cmd, 0);
    assert!(stderr(&out).is_empty(), "{}", stderr(&out));
    assert!(!d.join(&stale).exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("c.json")).expect("json"))
            .expect("parses");
    assert_eq!(json["stale_temporaries_removed"], 1, "{json}");
}
