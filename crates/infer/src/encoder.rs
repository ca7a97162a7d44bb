//! The lane and path node encoders (SPEC 4.2): `x = ReLU(MLP_a(pos) + MLP_b(feat))`, each MLP
//! `Linear -> ReLU -> Linear (no bias) -> GN`.

use crate::dense::{relu, GroupNorm, Linear};
use crate::error::{Error, Result};
use crate::export::Export;

/// One `Linear -> ReLU -> Linear -> GN` MLP.
#[derive(Debug, Clone)]
struct Mlp {
    fc1: Linear,
    fc2: Linear,
    norm: GroupNorm,
}

impl Mlp {
    fn apply(&self, x: &[f32], rows: usize, hidden: &mut [f32], out: &mut [f32]) {
        self.fc1.apply(x, rows, hidden, false);
        relu(hidden);
        self.fc2.apply(hidden, rows, out, false);
        self.norm.apply_rows(out);
    }
}

/// A node encoder (`lane_enc` or `path_enc`).
#[derive(Debug, Clone)]
pub struct NodeEncoder {
    pos: Mlp,
    feat: Mlp,
}

impl NodeEncoder {
    /// The encoder `name` (`lane_enc`, `path_enc`) of an export: `n_pos` and `n_feat` inputs.
    pub fn from_export(export: &Export, name: &str, n_pos: usize, n_feat: usize) -> Result<Self> {
        let d = export.architecture.d;
        let mlp = |part: &str, n_in: usize| -> Result<Mlp> {
            let p = format!("{name}.{part}");
            Ok(Mlp {
                fc1: Linear::from_export(export, &format!("{p}.fc1"), n_in, d, true)?,
                fc2: Linear::from_export(export, &format!("{p}.fc2"), d, d, false)?,
                norm: GroupNorm::from_export(export, &format!("{p}.norm"))?,
            })
        };
        Ok(NodeEncoder {
            pos: mlp("pos", n_pos)?,
            feat: mlp("feat", n_feat)?,
        })
    }

    /// `pos` `[N, n_pos]` and `feat` `[N, n_feat]` to `out` `[N, d]`; `scratch` is reused
    /// between calls.
    pub fn apply(
        &self,
        pos: &[f32],
        feat: &[f32],
        out: &mut Vec<f32>,
        scratch: &mut Vec<f32>,
    ) -> Result<()> {
        let rows = pos.len() / self.pos.fc1.n_in.max(1);
        if pos.len() != rows * self.pos.fc1.n_in || feat.len() != rows * self.feat.fc1.n_in {
            return Err(Error::invalid(
                "feat",
                format!(
                    "{} pos values and {} feature values do not make [N, {}] and [N, {}]",
                    pos.len(),
                    feat.len(),
                    self.pos.fc1.n_in,
                    self.feat.fc1.n_in
                ),
            ));
        }
        let d = self.pos.fc2.n_out;
        out.resize(rows * d, 0.0);
        // scratch: the MLPs' hidden layer, then MLP_b's output
        scratch.resize(2 * rows * d, 0.0);
        let (hidden, other) = scratch.split_at_mut(rows * d);
        self.pos.apply(pos, rows, hidden, out);
        self.feat.apply(feat, rows, hidden, other);
        for (o, v) in out.iter_mut().zip(other.iter()) {
            *o = (*o + v).max(0.0);
        }
        Ok(())
    }
}
