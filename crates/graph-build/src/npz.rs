//! NumPy `.npz` output: one `.npy` (format 1.0, little-endian, C order) per array in an
//! uncompressed zip, written atomically. `numpy.load` reads it as it is.

use std::io::{Cursor, Write};
use std::path::Path;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::atomic_write::write_atomic;
use crate::error::{Error, Result};
use crate::graph::arrays::{Array, Data};

/// The `.npy` bytes of one array.
pub fn npy_bytes(array: &Array) -> Vec<u8> {
    let descr = match &array.data {
        Data::F32(_) => "<f4".to_string(),
        Data::F64(_) => "<f8".to_string(),
        Data::I64(_) => "<i8".to_string(),
        Data::U8(_) => "|u1".to_string(),
        Data::Bool(_) => "|b1".to_string(),
        Data::Str(s) => format!(
            "<U{}",
            s.iter()
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
                .max(1)
        ),
    };
    let shape = match array.shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", array.shape[0]),
        _ => format!(
            "({})",
            array
                .shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data_len(&array.data));
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    match &array.data {
        Data::F32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::F64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::I64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::U8(v) => out.extend_from_slice(v),
        Data::Bool(v) => out.extend(v.iter().map(|&b| b as u8)),
        Data::Str(v) => {
            let width = descr[2..].parse::<usize>().expect("width written above");
            for s in v {
                let n = s.chars().count();
                s.chars()
                    .for_each(|c| out.extend_from_slice(&(c as u32).to_le_bytes()));
                out.resize(out.len() + 4 * (width - n), 0);
            }
        }
    }
    out
}

fn data_len(data: &Data) -> usize {
    match data {
        Data::F32(v) => 4 * v.len(),
        Data::F64(v) => 8 * v.len(),
        Data::I64(v) => 8 * v.len(),
        Data::U8(v) => v.len(),
        Data::Bool(v) => v.len(),
        Data::Str(v) => v.iter().map(|s| 4 * s.len()).sum(),
    }
}

/// The `.npz` bytes of `arrays` (entries `<name>.npy`, stored, fixed timestamps: the same arrays
/// give the same bytes).
pub fn npz_bytes(arrays: &[Array]) -> Vec<u8> {
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Stored)
        .last_modified_time(DateTime::default())
        .large_file(false);
    for a in arrays {
        let bytes = npy_bytes(a);
        let large = bytes.len() >= u32::MAX as usize;
        zip.start_file(format!("{}.npy", a.name), options.large_file(large))
            .and_then(|()| zip.write_all(&bytes).map_err(Into::into))
            .expect("writing to memory cannot fail");
    }
    zip.finish()
        .expect("writing to memory cannot fail")
        .into_inner()
}

/// Writes `arrays` to `path` as `.npz`, atomically.
pub fn write_npz(path: &Path, arrays: &[Array]) -> Result<()> {
    if path.extension().is_none_or(|e| e != "npz") {
        return Err(Error::InvalidArgument {
            name: "out",
            detail: format!("{} must end in .npz", path.display()),
        });
    }
    write_atomic(path, &npz_bytes(arrays))
}
