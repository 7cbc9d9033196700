//! Which MCAP channel feeds which sensor: the `[input] topics` mapping checked against the
//! schemas, encodings and message counts found in the file.

use std::collections::BTreeMap;

use magyq_sensors::{Sensor, SensorSet};

use super::ros2::{IMU_SCHEMA, MAG_SCHEMA};
use crate::input_spec::Topics;

/// The sensor a channel feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    /// `sensor_msgs/msg/Imu`: gyroscope and accelerometer.
    Imu,
    /// `sensor_msgs/msg/MagneticField`.
    Mag,
}

impl Role {
    const ALL: [Role; 2] = [Role::Imu, Role::Mag];

    fn key(self) -> &'static str {
        match self {
            Role::Imu => "imu",
            Role::Mag => "mag",
        }
    }

    fn schema(self) -> &'static str {
        match self {
            Role::Imu => IMU_SCHEMA,
            Role::Mag => MAG_SCHEMA,
        }
    }
}

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// ROS 2 CDR.
    Cdr,
    /// JSON with the ROS field layout.
    Json,
}

/// A mapped channel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Route {
    pub(crate) role: Role,
    pub(crate) encoding: Encoding,
    pub(crate) topic: String,
}

/// A channel as declared in the file.
#[derive(Debug, Clone)]
pub(crate) struct ChannelInfo {
    pub(crate) id: u16,
    pub(crate) topic: String,
    pub(crate) schema_id: u16,
    pub(crate) message_encoding: String,
}

/// A channel as listed in errors.
#[derive(Debug, Clone)]
struct Seen {
    id: u16,
    topic: String,
    schema: String,
    encoding: String,
    /// Messages on the channel, when the file's statistics (or a first pass) told.
    messages: Option<u64>,
}

/// Schemas and channels seen so far and the route of each channel.
#[derive(Debug, Clone, Default)]
pub(crate) struct ChannelTable {
    configured: [Option<String>; 2],
    schemas: Vec<(u16, String, String)>,
    routes: Vec<(u16, Option<Route>)>,
    seen: Vec<Seen>,
    bound: [Option<String>; 2],
    /// Channel ids of the bound topics.
    bound_ids: [Option<u16>; 2],
    /// Messages routed to each sensor so far.
    delivered: [u64; 2],
}

fn index(role: Role) -> usize {
    match role {
        Role::Imu => 0,
        Role::Mag => 1,
    }
}

impl ChannelTable {
    /// A table for the configured topics (unset ones are found by schema).
    pub(crate) fn new(topics: &Topics) -> Self {
        Self { configured: [topics.imu.clone(), topics.mag.clone()], ..Self::default() }
    }

    /// Records a schema (repeats are ignored).
    pub(crate) fn add_schema(&mut self, id: u16, name: &str, encoding: &str) {
        if !self.schemas.iter().any(|(i, ..)| *i == id) {
            self.schemas.push((id, name.to_owned(), encoding.to_owned()));
        }
    }

    fn schema_name(&self, id: u16) -> Option<&str> {
        self.schemas.iter().find(|(i, ..)| *i == id).map(|(_, n, _)| n.as_str())
    }

    /// Records a channel and decides its route; a configured topic with the wrong schema or
    /// encoding, or a second candidate for an unconfigured sensor, is an error.
    pub(crate) fn add_channel(&mut self, ch: &ChannelInfo) -> Result<(), String> {
        if self.routes.iter().any(|(i, _)| *i == ch.id) {
            return Ok(());
        }
        let schema = match ch.schema_id {
            0 => String::new(),
            id => self
                .schema_name(id)
                .ok_or_else(|| {
                    format!(
                        "channel {} ({}) names schema {id}, which is not defined",
                        ch.id, ch.topic
                    )
                })?
                .to_owned(),
        };
        self.add_resolved(ch, &schema)
    }

