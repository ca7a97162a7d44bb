//! The graph of one scene, or of a batch of scenes, as flat arrays named exactly as in
//! `docs/graph-format.md`, with the PyG-style concatenation and the invariant check
//! [`SceneGraph::validate`].
//!
//! Node features are struct-of-arrays `Vec`s; every edge set is an [`Edges`] holding an int64
//! `[2, E]` index (row 0 = source, row 1 = target) and an f32 `[E, D]` feature matrix. The arrays
//! cross to NumPy as they are.

use super::dilate::Csr;
use crate::error::{Error, Result};
use crate::scene::{FUTURE_STEPS, TOTAL_STEPS};

/// Channels of the actor TCN input: dx, dy, valid.
pub const SEQ_CHANNELS: usize = 3;

/// One edge set: int64 `[2, E]` row-major index (sources, then targets) and f32 `[E, attr_dim]`
/// features (`attr_dim = 0` for edges without features).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Edges {
    /// `[2, E]`: `index[..E]` are the sources, `index[E..]` the targets.
    pub index: Vec<i64>,
    /// `[E, attr_dim]` edge features.
    pub attr: Vec<f32>,
    /// Features per edge.
    pub attr_dim: usize,
}

impl Edges {
    /// An empty edge set with `attr_dim` features per edge.
    pub fn empty(attr_dim: usize) -> Self {
        Edges {
            attr_dim,
            ..Edges::default()
        }
    }

    /// From `(source, target)` pairs without features.
    pub fn from_pairs(pairs: &[(u32, u32)]) -> Self {
        let mut index = Vec::with_capacity(2 * pairs.len());
        index.extend(pairs.iter().map(|p| p.0 as i64));
        index.extend(pairs.iter().map(|p| p.1 as i64));
        Edges {
            index,
            ..Edges::default()
        }
    }

    /// From an adjacency whose row `u` lists the nodes `v` it receives from: source `v`,
    /// target `u`, ordered by target then source.
    pub fn from_csr(csr: &Csr) -> Self {
        let e = csr.cols.len();
        let mut index = Vec::with_capacity(2 * e);
        index.extend(csr.cols.iter().map(|&v| v as i64));
        for u in 0..csr.num_nodes() {
            let n = (csr.offsets[u + 1] - csr.offsets[u]) as usize;
            index.extend(std::iter::repeat_n(u as i64, n));
        }
        Edges {
            index,
            ..Edges::default()
        }
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.index.len() / 2
    }

    /// Whether there is no edge.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Source node of each edge.
    pub fn sources(&self) -> &[i64] {
        &self.index[..self.len()]
    }

    /// Target node of each edge.
    pub fn targets(&self) -> &[i64] {
        &self.index[self.len()..]
    }

    /// Concatenates edge sets, adding `(source offset, target offset)` to each part's indices.
    pub fn concat<'a>(parts: impl Iterator<Item = (&'a Edges, i64, i64)> + Clone) -> Edges {
        let total: usize = parts.clone().map(|(e, _, _)| e.len()).sum();
        let attr_dim = parts.clone().next().map_or(0, |(e, _, _)| e.attr_dim);
        let mut out = Edges {
            index: Vec::with_capacity(2 * total),
            attr: Vec::with_capacity(total * attr_dim),
            attr_dim,
        };
        for (e, so, _) in parts.clone() {
            out.index.extend(e.sources().iter().map(|&s| s + so));
        }
        for (e, _, to) in parts {
            out.index.extend(e.targets().iter().map(|&t| t + to));
            out.attr.extend_from_slice(&e.attr);
        }
        out
    }
}

/// Actor nodes: one per kept actor, the AOI first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Actors {
    /// Track id of each actor (the CSV's `TRACK_ID`).
    pub ids: Vec<String>,
    /// Step-19 position, local frame, metres, `[A, 2]`.
    pub pos: Vec<[f32; 2]>,
    /// TCN input `[A, 3, 50]`: dx, dy (metres per step) and valid, per step.
    pub seq: Vec<f32>,
    /// Whether the actor is the AOI (the AGENT), `[A]`.
    pub is_aoi: Vec<bool>,
    /// What the actor transmits: 0 none, 1 path, 2 trajectory, `[A]`.
    pub kind: Vec<u8>,
    /// Ground-truth future steps 20..49, local frame, metres, `[A, 30, 2]` (zero where absent).
    pub gt_future: Vec<[f32; 2]>,
    /// Whether each ground-truth future step is observed, `[A, 30]`.
    pub gt_valid: Vec<bool>,
}

