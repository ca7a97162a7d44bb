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
    /// The channel of each topic written with [`LogWriter::write`].
    channels: HashMap<String, u16>,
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
            sequence: HashMap::new(),
        })
    }

    /// Registers a channel: `topic` under `schema` (`None`: no schema), its messages encoded as
    /// `message_encoding`, with `metadata`. The same arguments give the same channel (schemas and
    /// channels are written once). Returns the channel's id for
    /// [`LogWriter::write_to_channel`].
    pub fn add_channel(
        &mut self,
        topic: &str,
        schema: Option<&SchemaSpec>,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16> {
        let writer = self.writer.as_mut().expect("not finished");
        let schema_id = match schema {
            Some(s) => writer
                .add_schema(&s.name, &s.encoding, &s.data)
                .map_err(|e| mcap_error(&self.temp, e))?,
            None => 0,
        };
        writer
            .add_channel(schema_id, topic, message_encoding, metadata)
            .map_err(|e| mcap_error(&self.temp, e))
    }

    /// Writes one message on the channel `channel` ([`LogWriter::add_channel`]) at `log_time` /
    /// `publish_time` (nanoseconds); its sequence number counts the channel's messages from 1.
    pub fn write_to_channel(
        &mut self,
        channel: u16,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        let writer = self.writer.as_mut().expect("not finished");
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
            .map_err(|e| mcap_error(&self.temp, e))
    }

    /// Writes one message on `topic` (registered with `schema` and `message_encoding` on first
    /// use: one channel per topic) at `log_time` / `publish_time` (nanoseconds).
    pub fn write(
        &mut self,
        topic: &str,
        schema: &SchemaSpec,
        message_encoding: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        let channel = match self.channels.get(topic) {
            Some(&c) => c,
            None => {
                let c =
                    self.add_channel(topic, Some(schema), message_encoding, &BTreeMap::new())?;
                self.channels.insert(topic.to_string(), c);
                c
            }
        };
        self.write_to_channel(channel, log_time, publish_time, data)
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

    /// Finishes the log (summary, index), flushes and syncs it, and renames it into place. On
    /// any error on the way the temporary file is removed: nothing is left behind, under the
    /// target name or beside it.
    pub fn finish(mut self) -> Result<PathBuf> {
        let writer = self.writer.take().expect("finished once");
        let result = self.finish_writer(writer);
        if result.is_err() {
            let _ = std::fs::remove_file(&self.temp);
        }
        result.map(|()| self.target.clone())
    }

    fn finish_writer(&self, mut writer: mcap::Writer<BufWriter<File>>) -> Result<()> {
        writer.finish().map_err(|e| mcap_error(&self.temp, e))?;
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Io { path, source }
        };
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| io(&self.temp)(e.into_error()))?;
        file.sync_all().map_err(io(&self.temp))?;
        drop(file);
        std::fs::rename(&self.temp, &self.target).map_err(io(&self.target))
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

fn mcap_error(path: &Path, e: mcap::McapError) -> Error {
    Error::Mcap {
        path: path.to_path_buf(),
        detail: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_files(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn a_failed_rename_leaves_no_temporary_file() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("log.mcap");
        let mut w = LogWriter::create(&target).unwrap();
        let schema = SchemaSpec::json("x.Any", "{}");
        w.write_json("/a", &schema, 1, &serde_json::json!({}))
            .unwrap();
        // The target becomes a non-empty folder before the rename: the rename must fail.
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("keep"), b"x").unwrap();
        let err = w.finish().unwrap_err().to_string();
        assert!(err.contains("log.mcap"), "{err}");
        assert_eq!(temp_files(tmp.path()), Vec::<String>::new());
        assert!(target.join("keep").is_file(), "the folder is untouched");
    }

    #[test]
    fn a_finished_log_is_complete_under_the_target_name_only() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("log.mcap");
        let mut w = LogWriter::create(&target).unwrap();
        let schema = SchemaSpec::json("x.Any", "{}");
        w.write_json("/a", &schema, 7, &serde_json::json!({"k": 1}))
            .unwrap();
        assert_eq!(w.finish().unwrap(), target);
        assert_eq!(temp_files(tmp.path()), Vec::<String>::new());
        let bytes = std::fs::read(&target).unwrap();
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .collect();
        assert_eq!(messages.len(), 1);
        assert_eq!(
            (messages[0].log_time, &messages[0].data[..]),
            (7, &b"{\"k\":1}"[..])
        );
    }
}
