//! The graph as named arrays, exactly as `docs/graph-format.md` lists them: the one place where
//! array names, shapes and dtypes are decided. The .npz writer and the Python bindings both read
//! graphs through [`SceneGraph::arrays`] and [`Batch::arrays`].

use super::scene_graph::{
    Actors, Batch, Edges, Fusion, Lanes, Paths, SceneGraph, Trajs, SEQ_CHANNELS,
};
use crate::scene::{FUTURE_STEPS, TOTAL_STEPS};

/// Borrowed array data with its element type.
#[derive(Clone, Copy, Debug)]
pub enum Data<'a> {
    /// float32.
    F32(&'a [f32]),
    /// int64.
    I64(&'a [i64]),
    /// uint8.
    U8(&'a [u8]),
    /// bool.
    Bool(&'a [bool]),
    /// Unicode strings (NumPy `<U`).
    Str(&'a [String]),
}

/// One named array: C-order data and its shape.
#[derive(Clone, Debug)]
pub struct Array<'a> {
    /// Name as in `docs/graph-format.md`.
    pub name: String,
    /// Shape (C order).
    pub shape: Vec<usize>,
    /// The elements.
    pub data: Data<'a>,
}

fn arr<'a>(name: impl Into<String>, shape: Vec<usize>, data: Data<'a>) -> Array<'a> {
    Array {
        name: name.into(),
        shape,
        data,
    }
}

fn xy<'a>(name: impl Into<String>, v: &'a [[f32; 2]]) -> Array<'a> {
    arr(name, vec![v.len(), 2], Data::F32(v.as_flattened()))
}

fn edges<'a>(out: &mut Vec<Array<'a>>, name: String, e: &'a Edges) {
    out.push(arr(name.clone(), vec![2, e.len()], Data::I64(&e.index)));
    if e.attr_dim > 0 {
        out.push(arr(
            format!("{name}_attr"),
            vec![e.len(), e.attr_dim],
            Data::F32(&e.attr),
        ));
    }
}

/// The node and edge arrays shared by a graph and a batch.
fn parts<'a>(
    out: &mut Vec<Array<'a>>,
    a: &'a Actors,
    l: &'a Lanes,
    p: &'a Paths,
    t: &'a Trajs,
    f: &'a Fusion,
) {
    let na = a.pos.len();
    out.push(arr("actor_ids", vec![na], Data::Str(&a.ids)));
    out.push(xy("actor_pos", &a.pos));
    out.push(arr(
        "actor_seq",
        vec![na, SEQ_CHANNELS, TOTAL_STEPS],
        Data::F32(&a.seq),
    ));
    out.push(arr("actor_is_aoi", vec![na], Data::Bool(&a.is_aoi)));
    out.push(arr("actor_kind", vec![na], Data::U8(&a.kind)));
    out.push(xy("lane_ctr", &l.ctr));
    out.push(xy("lane_vec", &l.vec));
    out.push(xy("lane_turn", &l.turn));
    out.push(arr(
        "lane_control",
        vec![l.control.len()],
        Data::F32(&l.control),
    ));
    out.push(arr(
        "lane_intersect",
        vec![l.intersect.len()],
        Data::F32(&l.intersect),
    ));
    for (k, e) in l.pre.iter().enumerate() {
        edges(out, format!("lane_pre{k}"), e);
    }
    for (k, e) in l.suc.iter().enumerate() {
        edges(out, format!("lane_suc{k}"), e);
    }
    edges(out, "lane_left".into(), &l.left);
    edges(out, "lane_right".into(), &l.right);
    out.push(xy("path_pos", &p.pos));
    out.push(xy("path_vec", &p.vec));
    out.push(arr("path_owner", vec![p.owner.len()], Data::I64(&p.owner)));
    for (k, e) in p.pre.iter().enumerate() {
        edges(out, format!("path_pre{k}"), e);
    }
    for (k, e) in p.suc.iter().enumerate() {
        edges(out, format!("path_suc{k}"), e);
    }
    out.push(xy("traj_pos", &t.pos));
    out.push(arr("traj_t", vec![t.t.len()], Data::F32(&t.t)));
    out.push(arr("traj_owner", vec![t.owner.len()], Data::I64(&t.owner)));
    for (name, e, _, _) in f.named() {
        edges(out, format!("edge_{name}"), e);
    }
    out.push(arr(
        "gt_future",
        vec![na, FUTURE_STEPS, 2],
        Data::F32(a.gt_future.as_flattened()),
    ));
    out.push(arr(
        "gt_valid",
        vec![na, FUTURE_STEPS],
        Data::Bool(&a.gt_valid),
    ));
}

impl SceneGraph {
    /// Every array of the graph, named and shaped as in `docs/graph-format.md`.
    pub fn arrays(&self) -> Vec<Array<'_>> {
        let mut out = vec![
            arr("origin", vec![2], Data::F32(&self.origin)),
            arr(
                "rotation",
                vec![2, 2],
                Data::F32(self.rotation.as_flattened()),
            ),
        ];
        parts(
            &mut out,
            &self.actors,
            &self.lanes,
            &self.paths,
            &self.trajs,
            &self.fusion,
        );
        out
    }
}

impl Batch {
    /// Every array of the batch: the graph arrays with a leading batch axis on `origin` and
    /// `rotation`, plus `scene_names` and the `*_ptr` offsets.
    pub fn arrays(&self) -> Vec<Array<'_>> {
        let b = self.len();
        let mut out = vec![
            arr("scene_names", vec![b], Data::Str(&self.names)),
            xy("origin", &self.origin),
            arr(
                "rotation",
                vec![b, 2, 2],
                Data::F32(self.rotation.as_flattened().as_flattened()),
            ),
        ];
        parts(
            &mut out,
            &self.actors,
            &self.lanes,
            &self.paths,
            &self.trajs,
            &self.fusion,
        );
        for (name, ptr) in [
            ("actor_ptr", &self.actor_ptr),
            ("lane_ptr", &self.lane_ptr),
            ("path_ptr", &self.path_ptr),
            ("traj_ptr", &self.traj_ptr),
        ] {
            out.push(arr(name, vec![b + 1], Data::I64(ptr)));
        }
        out
    }
}
