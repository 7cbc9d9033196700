//! Which files of a bag folder hold the recording, in order.

use std::path::{Path, PathBuf};

use super::metadata::parse_metadata;
use crate::error::IoError;

/// The error for a ROS 2 bag in sqlite3 storage (`path`: the `.db3` file or its folder).
pub fn sqlite_bag_error(path: &Path) -> IoError {
    IoError::Bag {
        path: path.to_path_buf(),
        reason: "a ROS 2 bag in sqlite3 storage (.db3), which magyq does not read; convert it \
                 to MCAP storage with `ros2 bag convert -i <bag folder> -o out.yaml`, out.yaml \
                 holding `output_bags: [{uri: <new folder>, storage_id: mcap, all_topics: \
                 true}]`, and pass the new folder (or record with `ros2 bag record -s mcap`)"
            .to_owned(),
    }
}

/// The MCAP files of bag folder `dir`, in recording order: the `relative_file_paths` of its
/// `metadata.yaml` when it has one, else its `*.mcap` files in name order.
pub fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let bag_err = |reason: String| IoError::Bag { path: dir.to_path_buf(), reason };
    let meta_path = dir.join("metadata.yaml");
    if meta_path.is_file() {
        let text = std::fs::read_to_string(&meta_path).map_err(|source| IoError::Read {
            path: meta_path.clone(),
            line: 0,
            source,
        })?;
        let meta = parse_metadata(&text);
        let sqlite = meta.storage.as_deref() == Some("sqlite3")
            || meta.files.iter().any(|f| has_ext(Path::new(f), "db3"));
        if sqlite {
            return Err(sqlite_bag_error(dir));
        }
        if !meta.files.is_empty() {
            let files: Vec<PathBuf> = meta.files.iter().map(|f| dir.join(f)).collect();
            if let Some(missing) = files.iter().find(|f| !f.is_file()) {
                return Err(bag_err(format!(
                    "metadata.yaml lists {}, which is not in the folder",
                    missing.display()
                )));
            }
            if let Some(other) = files.iter().find(|f| !has_ext(f, "mcap")) {
                return Err(bag_err(format!(
                    "metadata.yaml lists {}, not an .mcap file (compressed bag files are not \
                     read; decompress them or convert the bag with `ros2 bag convert`)",
                    other.display()
                )));
            }
            return Ok(files);
        }
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|source| IoError::Open { path: dir.to_path_buf(), source })?;
    let mut mcap = Vec::new();
    let mut db3 = false;
    for e in entries {
        let p = e.map_err(|source| IoError::Open { path: dir.to_path_buf(), source })?.path();
        if p.is_file() && has_ext(&p, "mcap") {
            mcap.push(p);
        } else {
            db3 |= has_ext(&p, "db3");
        }
    }
    if mcap.is_empty() {
        return Err(if db3 {
            sqlite_bag_error(dir)
        } else {
            bag_err(
                "a folder without .mcap files (nor a metadata.yaml listing them): pass a \
                     ROS 2 bag folder in MCAP storage, or a file"
                    .to_owned(),
            )
        });
    }
    mcap.sort();
    Ok(mcap)
}

fn has_ext(p: &Path, ext: &str) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
