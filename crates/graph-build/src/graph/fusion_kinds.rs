//! The four node types, node counts per type, and the seven fusion edge sets between them
//! ([`Fusion::KINDS`]: name and (source, target) node types, in SPEC order), the one table that
//! collation, the named arrays and validation read.

use super::edges::Edges;

/// The four node types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeType {
    /// Actor nodes.
    Actor,
    /// Lane nodes.
    Lane,
    /// Path nodes.
    Path,
    /// Trajectory nodes.
    Traj,
}

/// Node counts of one graph: the index offsets its successor gets in a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NodeCounts {
    /// Actor nodes.
    pub actor: usize,
    /// Lane nodes.
    pub lane: usize,
    /// Path nodes.
    pub path: usize,
    /// Trajectory nodes.
    pub traj: usize,
}

impl NodeCounts {
    /// The count of one node type.
    pub fn get(&self, node: NodeType) -> usize {
        match node {
            NodeType::Actor => self.actor,
            NodeType::Lane => self.lane,
            NodeType::Path => self.path,
            NodeType::Traj => self.traj,
        }
    }
}

/// The fusion edge sets (source -> target), each with `[dx, dy, dist]` features (+ t/H for T2L
/// and T2A), ordered by target then source.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fusion {
    /// lane -> path, 7 m.
    pub l2p: Edges,
    /// path -> owner actor.
    pub p2a: Edges,
    /// actor -> lane, 7 m.
    pub a2l: Edges,
    /// traj -> lane, 7 m.
    pub t2l: Edges,
    /// lane -> actor, 7 m.
    pub l2a: Edges,
    /// actor -> actor, 100 m, no self pairs.
    pub a2a: Edges,
    /// traj -> actor, 100 m.
    pub t2a: Edges,
}

impl Fusion {
    /// Name and (source, target) node types of each edge set, in SPEC order (the order of
    /// [`Fusion::sets`]).
    pub const KINDS: [(&'static str, NodeType, NodeType); 7] = [
        ("l2p", NodeType::Lane, NodeType::Path),
        ("p2a", NodeType::Path, NodeType::Actor),
        ("a2l", NodeType::Actor, NodeType::Lane),
        ("t2l", NodeType::Traj, NodeType::Lane),
        ("l2a", NodeType::Lane, NodeType::Actor),
        ("a2a", NodeType::Actor, NodeType::Actor),
        ("t2a", NodeType::Traj, NodeType::Actor),
    ];

    /// The edge sets in SPEC order.
    pub fn sets(&self) -> [&Edges; 7] {
        [
            &self.l2p, &self.p2a, &self.a2l, &self.t2l, &self.l2a, &self.a2a, &self.t2a,
        ]
    }

    /// The edge sets in SPEC order, moved out.
    pub fn into_sets(self) -> [Edges; 7] {
        [
            self.l2p, self.p2a, self.a2l, self.t2l, self.l2a, self.a2a, self.t2a,
        ]
    }

    /// The inverse of [`Fusion::into_sets`].
    pub fn from_sets(sets: [Edges; 7]) -> Self {
        let [l2p, p2a, a2l, t2l, l2a, a2a, t2a] = sets;
        Fusion {
            l2p,
            p2a,
            a2l,
            t2l,
            l2a,
            a2a,
            t2a,
        }
    }

    /// The edge sets in SPEC order with their names and (source, target) node types.
    pub fn named(&self) -> [(&'static str, &Edges, NodeType, NodeType); 7] {
        let sets = self.sets();
        std::array::from_fn(|k| {
            let (name, src, dst) = Self::KINDS[k];
            (name, sets[k], src, dst)
        })
    }

    /// Features per edge of a fusion edge set: `[dx, dy, dist]`, plus t/H from trajectory nodes.
    pub fn attr_dim(source: NodeType) -> usize {
        if source == NodeType::Traj {
            4
        } else {
            3
        }
    }
}
