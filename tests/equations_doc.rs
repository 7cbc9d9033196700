//! docs/equations.md stays true: every paper equation has a row, and every row's file exists,
//! defines the named items and cites the equation.
#![allow(clippy::expect_used)] // tests: failing loudly is the point

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The equation numbers a text cites: `Eq 12`, `Eqs 19–21, 26–32`, `Eqs 35, 37, 38`.
fn cited(text: &str) -> BTreeSet<u32> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("Eq") {
        let rest = &text[i + 2..];
        let rest = rest.strip_prefix('s').unwrap_or(rest);
        let Some(rest) = rest.strip_prefix(' ') else { continue };
        let list: String =
            rest.chars().take_while(|c| c.is_ascii_digit() || ", –-".contains(*c)).collect();
        for part in list.split(',') {
            let part = part.trim();
            let mut ends = part.split(['–', '-']).map(|s| s.trim().parse::<u32>());
            match (ends.next(), ends.next()) {
                (Some(Ok(a)), None) => {
                    out.insert(a);
                }
                (Some(Ok(a)), Some(Ok(b))) if a <= b => out.extend(a..=b),
                _ => {}
            }
        }
    }
    out
}

/// True when `text` defines `item` (`fn item`, `struct item`, …).
fn defines(text: &str, item: &str) -> bool {
    ["fn ", "struct ", "enum ", "const ", "type ", "trait "].iter().any(|kw| {
        text.match_indices(&format!("{kw}{item}")).any(|(i, m)| {
            let next = text[i + m.len()..].chars().next();
            !next.is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
    })
}

struct Row {
    eq: u32,
    file: Option<PathBuf>,
    items: Vec<String>,
}

fn rows() -> Vec<Row> {
    let doc = root().join("docs/equations.md");
    let text = std::fs::read_to_string(&doc).expect("docs/equations.md");
    let mut out = Vec::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 6 {
            continue;
        }
        let Ok(eq) = cells[1].parse::<u32>() else { continue };
        let file = cells[3].split_once("](").map(|(_, rest)| {
            let link = rest.trim_end_matches(')');
            doc.parent().expect("docs dir").join(link)
        });
        let items = cells[4].split('`').skip(1).step_by(2).map(str::to_owned).collect();
        out.push(Row { eq, file, items });
    }
    out
}

#[test]
fn every_paper_equation_has_a_row() {
    let got: BTreeSet<u32> = rows().iter().map(|r| r.eq).collect();
    let want: BTreeSet<u32> = (1..=47).collect();
    assert_eq!(got, want, "equations.md rows");
}

#[test]
fn every_row_points_at_code_that_defines_and_cites_it() {
    let mut checked = 0;
    for row in rows() {
        let Some(file) = row.file else {
            continue;
        };
        let text = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("Eq {}: {}: {e}", row.eq, file.display()));
        assert!(!row.items.is_empty(), "Eq {}: no item named", row.eq);
        for item in &row.items {
            assert!(defines(&text, item), "Eq {}: {} does not define {item}", row.eq, show(&file));
        }
        assert!(cited(&text).contains(&row.eq), "Eq {}: {} does not cite it", row.eq, show(&file));
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} rows name a file");
}

fn show(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

#[test]
fn citation_parser_reads_lists_and_ranges() {
    let c = cited("(paper §3.3–§4, Eqs 19–21, 26–32) and Eq 42 with; Eqs 35, 37, 38.");
    let want: BTreeSet<u32> = [19, 20, 21, 26, 27, 28, 29, 30, 31, 32, 35, 37, 38, 42].into();
    assert_eq!(c, want);
    assert!(cited("Equation 5, Eqn 3").is_empty());
    assert!(defines("pub fn h1(q: &Quat)", "h1"));
    assert!(!defines("pub fn h12(q: &Quat)", "h1"));
}
