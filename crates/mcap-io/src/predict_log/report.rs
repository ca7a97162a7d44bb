//! What a pass reports: the steps it predicted and those it did not, by reason, and the
//! cooperative messages a step left out.

use std::path::PathBuf;

use graph_build::SceneGraph;

use crate::messages::Time;
#[cfg(doc)]
use crate::schemas::PREDICTIONS_TOPIC;

/// Steps (tracked-objects messages) a pass did not predict, by reason. With
/// [`PredictReport::predictions`] they add up to the log's steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NotPredicted {
    /// Fewer than 20 steps (2 s) of history since the log's first step.
    pub log_start: usize,
    /// Fewer than 20 steps of history since a gap of more than 0.15 s between two steps.
    pub after_gap: usize,
    /// Fewer than 20 steps of history since a step at or before the previous step's time (the
    /// log's time went back).
    pub after_time_back: usize,
    /// 2 s of history, but no AGENT at the step to centre the graph on.
    pub no_agent: usize,
}

impl NotPredicted {
    /// Steps not predicted, all reasons.
    pub fn total(&self) -> usize {
        self.history() + self.no_agent
    }

    /// Steps not predicted for lack of 2 s of history.
    pub fn history(&self) -> usize {
        self.log_start + self.after_gap + self.after_time_back
    }
}

/// Cooperative messages sent within 0.15 s before a predicted step that its graph leaves out,
/// by reason: one per message and step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CoopLeftOut {
    /// The sender is not a kept actor of the step's scene (not observed at the step, or beyond
    /// 100 m of the AGENT): a vehicle that left, or one too far to be in the graph.
    pub sender_not_kept: usize,
    /// A trajectory that, its times re-based to the step, no longer reaches the 3 s horizon.
    pub trajectory_too_short: usize,
}

impl CoopLeftOut {
    /// Messages left out, all reasons.
    pub fn total(&self) -> usize {
        self.sender_not_kept + self.trajectory_too_short
    }
}

/// What [`super::predict_log`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PredictReport {
    /// The output log.
    pub path: PathBuf,
    /// Steps predicted.
    pub predictions: usize,
    /// Input messages read.
    pub messages: usize,
    /// Steps not predicted, by reason.
    pub not_predicted: NotPredicted,
    /// Cooperative messages left out of a predicted step's graph, by reason.
    pub coop_left_out: CoopLeftOut,
    /// One line per unknown topic (skipped: copied, not read).
    pub warnings: Vec<String>,
}

/// The predictions of one step, as written on [`PREDICTIONS_TOPIC`].
#[derive(Debug, Clone, PartialEq)]
pub struct StepPrediction {
    /// The step's time.
    pub time: Time,
    /// The AOI's track id.
    pub aoi: String,
    /// The step's graph (the actors' ids, in prediction order, are `graph.actors.ids`).
    pub graph: SceneGraph,
    /// The engine's prediction.
    pub prediction: infer::Prediction,
}
