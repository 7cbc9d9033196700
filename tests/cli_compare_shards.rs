//! `magyq compare --shard I/N` and `magyq merge`: 3 shards merged equal the unsharded run.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// 2 recordings × 4 configs; the second recording is a CSV of no known layout, so its 4 runs
/// fail: failed runs are merged too.
fn compare_args(dir: &Path) -> Vec<String> {
    let csv = dir.join("no_mag.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az\n");
    for i in 0..400 {
        text.push_str(&format!("{:.2},0.01,0,0.02,0,0,9.81\n", f64::from(i) * 0.01));
    }
    std::fs::write(&csv, text).unwrap();
    let mut args: Vec<String> = vec!["compare".into(), "--configs".into()];
    for c in ["gyint", "madgwick", "mahony", "mekf"] {
        args.push(repo(&format!("configs/{c}.toml")).display().to_string());
    }
    args.push("--input".into());
    args.push(
        repo("tests/data/broad/33_disturbed_attached_magnet_2cm.csv.gz").display().to_string(),
    );
    args.push(csv.display().to_string());
    args.push("--quiet".into());
    args
}

/// The JSON with every timing (`ns_per_sample`) set to 0: the rest must be equal exactly.
fn without_timings(mut v: Value) -> Value {
    fn walk(v: &mut Value) {
        match v {
            Value::Object(m) => {
                for (k, x) in m.iter_mut() {
                    if k == "ns_per_sample" {
                        *x = Value::from(0);
                    } else {
                        walk(x);
                    }
                }
            }
            Value::Array(a) => a.iter_mut().for_each(walk),
            _ => {}
        }
    }
    walk(&mut v);
    v
}

/// The markdown with the `ns/sample` column blanked.
fn without_timing_column(md: &str) -> String {
    let mut col = None;
    md.lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split('|').collect();
            if let Some(i) = cells.iter().position(|c| c.trim() == "ns/sample") {
                col = Some(i);
            } else if !l.starts_with('|') {
                col = None;
            }
            let timing = |&i: &usize| {
                i < cells.len() && !cells[i].contains("---") && cells[i].trim() != "ns/sample"
            };
            if let Some(i) = col.filter(timing) {
                cells[i] = " t ";
            }
            cells.join("|")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let args = compare_args(dir.path());
    let full_json = dir.path().join("full.json");
    let full = magyq().args(&args).arg("--json").arg(&full_json).output().unwrap();
    // the runs on the unreadable recording fail: exit 1 after writing
    assert_eq!(full.status.code(), Some(1), "{}", String::from_utf8_lossy(&full.stderr));
    let table = magyq().args(&args[..args.len() - 1]).output().unwrap();
    let table = String::from_utf8(table.stdout).unwrap();
    assert!(table.contains("| recording |"), "{table}");
    let mut parts = Vec::new();
    for i in [2, 0, 1] {
        let part = dir.path().join(format!("part{i}.json"));
        let out = magyq()
            .args(&args)
            .args(["--shard", &format!("{i}/3"), "--json"])
            .arg(&part)
            .output()
            .unwrap();
        let code = out.status.code();
        assert!(code == Some(0) || code == Some(1), "{}", String::from_utf8_lossy(&out.stderr));
        let v = read(&part);
        assert_eq!(v["shard"], format!("{i}/3"));
        parts.push(part);
    }
    // 8 pairs over 3 shards: 3 + 3 + 2 runs
    let runs: Vec<usize> = parts
        .iter()
        .map(|p| {
            read(p)["recordings"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["runs"].as_array().unwrap().len())
                .sum()
        })
        .collect();
    assert_eq!(runs.iter().sum::<usize>(), 8, "{runs:?}");
    let merged_json = dir.path().join("merged.json");
    let merged =
        magyq().arg("merge").args(&parts).arg("--json").arg(&merged_json).output().unwrap();
    assert_eq!(merged.status.code(), Some(1), "the failed run fails the merge too");
    let stderr = String::from_utf8_lossy(&merged.stderr);
    assert!(stderr.contains("4 of 8 runs failed"), "{stderr}");
    assert_eq!(without_timings(read(&merged_json)), without_timings(read(&full_json)));
    let merged_table = String::from_utf8(merged.stdout).unwrap();
    assert_eq!(without_timing_column(&merged_table), without_timing_column(&table));
    // the timings are the shards' own, carried exactly
    let full_text = std::fs::read_to_string(&merged_json).unwrap();
    assert!(full_text.contains("\"ns_per_sample\""));
}

#[test]
fn merge_refuses_missing_duplicate_and_foreign_parts() {
    let dir = tempfile::tempdir().unwrap();
    let args = compare_args(dir.path());
    let part = |i: usize, n: usize, name: &str| {
        let p = dir.path().join(name);
        magyq()
            .args(&args)
            .args(["--shard", &format!("{i}/{n}"), "--json"])
            .arg(&p)
            .output()
            .unwrap();
        p
    };
    let a = part(0, 2, "a.json");
    let b = part(1, 2, "b.json");
    let c = part(0, 3, "c.json");
    let err = |parts: &[&PathBuf]| {
        let out = magyq().arg("merge").args(parts).output().unwrap();
        assert_ne!(out.status.code(), Some(0));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert!(err(&[&a]).contains("missing shard 1/2"));
    assert!(err(&[&a, &a, &b]).contains("given twice"));
    assert!(err(&[&a, &c]).contains("shard counts differ"));
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{}").unwrap();
    assert!(err(&[&bad]).contains("not a part of magyq compare --shard"));
    let out = magyq().args(&args).args(["--shard", "3/3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "--shard needs --json and I < N");
    let ok = magyq().arg("merge").args([&a, &b]).arg("--quiet").output().unwrap();
    assert_eq!(ok.status.code(), Some(1), "the failed run of the set");
}