/// Lane nodes (one per centerline segment) and their edges.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lanes {
    /// Segment midpoint, local frame, metres, `[L, 2]`.
    pub ctr: Vec<[f32; 2]>,
    /// Segment vector, metres, `[L, 2]`.
    pub vec: Vec<[f32; 2]>,
    /// Turn one-hot `[left, right]`, `[L, 2]`.
    pub turn: Vec<[f32; 2]>,
    /// Traffic control 0/1, `[L]`.
    pub control: Vec<f32>,
    /// Intersection 0/1, `[L]`.
    pub intersect: Vec<f32>,
    /// pre edges at dilations 1, 2, 4, 8, 16, 32.
    pub pre: Vec<Edges>,
    /// suc edges at dilations 1, 2, 4, 8, 16, 32.
    pub suc: Vec<Edges>,
    /// Left edges (at most one per target node).
    pub left: Edges,
    /// Right edges (at most one per target node).
    pub right: Edges,
}

/// Path nodes: the 2 m points of the transmitted paths.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Paths {
    /// Point, local frame, metres, `[P, 2]`.
    pub pos: Vec<[f32; 2]>,
    /// Next point minus point (last: point minus previous), metres, `[P, 2]`.
    pub vec: Vec<[f32; 2]>,
    /// Actor index of the path's owner, `[P]`.
    pub owner: Vec<i64>,
    /// pre edges at dilations 1, 2, 4, 8.
    pub pre: Vec<Edges>,
    /// suc edges at dilations 1, 2, 4, 8.
    pub suc: Vec<Edges>,
}

/// Trajectory nodes: steps 3, 6, ..., 30 of the transmitted trajectories.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajs {
    /// Re-timed position, local frame, metres, `[T, 2]`.
    pub pos: Vec<[f32; 2]>,
    /// Time feature t/H, `[T]`.
    pub t: Vec<f32>,
    /// Actor index of the owner, `[T]`.
    pub owner: Vec<i64>,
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

/// The graph of one scene (SPEC section 3). All positions are local-frame f32 metres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneGraph {
    /// Scene name (the CSV stem).
    pub name: String,
    /// City code of the scene.
    pub city: String,
    /// The frame's origin, city frame, metres (f32).
    pub origin: [f32; 2],
    /// The frame's rotation `R` (local = R (city - origin)), row-major.
    pub rotation: [[f32; 2]; 2],
    /// Actor nodes.
    pub actors: Actors,
    /// Lane nodes and edges.
    pub lanes: Lanes,
    /// Path nodes and edges.
    pub paths: Paths,
    /// Trajectory nodes.
    pub trajs: Trajs,
    /// Fusion edges.
    pub fusion: Fusion,
}

impl SceneGraph {
    /// Node counts.
    pub fn counts(&self) -> NodeCounts {
        NodeCounts {
            actor: self.actors.pos.len(),
            lane: self.lanes.ctr.len(),
            path: self.paths.pos.len(),
            traj: self.trajs.pos.len(),
        }
    }

    /// Checks the invariants of `docs/graph-format.md`: array lengths agree with the node
    /// counts, every edge index is in bounds for its node types, features are finite, the AOI is
    /// actor 0, owners own what they should.
    pub fn validate(&self) -> Result<()> {
        validate_parts(
            &self.name,
            &self.actors,
            &self.lanes,
            &self.paths,
            &self.trajs,
            &self.fusion,
        )?;
        let fail = |array: &str, detail: String| invalid(&self.name, array, detail);
        if self.actors.pos.is_empty() || !self.actors.is_aoi[0] {
            return Err(fail("actor_is_aoi", "actor 0 must be the AOI".into()));
        }
        if self.actors.is_aoi.iter().filter(|&&a| a).count() != 1 {
            return Err(fail("actor_is_aoi", "exactly one AOI per scene".into()));
        }
        if !self
            .origin
            .iter()
            .chain(self.rotation.as_flattened())
            .all(|v| v.is_finite())
        {
            return Err(fail("origin", "frame is not finite".into()));
        }
        Ok(())
    }
}

