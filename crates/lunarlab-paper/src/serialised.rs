//! How the parts of a reproduction that are not data serialise: an
//! experiment as its id (looked up in [`EXPERIMENTS`] again when read), a
//! run's configuration as its `config.toml` text, and the Q-surface as its
//! grids. Each is a module for `#[serde(with = "...")]`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::plan::{Experiment, EXPERIMENTS};

/// The experiment of `id` in [`EXPERIMENTS`], or an error naming the id.
fn experiment_of<E: serde::de::Error>(id: &str) -> Result<&'static Experiment, E> {
    EXPERIMENTS.iter().find(|e| e.id == id).ok_or_else(|| {
        E::custom(format!(
            "experiment = {id:?}: not an experiment of the plan"
        ))
    })
}

/// An experiment id (`&'static str`) as a string.
pub(crate) mod id {
    use super::{experiment_of, Deserialize, Deserializer, Serializer};

    pub(crate) fn serialize<S: Serializer>(id: &&'static str, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(id)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
        let id = String::deserialize(d)?;
        Ok(experiment_of(&id)?.id)
    }
}

/// An [`Experiment`] as its id.
pub(crate) mod experiment {
    use super::{experiment_of, Deserialize, Deserializer, Experiment, Serializer};

    pub(crate) fn serialize<S: Serializer>(e: &Experiment, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(e.id)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Experiment, D::Error> {
        let id = String::deserialize(d)?;
        Ok(*experiment_of(&id)?)
    }
}

/// A [`lunarlab_train::RunConfig`] as its `config.toml` text.
pub(crate) mod config {
    use lunarlab_train::RunConfig;

    use serde::de::Error as _;

    use super::{Deserialize, Deserializer, Serializer};

    pub(crate) fn serialize<S: Serializer>(c: &RunConfig, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&c.to_toml())
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<RunConfig, D::Error> {
        let text = String::deserialize(d)?;
        RunConfig::from_toml(&text, "config").map_err(|e| D::Error::custom(chain(&e)))
    }

    /// An error with its causes, one message per layer.
    fn chain(e: &dyn std::error::Error) -> String {
        let mut text = e.to_string();
        let mut source = e.source();
        while let Some(cause) = source {
            text.push_str(": ");
            text.push_str(&cause.to_string());
            source = cause.source();
        }
        text
    }
}

/// A [`lunarlab_plot::QSurface`], if any, as its grids.
pub(crate) mod surface {
    use lunarlab_plot::QSurface;

    use super::{Deserialize, Deserializer, Serialize, Serializer};

    /// A Q-surface's fields.
    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Grids {
        xs: Vec<f64>,
        ys: Vec<f64>,
        q: Vec<Vec<Vec<f64>>>,
        action_names: Vec<String>,
    }

    pub(crate) fn serialize<S: Serializer>(q: &Option<QSurface>, s: S) -> Result<S::Ok, S::Error> {
        let grids = q.as_ref().map(|q| Grids {
            xs: q.xs.clone(),
            ys: q.ys.clone(),
            q: q.q.clone(),
            action_names: q.action_names.clone(),
        });
        grids.serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<QSurface>, D::Error> {
        let grids = Option::<Grids>::deserialize(d)?;
        Ok(grids.map(|g| QSurface {
            xs: g.xs,
            ys: g.ys,
            q: g.q,
            action_names: g.action_names,
        }))
    }
}

#[cfg(test)]
mod tests {
    use lunarlab_train::RunConfig;
    use serde::{Deserialize, Serialize};

    use crate::plan::{config_of, experiment_by_id, named_plan, Experiment};

    /// An experiment and its configuration, stored as an outcome stores them.
    #[derive(Debug, Serialize, Deserialize)]
    struct Stored {
        #[serde(with = "super::experiment")]
        experiment: Experiment,
        #[serde(with = "super::config")]
        config: RunConfig,
    }

    #[test]
    fn an_experiment_and_its_configuration_come_back_as_they_were() {
        let (plan, _) = named_plan("tiny", None).unwrap();
        let experiment = *experiment_by_id("dqn-heuristic");
        let config = config_of(&plan, &experiment).unwrap();
        let json = serde_json::to_string(&Stored { experiment, config }).unwrap();
        assert!(
            json.starts_with("{\"experiment\":\"dqn-heuristic\""),
            "{json}"
        );
        let back: Stored = serde_json::from_str(&json).unwrap();
        assert_eq!(back.experiment, experiment);
        assert_eq!(back.config, config_of(&plan, &experiment).unwrap());
    }

    #[test]
    fn an_unknown_experiment_is_an_error_naming_it() {
        let (plan, _) = named_plan("tiny", None).unwrap();
        let config = config_of(&plan, experiment_by_id("dqn")).unwrap();
        let json = serde_json::to_string(&Stored {
            experiment: *experiment_by_id("dqn"),
            config,
        })
        .unwrap()
        .replace("\"dqn\"", "\"no-such-row\"");
        let err = serde_json::from_str::<Stored>(&json).unwrap_err();
        assert!(err.to_string().contains("\"no-such-row\""), "{err}");
    }
}
