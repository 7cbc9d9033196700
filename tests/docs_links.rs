//! The README and docs/ are plain Markdown whose relative links work: every linked file
//! exists and every `#anchor` names a heading of its target.
#![allow(clippy::expect_used)] // tests: failing loudly is the point

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The text without fenced code blocks (their brackets are code, not links).
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(md: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(md).unwrap_or_default();
    prose(&text)
        .lines()
        .filter_map(|l| l.trim_start_matches('#').strip_prefix(' ').filter(|_| l.starts_with('#')))
        .map(slug)
        .collect()
}

/// Targets of `[text](target)` links.
fn links(text: &str) -> Vec<String> {
    let text = prose(text);
    text.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &text[i + 2..];
            let end = rest.find([')', ' ', '\n'])?;
            Some(rest[..end].to_owned())
        })
        .collect()
}

fn markdown_files() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut dirs = vec![root().join("docs")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("docs/") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                out.push(path);
            }
        }
    }
    out
}

/// Problems of one file's links, as `file: link (why)`.
fn broken(md: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(md).expect("markdown file");
    let dir = md.parent().expect("parent");
    let mut out = Vec::new();
    for link in links(&text) {
        if link.starts_with("http://")
            || link.starts_with("https://")
            || link.starts_with("mailto:")
        {
            continue;
        }
        let (path, anchor) = link.split_once('#').unwrap_or((&link, ""));
        let target = if path.is_empty() { md.to_path_buf() } else { dir.join(path) };
        let name = md.strip_prefix(root()).unwrap_or(md).display().to_string();
        if !target.exists() {
            out.push(format!("{name}: {link} (no such file)"));
        } else if !anchor.is_empty()
            && target.extension().is_some_and(|e| e == "md")
            && !anchors(&target).contains(anchor)
        {
            out.push(format!("{name}: {link} (no such heading)"));
        }
    }
    out
}

#[test]
fn every_relative_link_resolves() {
    let files = markdown_files();
    assert!(files.len() > 5, "found {} markdown files", files.len());
    let problems: Vec<String> = files.iter().flat_map(|f| broken(f)).collect();
    assert!(problems.is_empty(), "broken links:\n{}", problems.join("\n"));
}

#[test]
fn the_checker_sees_a_broken_link_and_a_wrong_anchor() {
    let dir = tempfile::tempdir().expect("tempdir");
    let md = dir.path().join("a.md");
    std::fs::write(dir.path().join("b.md"), "# Output CSV: a contract\n").expect("write");
    std::fs::write(
        &md,
        "[ok](b.md#output-csv-a-contract) [gone](c.md) [bad](b.md#nope)\n```\n[code](x.md)\n```\n",
    )
    .expect("write");
    let found = broken(&md);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].contains("c.md") && found[1].contains("#nope"), "{found:?}");
}