    /// [`Self::add_channel`] with the schema name already looked up (empty: none).
    pub(crate) fn add_resolved(&mut self, ch: &ChannelInfo, schema: &str) -> Result<(), String> {
        if self.routes.iter().any(|(i, _)| *i == ch.id) {
            return Ok(());
        }
        let schema = schema.to_owned();
        self.seen.push(Seen {
            id: ch.id,
            topic: ch.topic.clone(),
            schema: schema.clone(),
            encoding: ch.message_encoding.clone(),
            messages: None,
        });
        let mut route = None;
        for role in Role::ALL {
            let i = index(role);
            let candidate = match &self.configured[i] {
                Some(t) => *t == ch.topic,
                None => {
                    schema == role.schema()
                        && encoding(role, &schema, &ch.message_encoding).is_some()
                }
            };
            if !candidate {
                continue;
            }
            let Some(enc) = encoding(role, &schema, &ch.message_encoding) else {
                return Err(format!(
                    "topic {} (input.topics.{}) has schema {:?} with message encoding {:?}; \
                     expected {} in \"cdr\" or \"json\"",
                    ch.topic,
                    role.key(),
                    schema,
                    ch.message_encoding,
                    role.schema()
                ));
            };
            match &self.bound[i] {
                Some(t) if *t != ch.topic => {
                    return Err(format!(
                        "several {} topics ({t}, {}): choose one with [input] topics.{}",
                        role.schema(),
                        ch.topic,
                        role.key()
                    ));
                }
                _ => {
                    self.bound[i] = Some(ch.topic.clone());
                    self.bound_ids[i] = Some(ch.id);
                }
            }
            route = Some(Route { role, encoding: enc, topic: ch.topic.clone() });
            break;
        }
        self.routes.push((ch.id, route));
        Ok(())
    }

    /// The route of a channel: `Ok(None)` if it is not mapped, `Err` if it was never declared.
    pub(crate) fn route(&self, channel_id: u16) -> Result<Option<&Route>, String> {
        self.routes
            .iter()
            .find(|(i, _)| *i == channel_id)
            .map(|(_, r)| r.as_ref())
            .ok_or_else(|| format!("message on channel {channel_id}, which has no channel record"))
    }

    /// Sets the message count of every channel seen (a channel not in `counts` has none).
    pub(crate) fn set_message_counts(&mut self, counts: &BTreeMap<u16, u64>) {
        for s in &mut self.seen {
            s.messages = Some(counts.get(&s.id).copied().unwrap_or(0));
        }
    }

    /// Counts a message routed to `role`.
    pub(crate) fn count_delivered(&mut self, role: Role) {
        self.delivered[index(role)] += 1;
    }

    /// Messages of the channel bound to `role`, when the file's count is known.
    fn bound_messages(&self, role: Role) -> Option<u64> {
        let id = self.bound_ids[index(role)]?;
        self.seen.iter().find(|s| s.id == id).and_then(|s| s.messages)
    }

    /// [`Self::check_complete`] at the end of the data: an IMU topic that delivered nothing
    /// is an error too (a stream whose counts were not known up front).
    pub(crate) fn check_end(&self) -> Result<(), String> {
        self.check_complete()?;
        match &self.bound[index(Role::Imu)] {
            Some(imu) if self.delivered[index(Role::Imu)] == 0 => Err(format!(
                "topic {imu} ({IMU_SCHEMA}) delivered no messages; set [input] topics.imu. \
                 Channels: {}",
                self.channel_list()
            )),
            _ => Ok(()),
        }
    }

    /// The sensors the bound channels deliver: gyroscope and accelerometer from an IMU topic
    /// with messages, the magnetometer from a MagneticField topic with messages; `None`
    /// before the file's message counts are known (a stream, a file too broken to list).
    pub(crate) fn sensors(&self) -> Option<SensorSet> {
        if self.seen.is_empty() || self.seen.iter().any(|s| s.messages.is_none()) {
            return None;
        }
        let imu = self.bound_messages(Role::Imu).is_some_and(|n| n > 0);
        let mag = self.bound_messages(Role::Mag).is_some_and(|n| n > 0);
        Some(
            SensorSet::NONE
                .with(Sensor::Gyroscope, imu)
                .with(Sensor::Accelerometer, imu)
                .with(Sensor::Magnetometer, mag),
        )
    }

