//! [`LanePlan`]: which lane rows each lane module of a forward pass computes (every row, or
//! only those the rest of the network reads), rebuilt in place for each graph.

use graph_build::graph::fusion_kinds::{Fusion, NodeType};
use graph_build::SceneGraph;

use crate::lane_conv::{LayerRows, Relations};
use crate::module_order::Module;

/// The lane rows each lane module computes: every row, or with pruning only those the network
/// reads later, found backwards from the modules that read lanes (L2A, L2P: the sources of their
/// edges; a LaneConv layer: its rows and their sources, [`Relations::expand`]). Rebuilt in place
/// for each graph, reusing its buffers.
#[derive(Debug, Default)]
pub(crate) struct LanePlan {
    pub(crate) mapnet: Vec<LayerRows>,
    pub(crate) l2l: Vec<LayerRows>,
    /// Per module of the model (in order): whether it is a fusion module into lanes that
    /// computes only some targets, and those targets.
    pub(crate) fusion_rows: Vec<(bool, Vec<u32>)>,
    need: Vec<bool>,
    next: Vec<bool>,
}

impl LanePlan {
    /// The restricted targets of module `m` (by position), if any.
    pub(crate) fn fusion_rows(&self, m: usize) -> Option<&[u32]> {
        self.fusion_rows
            .get(m)
            .and_then(|(on, rows)| on.then_some(rows.as_slice()))
    }

    pub(crate) fn build(
        &mut self,
        mapnet_layers: usize,
        modules: &[(String, Module)],
        graph: &SceneGraph,
        rel: &Relations,
        prune: bool,
    ) {
        let l2l_layers = modules
            .iter()
            .find_map(|(_, m)| match m {
                Module::L2l(b) => Some(b.layers()),
                _ => None,
            })
            .unwrap_or(0);
        self.mapnet.resize_with(mapnet_layers, Default::default);
        self.l2l.resize_with(l2l_layers, Default::default);
        self.fusion_rows
            .resize_with(modules.len(), Default::default);
        for (on, rows) in &mut self.fusion_rows {
            *on = false;
            rows.clear();
        }
        if !prune {
            for p in self.mapnet.iter_mut().chain(&mut self.l2l) {
                rel.rows_into(None, p);
            }
            return;
        }
        let LanePlan {
            mapnet,
            l2l,
            fusion_rows,
            need,
            next,
        } = self;
        need.clear();
        need.resize(rel.nodes(), false);
        // Layers backwards: each computes the rows needed after it, and needs their sources.
        let mut block_rows = |plans: &mut [LayerRows], need: &mut Vec<bool>| {
            for p in plans.iter_mut().rev() {
                rel.rows_into(Some(need), p);
                rel.expand(need, next);
                std::mem::swap(need, next);
            }
        };
        for (m, (_, module)) in modules.iter().enumerate().rev() {
            match module {
                Module::L2l(_) => block_rows(l2l, need),
                Module::P2p(_) => {}
                Module::Fusion(_, k) => {
                    let (_, src, dst) = Fusion::KINDS[*k];
                    if dst == NodeType::Lane {
                        let (on, rows) = &mut fusion_rows[m];
                        *on = true;
                        rows.extend((0..need.len() as u32).filter(|&u| need[u as usize]));
                    } else if src == NodeType::Lane {
                        for &s in graph.fusion.sets()[*k].sources() {
                            need[s as usize] = true;
                        }
                    }
                }
            }
        }
        block_rows(mapnet, need);
    }
}
