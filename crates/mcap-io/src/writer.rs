//! [`LogWriter`]: an MCAP file written to a temporary sibling and renamed into place when
//! finished, so that a crash never leaves a half-written log under the target name. Channels are
//! registered on first use, one per topic.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A schema: name, encoding and data.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SchemaSpec {
    /// Schema name (e.g. `foxglove.SceneUpdate`).
    pub name: String,
    /// Schema encoding (`jsonschema`).
    pub encoding: String,
    /// The schema itself.
    pub data: Vec<u8>,
}

impl SchemaSpec {
    /// A JSON schema.
    pub fn json(name: &str, schema: &str) -> Self {
        SchemaSpec {
            name: name.to_string(),
            encoding: "jsonschema".into(),
            data: schema.as_bytes().to_vec(),
        }
    }
}

/// An MCAP log being written.
pub struct LogWriter {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: HashMap<String, u16>,
    schemas: HashMap<SchemaSpec, u16>,
    sequence: HashMap<u16, u32>,
}

impl LogWriter {
    /// Starts `target` (written as `target.tmp-<pid>` until [`LogWriter::finish`]).
    pub fn create(target: &Path) -> Result<Self> {
        let temp = PathBuf::from(format!("{}.tmp-{}", target.display(), std::process::id()));
        let file = File::create(&temp).map_err(|source| Error::Io {
            path: temp.clone(),
            source,
        })?;
        let options = mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd));
        let writer = options
            .create(BufWriter::new(file))
            .map_err(|e| mcap_error(&temp, e))?;
        Ok(LogWriter {
            target: target.to_path_buf(),
            temp,
            writer: Some(writer),
            channels: HashMap::new(),
            schemas: HashMap::new(),
            sequence: HashMap::new(),
        })
    }

    /// Writes one message on `topic` (registered with `schema` and `message_encoding` on first
    /// use) at `log_time` / `publish_time` (nanoseconds).
    pub fn write(
        &mut self,
        topic: &str,
        schema: &SchemaSpec,
        message_encoding: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        let temp = self.temp.clone();
        let writer = self.writer.as_mut().expect("not finished");
        let channel = match self.channels.get(topic) {
            Some(&c) => c,
            None => {
                let schema_id = match self.schemas.get(schema) {
                    Some(&s) => s,
                    None => {
                        let s = writer
                            .add_schema(&schema.name, &schema.encoding, &schema.data)
                            .map_err(|e| mcap_error(&temp, e))?;
                        self.schemas.insert(schema.clone(), s);
                        s
                    }
                };
                let c = writer
                    .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
                    .map_err(|e| mcap_error(&temp, e))?;
                self.channels.insert(topic.to_string(), c);
                c
            }
        };
        let sequence = self.sequence.entry(channel).or_insert(0);
        *sequence += 1;
        writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: *sequence,
                    log_time,
                    publish_time,
                },
                data,
            )
            .map_err(|e| mcap_error(&temp, e))
    }

    /// Writes a JSON message.
    pub fn write_json(
        &mut self,
        topic: &str,
        schema: &SchemaSpec,
        time: u64,
        value: &impl serde::Serialize,
    ) -> Result<()> {
        let data = serde_json::to_vec(value).expect("JSON values serialise");
        self.write(topic, schema, "json", time, time, &data)
    }

    /// Finishes the log (summary, index) and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        let mut writer = self.writer.take().expect("finished once");
        writer.finish().map_err(|e| mcap_error(&self.temp, e))?;
        drop(writer);
        std::fs::rename(&self.temp, &self.target).map_err(|source| Error::Io {
            path: self.target.clone(),
            source,
        })?;
        Ok(self.target.clone())
    }
}

impl Drop for LogWriter {
    /// An unfinished log (an error on the way) is still finished properly, then removed: the
    /// target name never holds a partial file.
    fn drop(&mut self) {
        if let Some(mut w) = self.writer.take() {
            let _ = w.finish();
            drop(w);
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

pub(crate) fn mcap_error(path: &Path, e: mcap::McapError) -> Error {
    Error::Mcap {
        path: path.to_path_buf(),
        detail: e.to_string(),
    }
}
