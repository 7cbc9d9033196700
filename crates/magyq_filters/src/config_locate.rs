//! Key path → line: where a key of a config error stands in the TOML text; and `kind` first
//! in every table, so that errors inside typetag parts keep their key path.

pub(crate) use magyq_spec::line_col;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Moves the `kind` entry of every table of `table` (nested ones and array elements too) to
/// the front. typetag reads a part without buffering only when its tag comes first; a buffered
/// part loses the key path and the line of its errors.
pub(crate) fn kind_first(table: &mut DeTable<'_>) {
    if table.iter().position(|(k, _)| k.get_ref().as_ref() == "kind").is_some_and(|i| i > 0) {
        let (kind, rest): (Vec<_>, Vec<_>) =
            std::mem::take(table).into_iter().partition(|(k, _)| k.get_ref().as_ref() == "kind");
        *table = kind.into_iter().chain(rest).collect();
    }
    for (_, v) in table.iter_mut() {
        kind_first_in(v);
    }
}

fn kind_first_in(value: &mut Spanned<DeValue<'_>>) {
    match value.get_mut() {
        DeValue::Table(t) => kind_first(t),
        DeValue::Array(a) => a.as_mut().iter_mut().for_each(kind_first_in),
        _ => {}
    }
}

/// One step of a key path: a table key or an array index (`filter.updates[2].sigma_ut`).
#[derive(Debug, PartialEq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// The steps of a key path as the config errors print it (`a.b[2].c`); None when it is not
/// of that form.
fn steps(path: &str) -> Option<Vec<Step<'_>>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            out.push(Step::Key(key));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']')?;
            out.push(Step::Index(r[..end].parse().ok()?));
            rest = &r[end + 1..];
        }
        if !rest.is_empty() {
            return None;
        }
    }
    Some(out)
}

/// Byte offset of the deepest element of `path` that `text` holds: the key itself when it is
/// written, else the table (or array element) that would hold it. None when the text does not
/// parse or the path names nothing in it.
pub(crate) fn locate(text: &str, path: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let steps = steps(path)?;
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut found: Option<usize> = None;
    let mut value: Option<&DeValue<'_>> = None;
    for step in steps {
        match (step, value) {
            (Step::Key(k), None | Some(DeValue::Table(_))) => {
                if let Some(DeValue::Table(t)) = value {
                    table = t;
                }
                let Some((key, v)) = table.iter().find(|(key, _)| key.get_ref().as_ref() == k)
                else {
                    break;
                };
                found = Some(key.span().start);
                value = Some(v.get_ref());
            }
            (Step::Index(i), Some(DeValue::Array(a))) => {
                let Some(v) = a.as_ref().get(i) else { break };
                found = Some(v.span().start);
                value = Some(v.get_ref());
            }
            _ => break,
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"p\"\nnoise = [1.0, 2.0]\n[[filter.updates]]\nkind = \"a\"\n[[filter.updates]]\nkind = \"b\"\nsigma = 0.1\n";

    fn line(path: &str) -> Option<usize> {
        locate(TEXT, path).map(|b| line_col(TEXT, b).0)
    }

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            steps("filter.updates[2].sigma"),
            Some(vec![
                Step::Key("filter"),
                Step::Key("updates"),
                Step::Index(2),
                Step::Key("sigma")
            ])
        );
        assert_eq!(steps("a[1][2]"), Some(vec![Step::Key("a"), Step::Index(1), Step::Index(2)]));
        assert_eq!(steps("a[x]"), None);
        assert_eq!(steps("a[1]b"), None);
    }

    #[test]
    fn a_written_key_is_found_at_its_line() {
        assert_eq!(line("name"), Some(1));
        assert_eq!(line("filter.process.noise"), Some(6));
        assert_eq!(line("filter.updates[1].sigma"), Some(11));
        assert_eq!(line("filter.process.noise[1]"), Some(6));
    }

    #[test]
    fn a_defaulted_key_is_found_at_its_table() {
        // `updates[0]` has no `sigma`: the error belongs to the table's first key
        let first_update = line("filter.updates[0]").expect("the array element");
        assert!((7..=8).contains(&first_update), "{first_update}");
        assert_eq!(line("filter.updates[0].sigma"), Some(first_update));
        assert_eq!(line("filter.process.absent"), Some(4));
        assert_eq!(line("nothing"), None);
        assert_eq!(locate("not = = toml", "not"), None);
    }

    #[test]
    fn kind_moves_to_the_front_of_every_table() {
        let text = "[a]\nx = 1\nkind = \"k\"\n[[a.list]]\ny = 2\nkind = \"m\"\n";
        let mut doc = DeTable::parse(text).unwrap();
        kind_first(doc.get_mut());
        let Some((_, a)) = doc.get_ref().iter().next() else { panic!("a") };
        let DeValue::Table(a) = a.get_ref() else { panic!("table") };
        let keys: Vec<&str> = a.iter().map(|(k, _)| k.get_ref().as_ref()).collect();
        assert_eq!(keys, ["kind", "x", "list"]);
        let Some((_, list)) = a.iter().find(|(k, _)| k.get_ref().as_ref() == "list") else {
            panic!("list")
        };
        let DeValue::Array(list) = list.get_ref() else { panic!("array") };
        let DeValue::Table(e) = list.as_ref()[0].get_ref() else { panic!("element") };
        let keys: Vec<&str> = e.iter().map(|(k, _)| k.get_ref().as_ref()).collect();
        assert_eq!(keys, ["kind", "y"]);
    }

    #[test]
    fn line_col_counts_from_one() {
        let t = "ab\ncd";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        assert_eq!(line_col(t, 4), (2, 2));
        assert_eq!(line_col(t, 99), (2, 3));
    }
}
