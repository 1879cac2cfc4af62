//! The MCAP writer: channels declared with their JSON schema, messages written as JSON.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{Seek, Write};

/// Writing telemetry failed (the file, or the MCAP writer).
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    #[error("telemetry: {0}")]
    Mcap(#[from] mcap::McapError),
}

/// A channel of the file: its topic and the id its messages are written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Channel {
    pub(crate) id: u16,
}

/// An MCAP file of JSON messages, one schema per channel.
pub(crate) struct TelemetryWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    /// The message being built (kept between messages: no allocation per message once grown).
    json: String,
    /// Messages written per channel id.
    counts: BTreeMap<u16, u64>,
}

impl<W: Write + Seek> TelemetryWriter<W> {
    /// Starts the file (profile "" : plain JSON messages, as Foxglove reads them).
    pub(crate) fn new(out: W) -> Result<Self, TelemetryError> {
        let options = mcap::WriteOptions::new().compression(None);
        Ok(TelemetryWriter {
            mcap: mcap::Writer::with_options(out, options)?,
            json: String::with_capacity(1024),
            counts: BTreeMap::new(),
        })
    }

    /// A channel on `topic` whose messages follow the JSON schema `schema` named `schema_name`.
    pub(crate) fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
    ) -> Result<Channel, TelemetryError> {
        let schema_id = self
            .mcap
            .add_schema(schema_name, "jsonschema", schema.as_bytes())?;
        let id = self
            .mcap
            .add_channel(schema_id, topic, "json", &BTreeMap::new())?;
        self.counts.insert(id, 0);
        Ok(Channel { id })
    }

    /// Writes one message on `channel` at `t_ns` (log and publish time), its JSON built by
    /// `fill` into the writer's buffer.
    pub(crate) fn write(
        &mut self,
        channel: Channel,
        t_ns: u64,
        fill: impl FnOnce(&mut String),
    ) -> Result<(), TelemetryError> {
        self.json.clear();
        fill(&mut self.json);
        let count = self.counts.entry(channel.id).or_insert(0);
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: u32::try_from(*count).unwrap_or(u32::MAX),
            log_time: t_ns,
            publish_time: t_ns,
        };
        *count += 1;
        self.mcap
            .write_to_known_channel(&header, self.json.as_bytes())?;
        Ok(())
    }

    /// Finishes the file (summary, index, footer); the messages written per channel.
    pub(crate) fn finish(mut self) -> Result<BTreeMap<u16, u64>, TelemetryError> {
        self.mcap.finish()?;
        Ok(self.counts)
    }
}

/// A flat JSON object of numbers being written: `{"t_s":1.5,"e1_m":0.01}`. A field without a
/// value, or whose value is not finite (JSON has no NaN), is left out.
pub(crate) struct Fields<'a> {
    out: &'a mut String,
    first: bool,
}

impl<'a> Fields<'a> {
    pub(crate) fn begin(out: &'a mut String) -> Self {
        out.push('{');
        Fields { out, first: true }
    }

    /// Adds `name: v` (Rust's shortest round-trip decimal, as the CSV writes it).
    pub(crate) fn number(&mut self, name: &str, v: Option<f64>) -> &mut Self {
        if let Some(v) = v.filter(|v| v.is_finite()) {
            let sep = if self.first { "" } else { "," };
            self.first = false;
            // Writing to a String cannot fail.
            let _ = write!(self.out, "{sep}\"{name}\":{v}");
        }
        self
    }

    pub(crate) fn end(self) {
        self.out.push('}');
    }
}

/// The JSON schema of a flat object of numbers with these fields.
pub(crate) fn numbers_schema<'a>(title: &str, fields: impl IntoIterator<Item = &'a str>) -> String {
    let mut s = format!("{{\"title\":\"{title}\",\"type\":\"object\",\"properties\":{{");
    for (i, f) in fields.into_iter().enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let _ = write!(s, "{sep}\"{f}\":{{\"type\":\"number\"}}");
    }
    s.push_str("}}");
    s
}
