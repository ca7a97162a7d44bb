//! Graph construction (SPEC section 3). All positions are local-frame f32 metres.
//!
//! In data-flow order: [`lanes`] (with [`dilate`] and [`left_right`]), [`actors`], [`paths`],
//! [`trajs`], then [`fusion`] (over the [`spatial`] indexes); [`build`] runs them for one scene
//! into a [`scene_graph::SceneGraph`].

pub mod actors;
pub mod arrays;
pub mod build;
pub mod dilate;
pub mod fusion;
pub mod lanes;
pub mod left_right;
pub mod paths;
pub mod scene_graph;
pub mod spatial;
pub mod trajs;

pub use build::build_scene_graph;
pub use scene_graph::{Batch, Edges, SceneGraph};
