//! The checks a pass makes on the input log before and while it streams: the log ends as an MCAP
//! file does (a truncated recording is refused at once), and no record or chunk exceeds
//! [`MAX_RECORD_BYTES`], so the reader's memory is bounded whatever the log's length.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};

/// The largest record, and the largest chunk (compressed or decompressed), the reader holds,
/// bytes: 256 MiB. A log with a larger one is refused (a clear error naming the limit); the
/// reader's memory is bounded by it, whatever the log's length.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// The reader's error, the size limits named.
pub(super) fn read_error(e: mcap::McapError) -> String {
    match e {
        mcap::McapError::RecordTooLarge { .. } | mcap::McapError::ChunkTooLarge(_) => format!(
            "{e}: this reader holds records and chunks of at most {} MiB",
            MAX_RECORD_BYTES >> 20
        ),
        e => e.to_string(),
    }
}

/// Checks, before the pass, that the log of `size` bytes ends as an MCAP file does (a footer
/// record, then the magic): a truncated log (a recording cut short) is refused at once.
pub(super) fn check_end(path: &Path, file: &mut File, size: u64) -> Result<()> {
    const FOOTER_RECORD: u64 = 1 + 8 + 20; // opcode, length, summary start, offset start, crc
    let magic = mcap::MAGIC;
    let tail_len = FOOTER_RECORD + magic.len() as u64;
    let bad = |detail: &str| Error::Mcap {
        path: path.to_path_buf(),
        detail: format!("{detail} (a truncated or corrupt log)"),
    };
    if size < magic.len() as u64 + tail_len {
        return Err(bad(&format!("{size} bytes, too short for an MCAP file")));
    }
    let mut tail = vec![0; tail_len as usize];
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    file.seek(SeekFrom::Start(size - tail_len)).map_err(io)?;
    file.read_exact(&mut tail).map_err(io)?;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    let (footer, end) = tail.split_at(FOOTER_RECORD as usize);
    if end != magic {
        return Err(bad("the file does not end with the MCAP magic"));
    }
    if footer[0] != mcap::records::op::FOOTER || footer[1..9] != 20u64.to_le_bytes() {
        return Err(bad("no footer record before the closing magic"));
    }
    Ok(())
}
