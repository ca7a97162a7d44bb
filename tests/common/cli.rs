//! What the command-line tests share: the repository root, the bundled fixture scenes, running
//! the binary, and an independent `.npz` reader.

#![allow(dead_code)] // each test binary uses part of this

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use graph_build::graph::arrays::Data;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn fixture_dirs() -> (PathBuf, PathBuf) {
    let f = root().join("tests/fixtures/argoverse1");
    (f.join("forecasting"), f.join("map_files"))
}

/// Runs the binary under test with `args` (without `$COOPTRAJ_WEIGHTS`, so that its default
/// weights are the bundled ones).
pub fn cooptraj(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cooptraj"))
        .args(args)
        .env_remove("COOPTRAJ_WEIGHTS")
        .output()
        .unwrap()
}

/// Every file of `dir` as (name, bytes), sorted by name.
pub fn folder_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// One parsed .npy: descr, shape, raw little-endian data.
pub struct Npy {
    pub descr: String,
    pub shape: Vec<usize>,
    pub data: Vec<u8>,
}

/// A minimal .npy 1.0 parser written from the format description (not the writer's code).
pub fn parse_npy(bytes: &[u8]) -> Npy {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "header padded to 64 bytes");
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    let field = |key: &str| {
        let start = header.find(key).unwrap() + key.len();
        &header[start..]
    };
    let descr = field("'descr': '").split('\'').next().unwrap().to_string();
    assert!(field("'fortran_order': ").starts_with("False"));
    let shape_text = field("'shape': (").split(')').next().unwrap();
    let shape = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    Npy {
        descr,
        shape,
        data: bytes[10 + len..].to_vec(),
    }
}

pub fn read_npz(path: &Path) -> BTreeMap<String, Npy> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    let mut out = BTreeMap::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).unwrap();
        let name = f.name().unwrap().strip_suffix(".npy").unwrap().to_string();
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes).unwrap();
        out.insert(name, parse_npy(&bytes));
    }
    out
}

/// The bytes a `.npy` of dtype `descr` holds for `data` (little-endian; strings as UTF-32
/// padded to the descr's width).
pub fn npy_bytes(data: &Data, descr: &str) -> Vec<u8> {
    match data {
        Data::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        Data::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        Data::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        Data::U8(v) => v.clone(),
        Data::Bool(v) => v.iter().map(|&b| b as u8).collect(),
        Data::Str(v) => {
            let width: usize = descr[2..].parse().unwrap();
            v.iter()
                .flat_map(|s| {
                    let mut c: Vec<u32> = s.chars().map(|c| c as u32).collect();
                    c.resize(width, 0);
                    c.into_iter().flat_map(u32::to_le_bytes)
                })
                .collect()
        }
    }
}
