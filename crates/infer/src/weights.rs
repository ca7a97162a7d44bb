//! [`Weights`]: one tensor's values, borrowed from the memory-mapped weights file or from weights
//! embedded in the program (no copy) or, where the data is not 4-byte aligned or the machine is
//! big-endian, decoded once.

use std::ops::Range;
use std::sync::Arc;

use memmap2::Mmap;

/// The bytes of a `model.safetensors`: a read-only memory map of the file, or bytes compiled
/// into the program (`include_bytes!`).
#[derive(Debug)]
pub enum WeightBytes {
    /// The mapped file.
    Mapped(Mmap),
    /// Bytes that live as long as the program.
    Static(&'static [u8]),
}

impl std::ops::Deref for WeightBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            WeightBytes::Mapped(m) => m,
            WeightBytes::Static(b) => b,
        }
    }
}

/// The f32 values of one tensor, row-major in its PyTorch shape.
#[derive(Debug, Clone)]
pub enum Weights {
    /// A byte range of the `model.safetensors` bytes, 4-byte aligned, little-endian f32.
    Mapped(Arc<WeightBytes>, Range<usize>),
    /// Values held in memory (decoded from an unaligned file, or given by a caller).
    Owned(Vec<f32>),
}

impl Weights {
    /// The tensor at `range` of `map`: borrowed when it can be read in place, else decoded.
    pub(crate) fn from_map(map: &Arc<WeightBytes>, range: Range<usize>) -> Self {
        let bytes = &map[range.clone()];
        if cfg!(target_endian = "little") && bytemuck::try_cast_slice::<u8, f32>(bytes).is_ok() {
            return Weights::Mapped(map.clone(), range);
        }
        Weights::Owned(
            bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
        )
    }

    /// The values.
    pub fn as_slice(&self) -> &[f32] {
        match self {
            // Alignment and length were checked in `from_map`.
            Weights::Mapped(map, range) => bytemuck::cast_slice(&map[range.clone()]),
            Weights::Owned(v) => v,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.as_slice().len()
    }

    /// Whether the tensor holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the values are read in place from the mapped file.
    pub fn is_mapped(&self) -> bool {
        matches!(self, Weights::Mapped(..))
    }
}

impl From<Vec<f32>> for Weights {
    fn from(v: Vec<f32>) -> Self {
        Weights::Owned(v)
    }
}

impl std::ops::Deref for Weights {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        self.as_slice()
    }
}
