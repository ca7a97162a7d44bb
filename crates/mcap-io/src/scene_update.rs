//! The `foxglove.SceneUpdate` of one predicted time step, city frame (`frame_id` `map`): the
//! lanes of the graph's crop as line strips (one per lane centerline), the actors as cubes, the cooperative paths as line strips
//! and trajectory points as spheres, and one line strip per predicted mode with opacity by
//! probability. Entities replace the previous step's (same ids).

use graph_build::SceneGraph;
use infer::Prediction;
use serde_json::{json, Value};

use crate::messages::Time;

/// Actor cube size, metres (length, width, height).
const CAR: [f64; 3] = [4.5, 2.0, 1.6];

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn point(p: [f64; 2]) -> Value {
    json!({"x": p[0], "y": p[1], "z": 0.0})
}

fn identity_pose() -> Value {
    json!({"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

/// A line primitive (`type` 0 strip, 2 list).
fn line(kind: u8, points: Vec<Value>, thickness: f64, c: Value) -> Value {
    json!({
        "type": kind, "pose": identity_pose(), "thickness": thickness, "scale_invariant": false,
        "points": points, "color": c, "colors": [], "indices": []
    })
}

/// The local-frame point `p` of `graph` in the city frame.
fn to_city(graph: &SceneGraph, p: [f32; 2]) -> [f64; 2] {
    graph.local_to_city([p[0] as f64, p[1] as f64])
}

/// The SceneUpdate of `graph` and its prediction at `time`; `lanes` are the centerlines of the
/// graph's lanes, city frame.
pub fn scene_update(
    graph: &SceneGraph,
    pred: &Prediction,
    lanes: &[&[[f64; 2]]],
    time: Time,
) -> Value {
    let entity = |id: &str, fields: Value| {
        let mut e = json!({
            "timestamp": time, "frame_id": "map", "id": id,
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
            "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [],
            "triangles": [], "texts": [], "models": []
        });
        for (k, v) in fields.as_object().expect("an object").iter() {
            e[k] = v.clone();
        }
        e
    };
    let mut entities = Vec::new();
    // Lanes: a line strip per centerline.
    let strips: Vec<Value> = lanes
        .iter()
        .map(|c| {
            let points = c.iter().map(|&p| point(p)).collect();
            line(0, points, 0.3, color(0.6, 0.62, 0.66, 1.0))
        })
        .collect();
    entities.push(entity("lanes", json!({"lines": strips})));
    // Actors: cubes heading along their last displacement; the AOI orange.
    let cubes: Vec<Value> = (0..graph.actors.pos.len())
        .map(|a| {
            let seq = &graph.actors.seq[a * 150..][..150];
            let (dx, dy) = (seq[19] as f64, seq[50 + 19] as f64);
            let heading =
                dy.atan2(dx) + (graph.rotation[0][1] as f64).atan2(graph.rotation[0][0] as f64);
            let c = to_city(graph, graph.actors.pos[a]);
            let (s, w) = ((heading / 2.0).sin(), (heading / 2.0).cos());
            let col = if a == 0 {
                color(0.85, 0.28, 0.06, 1.0)
            } else {
                color(0.42, 0.47, 0.52, 0.9)
            };
            json!({
                "pose": {"position": {"x": c[0], "y": c[1], "z": CAR[2] / 2.0},
                         "orientation": {"x": 0.0, "y": 0.0, "z": s, "w": w}},
                "size": {"x": CAR[0], "y": CAR[1], "z": CAR[2]},
                "color": col
            })
        })
        .collect();
    entities.push(entity("actors", json!({"cubes": cubes})));
    // Cooperative paths (a strip per owner) and trajectory points.
    let mut paths = Vec::new();
    let mut start = 0;
    while start < graph.paths.owner.len() {
        let owner = graph.paths.owner[start];
        let end = start
            + graph.paths.owner[start..]
                .iter()
                .take_while(|&&o| o == owner)
                .count();
        let pts = graph.paths.pos[start..end]
            .iter()
            .map(|&p| point(to_city(graph, p)))
            .collect();
        paths.push(line(0, pts, 0.4, color(0.18, 0.62, 0.27, 1.0)));
        start = end;
    }
    let spheres: Vec<Value> = graph
        .trajs
        .pos
        .iter()
        .map(|&p| {
            let c = to_city(graph, p);
            json!({
                "pose": {"position": {"x": c[0], "y": c[1], "z": 0.3},
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                "size": {"x": 0.8, "y": 0.8, "z": 0.8},
                "color": color(0.61, 0.21, 0.71, 1.0)
            })
        })
        .collect();
    entities.push(entity(
        "cooperative",
        json!({"lines": paths, "spheres": spheres}),
    ));
    // Predicted modes: a strip per actor and mode from the actor's position.
    let n = pred.steps * 2;
    let mut modes = Vec::new();
    for a in 0..pred.actors {
        let probs = pred.actor_probs(a);
        let pmax = probs.iter().copied().fold(f32::MIN, f32::max).max(1e-6) as f64;
        for (m, &p) in probs.iter().enumerate() {
            let traj = &pred.traj_city[(a * pred.modes + m) * n..][..n];
            let mut pts = vec![point(to_city(graph, graph.actors.pos[a]))];
            pts.extend(traj.chunks_exact(2).map(|q| point([q[0], q[1]])));
            let alpha = 0.15 + 0.85 * p as f64 / pmax;
            let c = if a == 0 {
                color(0.11, 0.49, 0.84, alpha)
            } else {
                color(0.3, 0.6, 0.9, alpha * 0.6)
            };
            modes.push(line(0, pts, if a == 0 { 0.35 } else { 0.2 }, c));
        }
    }
    entities.push(entity("predictions", json!({"lines": modes})));
    json!({"deletions": [], "entities": entities})
}