/// A batch: graphs concatenated with PyG-style offsets. `*_ptr[b]..*_ptr[b + 1]` are graph `b`'s
/// nodes of that type.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Scene name per graph.
    pub names: Vec<String>,
    /// City per graph.
    pub cities: Vec<String>,
    /// Frame origin per graph, `[B, 2]`.
    pub origin: Vec<[f32; 2]>,
    /// Frame rotation per graph, `[B, 2, 2]`.
    pub rotation: Vec<[[f32; 2]; 2]>,
    /// Actor nodes of all graphs.
    pub actors: Actors,
    /// Lane nodes of all graphs.
    pub lanes: Lanes,
    /// Path nodes of all graphs.
    pub paths: Paths,
    /// Trajectory nodes of all graphs.
    pub trajs: Trajs,
    /// Fusion edges of all graphs.
    pub fusion: Fusion,
    /// `[B + 1]` actor offsets.
    pub actor_ptr: Vec<i64>,
    /// `[B + 1]` lane offsets.
    pub lane_ptr: Vec<i64>,
    /// `[B + 1]` path offsets.
    pub path_ptr: Vec<i64>,
    /// `[B + 1]` trajectory offsets.
    pub traj_ptr: Vec<i64>,
}

impl Batch {
    /// Concatenates graphs: node arrays are appended and every edge index and owner index is
    /// shifted by the node counts of the graphs before it. Runs on the calling thread.
    pub fn collate(graphs: &[SceneGraph]) -> Batch {
        collate(graphs, false)
    }

    /// [`Batch::collate`] with the lane arrays concatenated on a second thread of the current
    /// rayon pool. Call it only inside `ThreadPool::install` (outside, rayon would start its
    /// global pool); [`crate::batch::build_batch`] does.
    pub fn collate_in_pool(graphs: &[SceneGraph]) -> Batch {
        collate(graphs, true)
    }

    /// Number of graphs.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the batch holds no graph.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Checks the invariants of every array (as [`SceneGraph::validate`], over the batch), and
    /// that every edge stays inside one graph.
    pub fn validate(&self) -> Result<()> {
        validate_parts(
            "batch",
            &self.actors,
            &self.lanes,
            &self.paths,
            &self.trajs,
            &self.fusion,
        )?;
        let b = self.len();
        for (name, ptr, n) in [
            ("actor_ptr", &self.actor_ptr, self.actors.pos.len()),
            ("lane_ptr", &self.lane_ptr, self.lanes.ctr.len()),
            ("path_ptr", &self.path_ptr, self.paths.pos.len()),
            ("traj_ptr", &self.traj_ptr, self.trajs.pos.len()),
        ] {
            if ptr.len() != b + 1
                || ptr[0] != 0
                || ptr[b] as usize != n
                || ptr.windows(2).any(|w| w[0] > w[1])
            {
                return Err(invalid(
                    "batch",
                    name,
                    format!("not the offsets of {b} graphs over {n} nodes"),
                ));
            }
        }
        let graph_of = |ptr: &[i64], i: i64| ptr.partition_point(|&p| p <= i) - 1;
        let check = |name: &str, e: &Edges, sp: &[i64], tp: &[i64]| {
            for (&s, &t) in e.sources().iter().zip(e.targets()) {
                if graph_of(sp, s) != graph_of(tp, t) {
                    return Err(invalid(
                        "batch",
                        name,
                        format!("edge {s} -> {t} joins two graphs"),
                    ));
                }
            }
            Ok(())
        };
        let (a, l, p, t) = (
            &self.actor_ptr[..],
            &self.lane_ptr[..],
            &self.path_ptr[..],
            &self.traj_ptr[..],
        );
        for e in self
            .lanes
            .pre
            .iter()
            .chain(&self.lanes.suc)
            .chain([&self.lanes.left, &self.lanes.right])
        {
            check("lane edges", e, l, l)?;
        }
        for e in self.paths.pre.iter().chain(&self.paths.suc) {
            check("path edges", e, p, p)?;
        }
        let ptr_of = |n: NodeType| match n {
            NodeType::Actor => a,
            NodeType::Lane => l,
            NodeType::Path => p,
            NodeType::Traj => t,
        };
        for (name, e, src, dst) in self.fusion.named() {
            check(&format!("edge_{name}"), e, ptr_of(src), ptr_of(dst))?;
        }
        Ok(())
    }
}

