//! Cooperative sampling (SPEC section 2): which actors transmit a path or a trajectory, and
//! their beta, drawn from the sample's own generator ([`crate::seeding::sample_rng`]).

use rand::Rng;

use crate::error::{Error, Result};

/// Largest accepted beta (SPEC section 2 decision): beta lies in `[0, MAX_BETA]`.
pub const MAX_BETA: f64 = 4.0;
/// Training draws beta from `U[0, TRAIN_BETA_MAX)` per cooperative actor.
pub const TRAIN_BETA_MAX: f64 = 2.0;

/// What an actor transmits; the values are those of the `actor_kind` array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum CoopKind {
    /// Nothing.
    #[default]
    None = 0,
    /// Its intended path (2 m points, no time).
    Path = 1,
    /// Its planned trajectory (timed points).
    Trajectory = 2,
}

/// Training draws every value not given; evaluation never draws theta and uses beta = 1 unless
/// given, and never picks the AOI through theta_gt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// The paper's training scheme.
    Train,
    /// Evaluation (the default).
    #[default]
    Eval,
    /// A documented departure from the paper for training: each sample draws as [`Mode::Train`]
    /// with probability [`MIXED_PAPER_SHARE`], else takes one of the six Table I configurations
    /// ([`TABLE_CONFIGS`], uniformly) with evaluation's rules (beta 1, the AOI never drawn by
    /// theta_gt, its path sent in IV-VI). No theta, beta or theta_AOI may be given.
    Mixed,
}

/// The share of [`Mode::Mixed`] samples that take the paper's draws.
pub const MIXED_PAPER_SHARE: f64 = 0.5;

/// SPEC 7's Table I configurations I-VI as (theta_gt, theta_type, theta_AOI), at beta 1.
pub const TABLE_CONFIGS: [(f64, f64, bool); 6] = [
    (0.0, 0.0, false),
    (1.0, 0.0, false),
    (1.0, 1.0, false),
    (0.0, 0.0, true),
    (1.0, 0.0, true),
    (1.0, 1.0, true),
];

/// The cooperative-information settings of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CoopConfig {
    /// Training or evaluation rules.
    pub mode: Mode,
    /// Share of candidates that transmit, in [0, 1]; `None`: U[0,1) in training, 0 in evaluation.
    pub theta_gt: Option<f64>,
    /// Share of transmitters sending trajectories, in [0, 1]; `None`: U[0,1) / 0.
    pub theta_type: Option<f64>,
    /// Evaluation only: the AOI transmits its path.
    pub theta_aoi: bool,
    /// Re-timing factor in `[0, 4]`; `None`: U[0,2) per cooperative actor in training, 1 in
    /// evaluation.
    pub beta: Option<f64>,
}

impl CoopConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("theta_gt", self.theta_gt), ("theta_type", self.theta_type)] {
            if let Some(v) = v {
                if !(0.0..=1.0).contains(&v) {
                    return Err(Error::InvalidArgument {
                        name,
                        detail: format!("{v} is outside [0, 1]"),
                    });
                }
            }
        }
        if let Some(b) = self.beta {
            if !(0.0..=MAX_BETA).contains(&b) {
                return Err(Error::InvalidArgument {
                    name: "beta",
                    detail: format!("{b} is outside [0, {MAX_BETA}]"),
                });
            }
        }
        if self.theta_aoi && self.mode == Mode::Train {
            return Err(Error::InvalidArgument {
                name: "theta_aoi",
                detail: "only evaluation uses theta_AOI; in training the AOI is a candidate".into(),
            });
        }
        let fixed = self.theta_gt.is_some() || self.theta_type.is_some() || self.beta.is_some();
        if self.mode == Mode::Mixed && (fixed || self.theta_aoi) {
            return Err(Error::InvalidArgument {
                name: "mode",
                detail: "the mixed draws fix their own thetas, beta and theta_AOI: give none"
                    .into(),
            });
        }
        Ok(())
    }
}

/// The outcome of the draws for one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct CoopDraw {
    /// theta_gt used.
    pub theta_gt: f64,
    /// theta_type used.
    pub theta_type: f64,
    /// Per kept actor, what it transmits.
    pub kinds: Vec<CoopKind>,
    /// Per kept actor, its beta (1 for actors that transmit nothing).
    pub beta: Vec<f64>,
}

/// `floor(theta * n + 1/2)` in f64 (SPEC: through f32, theta = 0.7 with n = 5 gives 3, not 4).
pub fn rounded_count(theta: f64, n: usize) -> usize {
    (theta * n as f64 + 0.5).floor() as usize
}

