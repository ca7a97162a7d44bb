//! [`Prediction`]: the head's output per actor, as trajectories in the local and the city frame
//! and mode probabilities (SPEC 4.6).

use graph_build::SceneGraph;

use crate::error::{Error, Result};

/// The predictions for every actor of one scene (actor order of the graph, the AOI first).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Actors A.
    pub actors: usize,
    /// Modes M per actor.
    pub modes: usize,
    /// Predicted steps H (10 Hz, 0.1 s to 3.0 s ahead).
    pub steps: usize,
    /// `[A, M, H, 2]` positions, local frame, metres: the head's offsets plus the actor's
    /// step-19 position.
    pub traj: Vec<f32>,
    /// `[A, M, H, 2]` the same positions in the city frame, metres (f64).
    pub traj_city: Vec<f64>,
    /// `[A, M]` mode logits.
    pub logits: Vec<f32>,
    /// `[A, M]` mode probabilities (softmax of the logits; each row sums to 1).
    pub probs: Vec<f32>,
}

impl Prediction {
    /// From the head's output `[A, M * H * 2 + M]` for the actors of `graph`.
    pub(crate) fn from_head(
        graph: &SceneGraph,
        head: &[f32],
        modes: usize,
        steps: usize,
    ) -> Result<Self> {
        let actors = graph.actors.pos.len();
        let width = modes * steps * 2 + modes;
        debug_assert_eq!(head.len(), actors * width);
        let mut traj = Vec::with_capacity(actors * modes * steps * 2);
        let mut logits = Vec::with_capacity(actors * modes);
        let mut probs = Vec::with_capacity(actors * modes);
        for (row, pos) in head.chunks_exact(width).zip(&graph.actors.pos) {
            let (offsets, lg) = row.split_at(modes * steps * 2);
            for xy in offsets.chunks_exact(2) {
                traj.push(xy[0] + pos[0]);
                traj.push(xy[1] + pos[1]);
            }
            let max = lg.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let first = probs.len();
            probs.extend(lg.iter().map(|&v| (v - max).exp()));
            let sum: f32 = probs[first..].iter().sum();
            probs[first..].iter_mut().for_each(|p| *p /= sum);
            logits.extend_from_slice(lg);
        }
        if let Some(i) = traj.iter().chain(&probs).position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "weights",
                format!(
                    "the network's output is not finite (value {i} of scene {}); the weights \
                     or the inputs are out of range",
                    graph.name
                ),
            ));
        }
        let traj_city = traj
            .chunks_exact(2)
            .flat_map(|p| graph.local_to_city([p[0] as f64, p[1] as f64]))
            .collect();
        Ok(Prediction {
            actors,
            modes,
            steps,
            traj,
            traj_city,
            logits,
            probs,
        })
    }

    /// Actor `a`'s `[M, H, 2]` local-frame trajectories.
    pub fn actor_traj(&self, a: usize) -> &[f32] {
        let n = self.modes * self.steps * 2;
        &self.traj[a * n..][..n]
    }

    /// Actor `a`'s `[M]` probabilities.
    pub fn actor_probs(&self, a: usize) -> &[f32] {
        &self.probs[a * self.modes..][..self.modes]
    }
}
