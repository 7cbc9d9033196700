//! ROS 2 bag folders (what `ros2 bag record` writes and `ros2 bag play` takes): the MCAP files
//! of the folder read in order as one recording ([`BagReader`]); sqlite3 bags are recognised
//! and refused with the conversion to MCAP storage.

mod folder;
mod metadata;
mod reader;

pub use folder::{bag_files, sqlite_bag_error};
pub use reader::BagReader;

/// The first bytes of an SQLite 3 database (a `.db3` bag).
pub const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";