fn collate(graphs: &[SceneGraph], parallel: bool) -> Batch {
    let mut ptr = vec![NodeCounts::default()];
    for g in graphs {
        let (last, c) = (ptr[ptr.len() - 1], g.counts());
        ptr.push(NodeCounts {
            actor: last.actor + c.actor,
            lane: last.lane + c.lane,
            path: last.path + c.path,
            traj: last.traj + c.traj,
        });
    }
    let ptr = &ptr;
    use NodeType::{Actor, Lane, Path};
    // One edge set of every graph, shifted by the source and target node type's offsets.
    let cat = move |f: &dyn Fn(&SceneGraph) -> &Edges, src: NodeType, dst: NodeType| {
        Edges::concat(
            graphs
                .iter()
                .zip(ptr.iter())
                .map(|(g, o)| (f(g), o.get(src) as i64, o.get(dst) as i64)),
        )
    };
    let levels = move |f: &dyn Fn(&SceneGraph) -> &[Edges], o: NodeType| {
        let n = graphs.first().map_or(0, |g| f(g).len());
        (0..n).map(|k| cat(&|g| &f(g)[k], o, o)).collect::<Vec<_>>()
    };
    let shifted = move |f: &dyn Fn(&SceneGraph) -> &[i64], o: NodeType| {
        let mut out = Vec::new();
        for (g, c) in graphs.iter().zip(ptr.iter()) {
            out.extend(f(g).iter().map(|&v| v + c.get(o) as i64));
        }
        out
    };
    macro_rules! gather {
        ($($field:ident).+) => {
            graphs.iter().flat_map(|g| g.$($field).+.iter().cloned()).collect()
        };
    }
    let pre = move || levels(&|g| &g.lanes.pre, Lane);
    let suc = move || levels(&|g| &g.lanes.suc, Lane);
    let lane_nodes = move || Lanes {
        ctr: gather!(lanes.ctr),
        vec: gather!(lanes.vec),
        turn: gather!(lanes.turn),
        control: gather!(lanes.control),
        intersect: gather!(lanes.intersect),
        pre: Vec::new(),
        suc: Vec::new(),
        left: cat(&|g| &g.lanes.left, Lane, Lane),
        right: cat(&|g| &g.lanes.right, Lane, Lane),
    };
    let fusion = move || {
        Fusion::from_sets(std::array::from_fn(|k| {
            let (_, src, dst) = Fusion::KINDS[k];
            cat(&|g| g.fusion.sets()[k], src, dst)
        }))
    };
    let rest = move || Batch {
        names: graphs.iter().map(|g| g.name.clone()).collect(),
        cities: graphs.iter().map(|g| g.city.clone()).collect(),
        origin: graphs.iter().map(|g| g.origin).collect(),
        rotation: graphs.iter().map(|g| g.rotation).collect(),
        actors: Actors {
            ids: gather!(actors.ids),
            pos: gather!(actors.pos),
            seq: gather!(actors.seq),
            is_aoi: gather!(actors.is_aoi),
            kind: gather!(actors.kind),
            gt_future: gather!(actors.gt_future),
            gt_valid: gather!(actors.gt_valid),
        },
        lanes: Lanes::default(),
        paths: Paths {
            pos: gather!(paths.pos),
            vec: gather!(paths.vec),
            owner: shifted(&|g| &g.paths.owner, Actor),
            pre: levels(&|g| &g.paths.pre, Path),
            suc: levels(&|g| &g.paths.suc, Path),
        },
        trajs: Trajs {
            pos: gather!(trajs.pos),
            t: gather!(trajs.t),
            owner: shifted(&|g| &g.trajs.owner, Actor),
        },
        fusion: Fusion::default(),
        actor_ptr: ptr.iter().map(|c| c.get(Actor) as i64).collect(),
        lane_ptr: ptr.iter().map(|c| c.get(Lane) as i64).collect(),
        path_ptr: ptr.iter().map(|c| c.get(Path) as i64).collect(),
        traj_ptr: ptr.iter().map(|c| c.get(NodeType::Traj) as i64).collect(),
    };
    // Five pieces of similar size; in a pool, work stealing spreads them over the threads.
    let ((pre, suc), (lanes, (fusion, mut batch))) = if parallel {
        rayon::join(
            || rayon::join(pre, suc),
            || rayon::join(lane_nodes, || rayon::join(fusion, rest)),
        )
    } else {
        ((pre(), suc()), (lane_nodes(), (fusion(), rest())))
    };
    batch.lanes = Lanes { pre, suc, ..lanes };
    batch.fusion = fusion;
    batch
}

fn invalid(scene: &str, array: &str, detail: String) -> Error {
    Error::InvalidGraph {
        scene: scene.to_string(),
        array: array.to_string(),
        detail,
    }
}

