//! The AOI errors of SPEC section 7 (Argoverse 1 definitions) for one scene's prediction: over
//! the K most probable modes, minFDE is the smallest final-step error, minADE the mean error of
//! that same mode, a miss is minFDE > 2 m, brier-minFDE = minFDE + (1 - p)^2 with p that mode's
//! probability renormalised over the K modes. The same definitions as `cooptraj.metrics`.

use graph_build::SceneGraph;

use crate::prediction::Prediction;

/// A prediction misses when its minFDE exceeds this, metres.
pub const MISS_THRESHOLD_M: f64 = 2.0;

/// One scene's AOI errors at one K, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AoiErrors {
    /// The K of "K most probable modes".
    pub k: usize,
    /// minADE.
    pub ade: f64,
    /// minFDE.
    pub fde: f64,
    /// Whether minFDE > 2 m.
    pub miss: bool,
    /// brier-minFDE.
    pub brier_fde: f64,
    /// The mode (index into the prediction's modes) that gave minFDE.
    pub mode: usize,
}

/// The errors of the AOI (actor 0) over its `k` most probable modes (ties: the lower mode
/// index first), or `None` when its 30 future steps are not all observed (a test scene) or
/// `k` is not in `1..=M`.
pub fn aoi_errors(pred: &Prediction, graph: &SceneGraph, k: usize) -> Option<AoiErrors> {
    let h = pred.steps;
    if k == 0 || k > pred.modes || pred.actors == 0 || !graph.actors.is_aoi[0] {
        return None;
    }
    if !graph.actors.gt_valid[..h].iter().all(|&v| v) {
        return None;
    }
    let gt = &graph.actors.gt_future[..h];
    let probs = pred.actor_probs(0);
    let mut order: Vec<usize> = (0..pred.modes).collect();
    order.sort_by(|&a, &b| probs[b].total_cmp(&probs[a]).then(a.cmp(&b)));
    let kept = &order[..k];
    let traj = pred.actor_traj(0);
    let error = |m: usize, t: usize| {
        let p = &traj[(m * h + t) * 2..][..2];
        ((p[0] - gt[t][0]) as f64).hypot((p[1] - gt[t][1]) as f64)
    };
    let (mode, fde) =
        kept.iter()
            .map(|&m| (m, error(m, h - 1)))
            .fold((usize::MAX, f64::INFINITY), |best, c| {
                if c.1 < best.1 {
                    c
                } else {
                    best
                }
            });
    let ade = (0..h).map(|t| error(mode, t)).sum::<f64>() / h as f64;
    let total: f64 = kept.iter().map(|&m| probs[m] as f64).sum();
    let p = probs[mode] as f64 / total;
    Some(AoiErrors {
        k,
        ade,
        fde,
        miss: fde > MISS_THRESHOLD_M,
        brier_fde: fde + (1.0 - p).powi(2),
        mode,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-actor graph whose AOI's future is x = 1..=30 m along the x axis.
    fn graph() -> SceneGraph {
        let mut g = SceneGraph::default();
        g.actors.pos = vec![[0.0, 0.0]];
        g.actors.is_aoi = vec![true];
        g.actors.gt_valid = vec![true; 30];
        g.actors.gt_future = (1..=30).map(|t| [t as f32, 0.0]).collect();
        g
    }

    /// Mode m is the truth shifted by `offsets[m]` metres in y, with probability `probs[m]`.
    fn prediction(offsets: &[f32], probs: &[f32]) -> Prediction {
        let traj = offsets
            .iter()
            .flat_map(|&dy| (1..=30).flat_map(move |t| [t as f32, dy]))
            .collect();
        Prediction {
            actors: 1,
            modes: offsets.len(),
            steps: 30,
            traj,
            traj_city: vec![],
            logits: vec![0.0; offsets.len()],
            probs: probs.to_vec(),
        }
    }

    #[test]
    fn hand_computed_errors() {
        let p = prediction(&[3.0, 0.5, 1.0], &[0.5, 0.2, 0.3]);
        let g = graph();
        // K = 1: the most probable mode (0), 3 m off at every step.
        let e1 = aoi_errors(&p, &g, 1).unwrap();
        assert_eq!((e1.mode, e1.ade, e1.fde, e1.miss), (0, 3.0, 3.0, true));
        assert!((e1.brier_fde - 3.0).abs() < 1e-12); // p renormalised over one mode = 1
                                                     // K = 3: mode 1 (0.5 m) wins; p = 0.2 / 1.0.
        let e3 = aoi_errors(&p, &g, 3).unwrap();
        assert_eq!((e3.mode, e3.ade, e3.fde, e3.miss), (1, 0.5, 0.5, false));
        assert!((e3.brier_fde - (0.5 + 0.8f64.powi(2))).abs() < 1e-6);
        // K = 2 keeps modes 0 and 2: mode 2 (1 m), p = 0.3 / 0.8.
        let e2 = aoi_errors(&p, &g, 2).unwrap();
        assert_eq!(e2.mode, 2);
        assert!((e2.brier_fde - (1.0 + (1.0 - 0.375f64).powi(2))).abs() < 1e-6);
        assert!(aoi_errors(&p, &g, 4).is_none() && aoi_errors(&p, &g, 0).is_none());
        let mut test_scene = g.clone();
        test_scene.actors.gt_valid[29] = false;
        assert!(aoi_errors(&p, &test_scene, 1).is_none());
    }

    /// The same exact tie as `cooptraj`'s `test_exact_ties_break_by_the_lower_mode_index`
    /// (crates/py/tests/nn/test_metrics.py): probabilities tied keep the lower mode index
    /// first, final errors tied the earlier kept mode. Hand-computed.
    #[test]
    fn exact_ties_break_like_python() {
        let p = prediction(
            &[2.0, 1.0, 3.0, 1.0, 4.0, 5.0],
            &[0.1, 0.2, 0.2, 0.2, 0.2, 0.1],
        );
        let g = graph();
        for (k, mode, p_kept) in [(1, 1, 1.0), (2, 1, 0.5), (3, 1, 1.0 / 3.0), (6, 1, 0.2)] {
            let e = aoi_errors(&p, &g, k).unwrap();
            assert_eq!((e.mode, e.fde, e.ade), (mode, 1.0, 1.0), "K = {k}");
            let want = 1.0 + (1.0 - p_kept) * (1.0 - p_kept);
            assert!((e.brier_fde - want).abs() < 1e-6, "K = {k}: {e:?}");
        }
    }
}
