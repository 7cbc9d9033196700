//! The two keys of a bag's `metadata.yaml` the reader needs, read without a YAML library:
//! `storage_identifier` and the list `relative_file_paths`.

/// What `metadata.yaml` says about the bag's files.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct BagMetadata {
    /// `storage_identifier` (`mcap`, `sqlite3`), if stated.
    pub(crate) storage: Option<String>,
    /// `relative_file_paths`, in their order.
    pub(crate) files: Vec<String>,
}

/// Parses the block-style YAML rosbag2 writes.
pub(crate) fn parse_metadata(text: &str) -> BagMetadata {
    let mut m = BagMetadata::default();
    let mut list_indent: Option<usize> = None;
    for line in text.lines() {
        let body = line.trim_start();
        let indent = line.len() - body.len();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        if let Some(key_indent) = list_indent {
            if let Some(item) = body.strip_prefix("- ").filter(|_| indent >= key_indent) {
                m.files.push(unquote(item).to_owned());
                continue;
            }
            list_indent = None;
        }
        if let Some(v) = body.strip_prefix("storage_identifier:") {
            m.storage = Some(unquote(v).to_owned()).filter(|s| !s.is_empty());
        } else if let Some(v) = body.strip_prefix("relative_file_paths:") {
            // flow style `[a.mcap, b.mcap]` or a block list on the next lines
            let v = v.trim();
            if let Some(inner) = v.strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
                m.files.extend(
                    inner.split(',').map(unquote).filter(|s| !s.is_empty()).map(str::to_owned),
                );
            } else {
                list_indent = Some(indent);
            }
        }
    }
    m
}

fn unquote(v: &str) -> &str {
    let v = v.trim();
    v.strip_prefix('"')
        .and_then(|v| v.strip_suffix('"'))
        .or_else(|| v.strip_prefix('\'').and_then(|v| v.strip_suffix('\'')))
        .unwrap_or(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_storage_and_files_of_a_rosbag2_metadata_file() {
        let text = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  \
                    duration:\n    nanoseconds: 3\n  relative_file_paths:\n    - run_0.mcap\n    \
                    - \"run_1.mcap\"\n  files:\n    - path: run_0.mcap\n";
        let m = parse_metadata(text);
        assert_eq!(m.storage.as_deref(), Some("mcap"));
        assert_eq!(m.files, ["run_0.mcap", "run_1.mcap"]);
        let m = parse_metadata("storage_identifier: sqlite3\nrelative_file_paths: [a.db3]\n");
        assert_eq!(
            (m.storage.as_deref(), m.files.as_slice()),
            (Some("sqlite3"), &["a.db3".to_owned()][..])
        );
    }
}