/// Shapes, bounds and finiteness shared by a graph and a batch.
fn validate_parts(
    scene: &str,
    actors: &Actors,
    lanes: &Lanes,
    paths: &Paths,
    trajs: &Trajs,
    fusion: &Fusion,
) -> Result<()> {
    let fail = |array: &str, detail: String| Err(invalid(scene, array, detail));
    let (na, nl, np, nt) = (
        actors.pos.len(),
        lanes.ctr.len(),
        paths.pos.len(),
        trajs.pos.len(),
    );
    let lengths: [(&str, usize, usize); 16] = [
        ("actor_ids", actors.ids.len(), na),
        (
            "actor_seq",
            actors.seq.len(),
            na * SEQ_CHANNELS * TOTAL_STEPS,
        ),
        ("actor_is_aoi", actors.is_aoi.len(), na),
        ("actor_kind", actors.kind.len(), na),
        ("gt_future", actors.gt_future.len(), na * FUTURE_STEPS),
        ("gt_valid", actors.gt_valid.len(), na * FUTURE_STEPS),
        ("lane_vec", lanes.vec.len(), nl),
        ("lane_turn", lanes.turn.len(), nl),
        ("lane_control", lanes.control.len(), nl),
        ("lane_intersect", lanes.intersect.len(), nl),
        ("path_vec", paths.vec.len(), np),
        ("path_owner", paths.owner.len(), np),
        ("traj_t", trajs.t.len(), nt),
        ("traj_owner", trajs.owner.len(), nt),
        ("lane_pre*", lanes.pre.len(), lanes.suc.len()),
        ("path_pre*", paths.pre.len(), paths.suc.len()),
    ];
    for (name, got, want) in lengths {
        if got != want {
            return fail(name, format!("length {got}, expected {want}"));
        }
    }
    let finite2 = |v: &[[f32; 2]]| v.as_flattened().iter().all(|x| x.is_finite());
    for (name, v) in [
        ("actor_pos", &actors.pos),
        ("gt_future", &actors.gt_future),
        ("lane_ctr", &lanes.ctr),
        ("lane_vec", &lanes.vec),
        ("path_pos", &paths.pos),
        ("path_vec", &paths.vec),
        ("traj_pos", &trajs.pos),
    ] {
        if !finite2(v) {
            return fail(name, "holds a non-finite value".into());
        }
    }
    if !actors.seq.iter().all(|x| x.is_finite()) {
        return fail("actor_seq", "holds a non-finite value".into());
    }
    if let Some(k) = actors.kind.iter().find(|&&k| k > 2) {
        return fail("actor_kind", format!("value {k} is not 0, 1 or 2"));
    }
    for (name, owners) in [("path_owner", &paths.owner), ("traj_owner", &trajs.owner)] {
        if let Some(o) = owners.iter().find(|&&o| o < 0 || o as usize >= na) {
            return fail(name, format!("owner {o} is not one of {na} actors"));
        }
    }
    let mut edge_sets: Vec<(String, &Edges, usize, usize, usize)> = Vec::new();
    for (k, e) in lanes.pre.iter().enumerate() {
        edge_sets.push((format!("lane_pre{k}"), e, nl, nl, 0));
    }
    for (k, e) in lanes.suc.iter().enumerate() {
        edge_sets.push((format!("lane_suc{k}"), e, nl, nl, 0));
    }
    edge_sets.push(("lane_left".into(), &lanes.left, nl, nl, 0));
    edge_sets.push(("lane_right".into(), &lanes.right, nl, nl, 0));
    for (k, e) in paths.pre.iter().enumerate() {
        edge_sets.push((format!("path_pre{k}"), e, np, np, 0));
    }
    for (k, e) in paths.suc.iter().enumerate() {
        edge_sets.push((format!("path_suc{k}"), e, np, np, 0));
    }
    let counts = NodeCounts {
        actor: na,
        lane: nl,
        path: np,
        traj: nt,
    };
    for (name, e, src, dst) in fusion.named() {
        edge_sets.push((
            format!("edge_{name}"),
            e,
            counts.get(src),
            counts.get(dst),
            Fusion::attr_dim(src),
        ));
    }
    for (name, e, ns, nt_, dim) in edge_sets {
        if e.index.len() % 2 != 0 || e.attr_dim != dim || e.attr.len() != e.len() * dim {
            return fail(
                &name,
                format!(
                    "shape: index {} values, attr {} x {}",
                    e.index.len(),
                    e.attr.len(),
                    e.attr_dim
                ),
            );
        }
        if let Some(s) = e.sources().iter().find(|&&s| s < 0 || s as usize >= ns) {
            return fail(&name, format!("source {s} out of bounds ({ns} nodes)"));
        }
        if let Some(t) = e.targets().iter().find(|&&t| t < 0 || t as usize >= nt_) {
            return fail(&name, format!("target {t} out of bounds ({nt_} nodes)"));
        }
        if !e.attr.iter().all(|x| x.is_finite()) {
            return fail(&name, "holds a non-finite feature".into());
        }
    }
    Ok(())
}
