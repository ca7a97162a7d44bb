//! Actor nodes (SPEC sections 2-3): positions, ground truth, candidates, the cooperative futures
//! and the TCN input.

use super::scene_graph::{Actors, SEQ_CHANNELS};
use crate::coop::retime::retime;
use crate::coop::sample::CoopKind;
use crate::frame::Normalized;
use crate::scene::{ObjectType, Scene, FUTURE_STEPS, HISTORY_STEPS, NOW_STEP, TOTAL_STEPS};

/// Ground truth of the kept actors, local frame, f64 metres (before the f32 storage rounding).
#[derive(Clone, Debug, Default)]
pub struct Futures {
    /// Per actor, `p(0)` (the step-19 position) then `p(1..=H)`: `[A, H + 1]`, zero where absent.
    pub points: Vec<[f64; 2]>,
    /// Per actor and future step 1..=H, whether it is observed: `[A, H]`.
    pub valid: Vec<bool>,
}

impl Futures {
    /// `[p(0), p(1), ..., p(H)]` of actor `a`.
    pub fn of(&self, a: usize) -> &[[f64; 2]] {
        &self.points[a * (FUTURE_STEPS + 1)..(a + 1) * (FUTURE_STEPS + 1)]
    }

    /// Whether actor `a` has all H future steps (a cooperative candidate).
    pub fn is_complete(&self, a: usize) -> bool {
        self.valid[a * FUTURE_STEPS..(a + 1) * FUTURE_STEPS]
            .iter()
            .all(|&v| v)
    }
}

/// The local-frame futures of the kept actors. Test scenes (20 steps) have none observed.
pub fn futures(scene: &Scene, norm: &Normalized) -> Futures {
    let n = norm.actors.len();
    let mut out = Futures {
        points: Vec::with_capacity(n * (FUTURE_STEPS + 1)),
        valid: Vec::with_capacity(n * FUTURE_STEPS),
    };
    for &track in &norm.actors.track {
        let track = track as usize;
        for step in NOW_STEP..NOW_STEP + FUTURE_STEPS + 1 {
            let p = (step < scene.num_steps())
                .then(|| scene.position(track, step))
                .flatten();
            out.points
                .push(p.map_or([0.0; 2], |p| norm.frame.to_local_f64(p)));
            if step > NOW_STEP {
                out.valid.push(p.is_some());
            }
        }
    }
    out
}

/// The re-timed future `q(1..=H)` of every transmitting actor (`None` for the others), local
/// frame, f64 metres.
pub fn cooperative_futures(
    futures: &Futures,
    kinds: &[CoopKind],
    beta: &[f64],
) -> Vec<Option<Vec<[f64; 2]>>> {
    kinds
        .iter()
        .enumerate()
        .map(|(a, &kind)| (kind != CoopKind::None).then(|| retime(futures.of(a), beta[a])))
        .collect()
}

/// The actor arrays. `coop[a]` is actor `a`'s re-timed future; it enters the TCN input only for
/// trajectory actors (SPEC: a path carries no time).
pub fn actor_arrays(
    scene: &Scene,
    norm: &Normalized,
    futures: &Futures,
    kinds: &[CoopKind],
    coop: &[Option<Vec<[f64; 2]>>],
) -> Actors {
    let n = norm.actors.len();
    let mut actors = Actors {
        ids: Vec::with_capacity(n),
        pos: norm.actors.pos_now.clone(),
        seq: vec![0.0; n * SEQ_CHANNELS * TOTAL_STEPS],
        is_aoi: Vec::with_capacity(n),
        kind: kinds.iter().map(|&k| k as u8).collect(),
        gt_future: Vec::with_capacity(n * FUTURE_STEPS),
        gt_valid: futures.valid.clone(),
    };
    let frame = &norm.frame;
    for a in 0..n {
        let track = norm.actors.track[a] as usize;
        actors.ids.push(scene.track_ids[track].0.clone());
        actors
            .is_aoi
            .push(scene.object_types[track] == ObjectType::Agent);
        let fut = futures.of(a);
        for (t, &v) in futures.valid[a * FUTURE_STEPS..(a + 1) * FUTURE_STEPS]
            .iter()
            .enumerate()
        {
            let p = fut[t + 1];
            actors.gt_future.push(if v {
                [p[0] as f32, p[1] as f32]
            } else {
                [0.0; 2]
            });
        }
        // Positions per step (f32, as stored), then differences between present neighbours.
        let mut steps: [Option<[f32; 2]>; TOTAL_STEPS] = [None; TOTAL_STEPS];
        for (step, slot) in steps
            .iter_mut()
            .enumerate()
            .take(HISTORY_STEPS)
            .skip(norm.actors.history_start[a] as usize)
        {
            *slot = scene.position(track, step).map(|p| frame.to_local(p));
        }
        if kinds[a] == CoopKind::Trajectory {
            let q = coop[a]
                .as_ref()
                .expect("trajectory actors have a re-timed future");
            for (t, p) in q.iter().enumerate() {
                steps[HISTORY_STEPS + t] = Some([p[0] as f32, p[1] as f32]);
            }
        }
        let seq =
            &mut actors.seq[a * SEQ_CHANNELS * TOTAL_STEPS..(a + 1) * SEQ_CHANNELS * TOTAL_STEPS];
        for step in 0..TOTAL_STEPS {
            let Some(p) = steps[step] else { continue };
            if let Some(prev) = step.checked_sub(1).and_then(|s| steps[s]) {
                seq[step] = p[0] - prev[0];
                seq[TOTAL_STEPS + step] = p[1] - prev[1];
            }
            seq[2 * TOTAL_STEPS + step] = 1.0;
        }
    }
    actors
}
