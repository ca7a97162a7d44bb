//! One scene from [`Scene`] to [`SceneGraph`]: normalise, crop, sample the cooperative
//! information, build the four graphs and the fusion edges (SPEC sections 1-3).

use rand::Rng;

use super::actors::{actor_arrays, cooperative_futures, futures};
use super::edges::Edges;
use super::fusion::fusion_edges;
use super::lanes::{build_lane_graph, LaneGraph};
use super::paths::build_paths;
use super::scene_graph::{Actors, Lanes, Paths, SceneGraph, Trajs};
use super::trajs::build_trajs;
use crate::coop::sample::{draw, CoopConfig, CoopKind};
use crate::error::{Error, Result};
use crate::frame::{normalize, Normalized};
use crate::map::LaneMap;
use crate::scene::Scene;

/// Builds the graph of `scene` on `map` with cooperative information drawn from `rng` under
/// `config`. The result has passed [`SceneGraph::validate`] (always, in release builds too: it
/// costs under 3 % of the build, BENCHMARKS.md), so it holds no NaN or inf.
///
/// Errors: the map is for another city; `config` is out of range; the scene is malformed or its
/// AOI is not kept ([`crate::Error::InvalidScene`]); a graph invariant fails
/// ([`crate::Error::InvalidGraph`], a bug).
pub fn build_scene_graph(
    scene: &Scene,
    map: &LaneMap,
    config: &CoopConfig,
    rng: &mut impl Rng,
) -> Result<SceneGraph> {
    if scene.city != map.city {
        return Err(Error::CityMismatch {
            scene: scene.name.clone(),
            scene_city: scene.city.0.clone(),
            map_city: map.city.0.clone(),
        });
    }
    let norm = normalize(scene)?;
    let lane_graph = build_lane_graph(map, &norm.frame, &map.crop(&norm.frame));
    let (actors, paths, trajs) = cooperative_parts(scene, &norm, config, rng)?;
    let lanes = lane_arrays(lane_graph);
    let fusion = fusion_edges(&actors, &lanes, &paths, &trajs);
    let graph = SceneGraph {
        name: scene.name.clone(),
        city: scene.city.0.clone(),
        origin: norm.frame.origin,
        rotation: norm.frame.rotation,
        actors,
        lanes,
        paths,
        trajs,
        fusion,
    };
    graph.validate()?;
    Ok(graph)
}

/// Samples the cooperative information of a normalised scene and builds the actor, path and
/// trajectory arrays from it.
pub fn cooperative_parts(
    scene: &Scene,
    norm: &Normalized,
    config: &CoopConfig,
    rng: &mut impl Rng,
) -> Result<(Actors, Paths, Trajs)> {
    let futures = futures(scene, norm);
    let candidates: Vec<bool> = (0..norm.actors.len())
        .map(|a| futures.is_complete(a))
        .collect();
    let coop = draw(&candidates, config, rng)?;
    let q = cooperative_futures(&futures, &coop.kinds, &coop.beta);
    let owners = |kind: CoopKind| {
        let (kinds, q) = (&coop.kinds, &q);
        (0..kinds.len())
            .filter(move |&a| kinds[a] == kind)
            .map(move |a| (a, q[a].as_deref().expect("transmitters have q")))
    };
    let paths = build_paths(owners(CoopKind::Path).map(|(a, q)| (a, futures.of(a)[0], q)));
    let trajs = build_trajs(owners(CoopKind::Trajectory));
    let actors = actor_arrays(scene, norm, &futures, &coop.kinds, &q);
    Ok((actors, paths, trajs))
}

/// The lane graph as edge arrays.
pub fn lane_arrays(g: LaneGraph) -> Lanes {
    Lanes {
        pre: g.pre.iter().map(Edges::from_csr).collect(),
        suc: g.suc.iter().map(Edges::from_csr).collect(),
        left: Edges::from_csr(&g.left),
        right: Edges::from_csr(&g.right),
        ctr: g.ctr,
        vec: g.vec,
        turn: g.turn,
        control: g.control,
        intersect: g.intersect,
    }
}
