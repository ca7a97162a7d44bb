//! The modules after MapNet (L2L, P2P and the fusion modules), in the order `model.json` lists
//! them (SPEC section 4.5).

use graph_build::graph::fusion_kinds::Fusion;

use crate::architecture::Architecture;
use crate::error::{Error, Result};
use crate::export::Export;
use crate::fusion::FusionModule;
use crate::lane_conv::LaneConvBlock;

/// One module after MapNet.
#[derive(Debug, Clone)]
pub(crate) enum Module {
    L2l(LaneConvBlock),
    P2p(LaneConvBlock),
    /// A fusion module and the index of its edge set in [`Fusion::KINDS`].
    Fusion(FusionModule, usize),
}

/// The modules `arch.modules` names, in its order, with their weights from `export`; `lane_rel`
/// are the lane relations of `arch` (their names).
pub(crate) fn modules_from_export(
    export: &Export,
    arch: &Architecture,
    lane_rel: &[String],
) -> Result<Vec<(String, Module)>> {
    let mut modules = Vec::new();
    for name in &arch.modules {
        let module = match name.as_str() {
            "l2l" => Module::L2l(LaneConvBlock::from_export(
                export,
                "l2l",
                lane_rel,
                arch.lane_layers,
            )?),
            "p2p" => Module::P2p(LaneConvBlock::from_export(
                export,
                "p2p",
                &arch.path_relations(),
                arch.path_layers,
            )?),
            other => {
                let k = Fusion::KINDS
                    .iter()
                    .position(|(n, _, _)| *n == other)
                    .ok_or(Error::Architecture {
                        name: "modules",
                        detail: format!("unknown module {other:?}"),
                    })?;
                let edge_dim = Fusion::attr_dim(Fusion::KINDS[k].1);
                let m = FusionModule::from_export(export, other, edge_dim, arch.fusion_layers)?;
                Module::Fusion(m, k)
            }
        };
        modules.push((name.clone(), module));
    }
    Ok(modules)
}
