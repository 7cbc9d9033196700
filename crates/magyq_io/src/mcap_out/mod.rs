//! MCAP output that Foxglove displays: `foxglove.PoseInFrame` / `foxglove.FrameTransform`
//! (JSON, jsonschema schemas with the field layout of Foxglove's published schemas), a
//! diagnostics channel, truth, and the run's config and versions as metadata. One filter per
//! file ([`EstimateMcapWriter`]) or several on one recording ([`RecordingMcapWriter`]); a
//! simulated recording as a ROS 2 bag the MCAP reader reads back ([`SimMcapWriter`]); a PDR
//! track ([`TrackMcapWriter`]).

mod file;
mod json;
mod recording;
mod sim;
mod track;
mod writer;

pub use file::{
    DIAGNOSTICS_TOPIC, FRAMES_TOPIC, FilterTopics, MCAP_CRATE_VERSION, POSE_TOPIC, TF_TOPIC,
    TRUTH_CHILD_FRAME, TRUTH_TF_TOPIC, TRUTH_TOPIC,
};
pub use recording::{FilterId, McapFilterHeader, McapRecordingHeader, RecordingMcapWriter};
pub use sim::{SIM_IMU_TOPIC, SIM_MAG_TOPIC, SIM_TIME_OFFSET_NS, SimMcapWriter};
pub use track::{TRACK_ATTITUDE_TOPIC, TRACK_POSITION_TOPIC, TRACK_TOPIC, TrackMcapWriter};
pub use writer::{EstimateMcapWriter, McapOutputHeader};
