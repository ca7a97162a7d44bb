//! Graph construction (SPEC section 3). All positions are local-frame f32 metres.
//!
//! In data-flow order: [`lanes`] (with [`dilate`] and [`left_right`]), [`actors`], [`paths`],
//! [`trajs`], then [`fusion`] (over the [`spatial`] indexes); [`build`] runs them for one scene
//! into a [`SceneGraph`].
//!
//! The graph types: [`edges`] (one edge set), [`fusion_kinds`] (node types and the fusion edge
//! sets between them), [`scene_graph`] (node structs, [`SceneGraph`], [`Batch`]); [`collate`]
//! concatenates graphs into a [`Batch`] and [`split`] cuts it back, [`validate`] checks either against
//! `docs/graph-format.md`, and [`arrays`] names their arrays.

pub mod actors;
pub mod arrays;
pub mod build;
pub mod collate;
pub mod dilate;
pub mod edges;
pub mod fusion;
pub mod fusion_kinds;
pub mod lanes;
pub mod left_right;
pub mod paths;
pub mod scene_graph;
pub mod spatial;
pub mod split;
pub mod trajs;
pub mod validate;

pub use build::build_scene_graph;
pub use edges::Edges;
pub use scene_graph::{Batch, SceneGraph};
