//! The cooperative options of `graph`, `predict` and `mcap convert`: given messages, or how to
//! simulate them from a scene's future.

use std::path::PathBuf;

use graph_build::coop::messages::CoopMessages;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::coop::source::CoopSource;
use graph_build::Sampling;

use crate::CliError;

/// Given cooperative messages, or how to simulate them (evaluation rules: the AOI only by
/// --theta-aoi).
#[derive(clap::Args)]
pub struct CoopChoice {
    /// Cooperative messages of one scene (docs/coop-format.md) instead of simulating them.
    #[arg(long, conflicts_with_all = ["theta_gt", "theta_type", "theta_aoi", "beta"])]
    pub coop: Option<PathBuf>,
    #[command(flatten)]
    pub simulated: CoopArgs,
    /// Seed of the simulated draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// How cooperative information is simulated from a scene's future (SPEC section 2).
#[derive(clap::Args)]
pub struct CoopArgs {
    /// Share of candidate actors that transmit, in [0, 1] (eval default 0; train: drawn).
    #[arg(long)]
    pub theta_gt: Option<f64>,
    /// Share of transmitters that send a trajectory rather than a path, in [0, 1] (eval default
    /// 0; train: drawn).
    #[arg(long)]
    pub theta_type: Option<f64>,
    /// Evaluation: the AOI transmits its path.
    #[arg(long)]
    pub theta_aoi: bool,
    /// Re-timing factor of every cooperative actor, in [0, 4] (eval default 1; train: U[0, 2)
    /// per actor).
    #[arg(long)]
    pub beta: Option<f64>,
}

impl CoopArgs {
    /// The sampling configuration under the rules of `mode` (not yet validated).
    pub fn config(&self, mode: Mode) -> CoopConfig {
        CoopConfig {
            mode,
            theta_gt: self.theta_gt,
            theta_type: self.theta_type,
            theta_aoi: self.theta_aoi,
            beta: self.beta,
        }
    }
}

impl CoopChoice {
    /// The cooperative information `--coop FILE` or the simulation options describe; the
    /// simulation is validated under the evaluation rules.
    pub fn source(self) -> Result<CoopSource, CliError> {
        let CoopChoice {
            coop,
            simulated,
            seed,
        } = self;
        Ok(match coop {
            Some(file) => CoopSource::Given(CoopMessages::read(&file)?),
            None => {
                let config = simulated.config(Mode::Eval);
                config.validate()?;
                CoopSource::Simulated(Sampling {
                    config,
                    seed,
                    epoch: 0,
                })
            }
        })
    }
}