    /// Checks that every configured topic was found and that an IMU topic with messages is
    /// mapped (every filter needs its gyroscope and accelerometer); lists the file's channels
    /// otherwise.
    pub(crate) fn check_complete(&self) -> Result<(), String> {
        for role in Role::ALL {
            let i = index(role);
            if let Some(t) = &self.configured[i]
                && self.bound[i].is_none()
            {
                return Err(format!(
                    "topic {t} (input.topics.{}) is not in the file; its channels are: {}",
                    role.key(),
                    self.channel_list()
                ));
            }
        }
        if self.bound.iter().all(Option::is_none) {
            return Err(format!(
                "no {IMU_SCHEMA} or {MAG_SCHEMA} channel found; set [input] topics. Channels: {}",
                self.channel_list()
            ));
        }
        let Some(imu) = &self.bound[index(Role::Imu)] else {
            return Err(format!(
                "no {IMU_SCHEMA} channel in \"cdr\" or \"json\" found for the gyroscope and \
                 accelerometer; set [input] topics.imu. Channels: {}",
                self.channel_list()
            ));
        };
        if self.bound_messages(Role::Imu) == Some(0) {
            return Err(format!(
                "topic {imu} ({IMU_SCHEMA}) has no messages; set [input] topics.imu. Channels: {}",
                self.channel_list()
            ));
        }
        Ok(())
    }

    /// The topics bound to the sensors, for a description.
    pub(crate) fn bound_topics(&self) -> [Option<&str>; 2] {
        [self.bound[0].as_deref(), self.bound[1].as_deref()]
    }

    fn channel_list(&self) -> String {
        if self.seen.is_empty() {
            return "(none)".to_owned();
        }
        let mut items: Vec<String> = self
            .seen
            .iter()
            .take(40)
            .map(|c| {
                let schema = if c.schema.is_empty() { "no schema" } else { &c.schema };
                let n = c.messages.map_or_else(String::new, |n| {
                    format!(": {n} message{}", if n == 1 { "" } else { "s" })
                });
                format!("{} ({schema}, {}){n}", c.topic, c.encoding)
            })
            .collect();
        if self.seen.len() > 40 {
            items.push("…".to_owned());
        }
        items.join(", ")
    }
}

/// The encoding a channel of `role` can be decoded with, if any.
fn encoding(role: Role, schema: &str, message_encoding: &str) -> Option<Encoding> {
    match message_encoding {
        "cdr" if schema == role.schema() => Some(Encoding::Cdr),
        "json" if schema == role.schema() || schema.is_empty() => Some(Encoding::Json),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(id: u16, topic: &str, schema_id: u16, enc: &str) -> ChannelInfo {
        ChannelInfo { id, topic: topic.into(), schema_id, message_encoding: enc.into() }
    }

    #[test]
    fn configured_and_found_by_schema() -> Result<(), String> {
        let mut t = ChannelTable::new(&Topics { imu: Some("/imu/data".into()), mag: None });
        t.add_schema(1, IMU_SCHEMA, "ros2msg");
        t.add_schema(2, MAG_SCHEMA, "ros2msg");
        t.add_schema(3, "std_msgs/msg/String", "ros2msg");
        t.add_channel(&ch(1, "/imu/data_raw", 1, "cdr"))?;
        t.add_channel(&ch(2, "/imu/data", 1, "cdr"))?;
        t.add_channel(&ch(3, "/imu/mag", 2, "cdr"))?;
        t.add_channel(&ch(4, "/chatter", 3, "cdr"))?;
        assert_eq!(t.route(1)?, None);
        assert_eq!(t.route(2)?.map(|r| r.role), Some(Role::Imu));
        assert_eq!(t.route(3)?.map(|r| (r.role, r.encoding)), Some((Role::Mag, Encoding::Cdr)));
        assert!(t.route(9).is_err());
        t.check_complete()
    }

    #[test]
    fn wrong_schema_missing_topic_and_ambiguity_are_errors() {
        let mut t = ChannelTable::new(&Topics { imu: Some("/chatter".into()), mag: None });
        t.add_schema(3, "std_msgs/msg/String", "ros2msg");
        let e = t.add_channel(&ch(4, "/chatter", 3, "cdr")).err().unwrap_or_default();
        assert!(e.contains("std_msgs/msg/String") && e.contains("input.topics.imu"), "{e}");

        let mut t = ChannelTable::new(&Topics { imu: None, mag: Some("/mag".into()) });
        t.add_schema(1, IMU_SCHEMA, "ros2msg");
        assert!(t.add_channel(&ch(1, "/a", 1, "cdr")).is_ok());
        let e = t.add_channel(&ch(2, "/b", 1, "cdr")).err().unwrap_or_default();
        assert!(e.contains("/a") && e.contains("/b"), "{e}");
        let e = t.check_complete().err().unwrap_or_default();
        assert!(e.contains("/mag") && e.contains("/a (sensor_msgs/msg/Imu, cdr)"), "{e}");
    }
}
