//! What an export's network was trained on, as the Python trainer records it in `model.json`
//! (`training.config`: `synthetic`, `generator_seed` and `family`, or `data`), so that a tool
//! can tell its user whether the weights ever saw real traffic. Read leniently: an export
//! written otherwise, or a field of another type, gives `None`, never an error.

use std::fmt;

/// The training scenes of an export.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TrainedOn {
    /// `scenes` scenes of the project's generator (`cooptraj synth`), scenario `family`, seed
    /// `seed`.
    Synthetic {
        scenes: u64,
        seed: u64,
        family: String,
    },
    /// The scene CSVs of this folder (as the trainer was given it).
    Folder(String),
}

impl TrainedOn {
    /// From a parsed `model.json`; `None` where `training.config` names neither.
    pub fn from_model_json(json: &serde_json::Value) -> Option<Self> {
        let config = json.get("training")?.get("config")?;
        if let Some(scenes) = config.get("synthetic").and_then(|v| v.as_u64()) {
            let seed = config.get("generator_seed").and_then(|v| v.as_u64())?;
            let family = config
                .get("family")
                .and_then(|v| v.as_str())
                .unwrap_or("default");
            return Some(Self::Synthetic {
                scenes,
                seed,
                family: family.to_owned(),
            });
        }
        let folder = config.get("data").and_then(|v| v.as_str())?;
        Some(Self::Folder(folder.to_owned()))
    }
}

impl fmt::Display for TrainedOn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Synthetic {
                scenes,
                seed,
                family,
            } => write!(
                f,
                "{scenes} synthetic {family}-family scenes (generator seed {seed}), no real traffic"
            ),
            Self::Folder(dir) => write!(f, "the scenes of {dir}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn reads_the_trainers_record_and_nothing_else() {
        let synth = json!({"training": {"config": {"synthetic": 4000, "generator_seed": 11,
            "family": "leader-event", "data": null}}});
        let want = TrainedOn::Synthetic {
            scenes: 4000,
            seed: 11,
            family: "leader-event".into(),
        };
        assert_eq!(TrainedOn::from_model_json(&synth), Some(want.clone()));
        assert_eq!(
            want.to_string(),
            "4000 synthetic leader-event-family scenes (generator seed 11), no real traffic"
        );
        let folder = json!({"training": {"config": {"synthetic": null, "data": "runs/train"}}});
        assert_eq!(
            TrainedOn::from_model_json(&folder),
            Some(TrainedOn::Folder("runs/train".into()))
        );
        for other in [
            json!({}),
            json!({"training": null}),
            json!({"training": {"config": {"synthetic": "many", "data": 3}}}),
        ] {
            assert_eq!(TrainedOn::from_model_json(&other), None, "{other}");
        }
    }
}
