//! [`Batch::collate`]: graphs concatenated PyG-style. Node arrays are appended; every edge index
//! and owner index is shifted by the node counts of the graphs before it.

use super::edges::Edges;
use super::fusion_kinds::{Fusion, NodeCounts, NodeType};
use super::scene_graph::{Actors, Batch, Lanes, Paths, SceneGraph, Trajs};

impl Batch {
    /// Concatenates graphs: node arrays are appended and every edge index and owner index is
    /// shifted by the node counts of the graphs before it. Runs on the calling thread.
    pub fn collate(graphs: &[SceneGraph]) -> Batch {
        collate(graphs, false)
    }

    /// [`Batch::collate`] with its five pieces (lane pre, lane suc, lane nodes, fusion edges, the
    /// rest) run as tasks of the current rayon pool. Call it only inside `ThreadPool::install`:
    /// outside, rayon would start its global pool, which does not survive a fork (rayon#708).
    /// [`crate::batch::build_batch`] does; crate-private for that reason.
    pub(crate) fn collate_in_pool(graphs: &[SceneGraph]) -> Batch {
        collate(graphs, true)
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