/// Draws the cooperative actors. `is_candidate[k]` says whether kept actor `k` (0 = AOI) has all
/// H future steps; the draw order is fixed: theta_gt, theta_type, the transmitters (partial
/// Fisher-Yates over the candidates in actor order), then one beta per transmitter in actor order.
pub fn draw(is_candidate: &[bool], config: &CoopConfig, rng: &mut impl Rng) -> Result<CoopDraw> {
    config.validate()?;
    if config.mode == Mode::Mixed {
        let config = if rng.random_bool(MIXED_PAPER_SHARE) {
            CoopConfig {
                mode: Mode::Train,
                ..CoopConfig::default()
            }
        } else {
            let (gt, ty, aoi) = TABLE_CONFIGS[rng.random_range(0..TABLE_CONFIGS.len())];
            CoopConfig {
                mode: Mode::Eval,
                theta_gt: Some(gt),
                theta_type: Some(ty),
                theta_aoi: aoi,
                beta: Some(1.0),
            }
        };
        return draw(is_candidate, &config, rng);
    }
    let train = config.mode == Mode::Train;
    let theta_gt = config
        .theta_gt
        .unwrap_or_else(|| if train { rng.random::<f64>() } else { 0.0 });
    let theta_type =
        config
            .theta_type
            .unwrap_or_else(|| if train { rng.random::<f64>() } else { 0.0 });
    let mut pool: Vec<usize> = (0..is_candidate.len())
        .filter(|&k| is_candidate[k] && (train || k != 0))
        .collect();
    let n = rounded_count(theta_gt, pool.len());
    for i in 0..n {
        let j = rng.random_range(i..pool.len());
        pool.swap(i, j);
    }
    let n_traj = rounded_count(theta_type, n);
    let mut kinds = vec![CoopKind::None; is_candidate.len()];
    for (i, &k) in pool[..n].iter().enumerate() {
        kinds[k] = if i < n_traj {
            CoopKind::Trajectory
        } else {
            CoopKind::Path
        };
    }
    if config.theta_aoi && is_candidate.first() == Some(&true) {
        kinds[0] = CoopKind::Path;
    }
    let beta = kinds
        .iter()
        .map(|&kind| match (kind, config.beta) {
            (CoopKind::None, _) => 1.0,
            (_, Some(b)) => b,
            (_, None) if train => rng.random_range(0.0..TRAIN_BETA_MAX),
            (_, None) => 1.0,
        })
        .collect();
    Ok(CoopDraw {
        theta_gt,
        theta_type,
        kinds,
        beta,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding::sample_rng;

    #[test]
    fn mixed_draws_are_half_paper_half_table_configurations() {
        let cand = [true, true, true, true, true];
        let mixed = CoopConfig {
            mode: Mode::Mixed,
            ..Default::default()
        };
        let (mut paper, mut table, mut aoi_path) = (0, [0usize; 6], 0);
        let n = 6000;
        for i in 0..n {
            let d = draw(&cand, &mixed, &mut sample_rng(3, 0, i)).unwrap();
            let k = TABLE_CONFIGS.iter().position(|&(gt, ty, _)| {
                d.theta_gt == gt && d.theta_type == ty && d.beta.iter().all(|&b| b == 1.0)
            });
            // The paper's draws have a uniform theta: equal to 0 or 1 with probability 0.
            match k {
                Some(k) => {
                    let aoi = d.kinds[0] == CoopKind::Path;
                    let k = if aoi { k + 3 * (k < 3) as usize } else { k };
                    table[k] += 1;
                    aoi_path += aoi as usize;
                }
                None => paper += 1,
            }
        }
        let sd = (0.25 / n as f64).sqrt();
        assert!(
            (paper as f64 / n as f64 - MIXED_PAPER_SHARE).abs() < 5.0 * sd,
            "{paper}"
        );
        for (k, &c) in table.iter().enumerate() {
            assert!(
                (c as f64 / n as f64 - 0.5 / 6.0).abs() < 0.015,
                "configuration {k}: {c}"
            );
        }
        assert!(
            (aoi_path as f64 / n as f64 - 0.25).abs() < 0.02,
            "{aoi_path}"
        );
        let bad = CoopConfig {
            mode: Mode::Mixed,
            beta: Some(1.0),
            ..Default::default()
        };
        assert!(draw(&cand, &bad, &mut sample_rng(0, 0, 0)).is_err());
    }

    #[test]
    fn rounding_counts_hand_computed() {
        assert_eq!(rounded_count(0.7, 5), 4, "3.5 + 0.5 in f64");
        assert_eq!(
            rounded_count(0.7f32 as f64, 5),
            3,
            "what an f32 theta would give"
        );
        assert_eq!(rounded_count(0.5, 1), 1);
        assert_eq!(rounded_count(0.49, 1), 0);
        assert_eq!(rounded_count(0.0, 40), 0);
        assert_eq!(rounded_count(1.0, 40), 40);
        assert_eq!(rounded_count(0.25, 6), 2, "1.5 + 0.5");
        assert_eq!(rounded_count(0.3, 10), 3);
    }

    fn count(d: &CoopDraw, kind: CoopKind) -> usize {
        d.kinds.iter().filter(|&&k| k == kind).count()
    }

    #[test]
    fn fixed_thetas_give_the_rounded_counts() {
        let cand = [true, true, false, true, true, true, false];
        let cfg = CoopConfig {
            mode: Mode::Train,
            theta_gt: Some(0.7),
            theta_type: Some(0.5),
            ..Default::default()
        };
        for seed in 0..50 {
            let d = draw(&cand, &cfg, &mut sample_rng(seed, 0, 0)).unwrap();
            // 5 candidates: N = 4, N_traj = floor(2 + 0.5) = 2.
            assert_eq!(count(&d, CoopKind::Trajectory), 2);
            assert_eq!(count(&d, CoopKind::Path), 2);
            assert_eq!(d.kinds[2], CoopKind::None);
            assert_eq!(d.kinds[6], CoopKind::None);
            for (k, b) in d.kinds.iter().zip(&d.beta) {
                assert!(if *k == CoopKind::None {
                    *b == 1.0
                } else {
                    (0.0..2.0).contains(b)
                });
            }
        }
    }

    #[test]
    fn evaluation_never_draws_the_aoi() {
        let cand = [true, true, true];
        let cfg = CoopConfig {
            theta_gt: Some(1.0),
            ..Default::default()
        };
        let d = draw(&cand, &cfg, &mut sample_rng(1, 0, 0)).unwrap();
        assert_eq!(d.kinds, [CoopKind::None, CoopKind::Path, CoopKind::Path]);
        assert_eq!(d.beta, [1.0; 3]);
        let aoi = CoopConfig {
            theta_aoi: true,
            beta: Some(1.5),
            ..Default::default()
        };
        let d = draw(&cand, &aoi, &mut sample_rng(1, 0, 0)).unwrap();
        assert_eq!(d.kinds, [CoopKind::Path, CoopKind::None, CoopKind::None]);
        assert_eq!(d.beta, [1.5, 1.0, 1.0]);
        // Defaults: theta 0, nothing transmitted.
        let d = draw(&cand, &CoopConfig::default(), &mut sample_rng(1, 0, 0)).unwrap();
        assert_eq!((d.theta_gt, d.theta_type), (0.0, 0.0));
        assert!(d.kinds.iter().all(|&k| k == CoopKind::None));
    }

    #[test]
    fn training_draws_everything_and_depends_on_epoch() {
        let cand = vec![true; 30];
        let cfg = CoopConfig {
            mode: Mode::Train,
            ..Default::default()
        };
        let a = draw(&cand, &cfg, &mut sample_rng(7, 0, 3)).unwrap();
        let b = draw(&cand, &cfg, &mut sample_rng(7, 0, 3)).unwrap();
        let c = draw(&cand, &cfg, &mut sample_rng(7, 1, 3)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let n = rounded_count(a.theta_gt, 30);
        assert_eq!(30 - count(&a, CoopKind::None), n);
        assert_eq!(
            count(&a, CoopKind::Trajectory),
            rounded_count(a.theta_type, n)
        );
    }

    #[test]
    fn the_draw_is_uniform_over_candidates() {
        // theta_gt = 0.5 of 4 candidates: each is drawn with probability 1/2.
        let cand = [true; 4];
        let cfg = CoopConfig {
            mode: Mode::Train,
            theta_gt: Some(0.5),
            theta_type: Some(0.0),
            ..Default::default()
        };
        let mut hits = [0usize; 4];
        for i in 0..4000 {
            let d = draw(&cand, &cfg, &mut sample_rng(0, 0, i)).unwrap();
            for (h, k) in hits.iter_mut().zip(&d.kinds) {
                *h += (*k != CoopKind::None) as usize;
            }
        }
        for h in hits {
            assert!((1850..=2150).contains(&h), "{hits:?}");
        }
    }

    #[test]
    fn beta_bounds_are_inclusive() {
        for b in [0.0, 4.0] {
            let cfg = CoopConfig {
                beta: Some(b),
                ..Default::default()
            };
            assert!(cfg.validate().is_ok(), "beta = {b}");
        }
    }

    #[test]
    fn bad_settings_are_rejected() {
        for cfg in [
            CoopConfig {
                theta_gt: Some(1.5),
                ..Default::default()
            },
            CoopConfig {
                theta_type: Some(-0.1),
                ..Default::default()
            },
            CoopConfig {
                beta: Some(f64::NAN),
                ..Default::default()
            },
            CoopConfig {
                beta: Some(4.000001),
                ..Default::default()
            },
            CoopConfig {
                beta: Some(1e9),
                ..Default::default()
            },
            CoopConfig {
                beta: Some(-0.0001),
                ..Default::default()
            },
            CoopConfig {
                mode: Mode::Train,
                theta_aoi: true,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                draw(&[true], &cfg, &mut sample_rng(0, 0, 0)),
                Err(Error::InvalidArgument { .. })
            ));
        }
    }
}
