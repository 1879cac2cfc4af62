//! `wmr campaign`: seeded Monte Carlo over a distribution of scenarios declared in TOML
//! (`campaigns/robustness.toml`). Every law runs on every sample, on all cores; each
//! (sample, law) gives one JSON line with the sample's overrides, the run's status and its
//! figures. Sample i is a pure function of (seed, i), so the lines do not depend on the thread
//! count and a run can be resumed or merged with another. A summary counts how often each of
//! the six claims ([`crate::sim::claims`]) holds, and how the laws' figures are distributed.

mod distribution;
mod figure;
mod markdown;
mod record;
mod runner;
mod sample;
mod summary;

use std::path::{Path, PathBuf};

pub use distribution::{
    ActuatorChoices, ControlRanges, Distribution, DisturbanceRanges, ModelRanges, Range,
    SlipRanges, StartRanges, TargetRanges, TorqueLimit,
};
pub use record::{LineError, Record, RunOutcome};
pub use runner::{Known, Options, Progress, ResumeReason, batch_lines, run};
pub use sample::{Overrides, draw};
pub use summary::{ClaimSummary, ConditionSummary, LawSummary, Quantiles, Report, Summary};

use crate::config::{BadValue, Scenario, ScenarioError};
use crate::laws::LawError;
use crate::sim::claims::MissingFigure;

/// A campaign that cannot be read, run or resumed, with the field, file or line at fault.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A file cannot be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML, or not a campaign's fields and types.
    #[error("{message}")]
    Parse {
        /// What the parser says.
        message: String,
    },
    /// A number outside its rule.
    #[error(transparent)]
    Value(#[from] BadValue),
    /// A combination of fields that cannot work.
    #[error("`{field}` {reason}")]
    Invalid {
        /// The field's dotted name.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The base scenario cannot be used.
    #[error("base scenario: {0}")]
    Base(#[from] ScenarioError),
    /// A sampled scenario cannot be run.
    #[error("sample {sample}: {source}")]
    Sample {
        /// The sample's number.
        sample: u64,
        /// The cause.
        #[source]
        source: ScenarioError,
    },
    /// A law cannot be built for a sample.
    #[error("sample {sample}, law {law}: {source}")]
    Law {
        /// The sample's number.
        sample: u64,
        /// The law's name.
        law: &'static str,
        /// The cause.
        #[source]
        source: LawError,
    },
    /// A line of an earlier run cannot be resumed.
    #[error("`{path}` line {line}: {reason}")]
    Resume {
        /// The file at fault.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        // Boxed: the largest variant by far, it would make every `Result<_, CampaignError>` 128 bytes.
        /// The cause.
        #[source]
        reason: Box<ResumeReason>,
    },
    /// The lines cannot be written.
    #[error("cannot write the campaign's lines: {0}")]
    Write(#[source] std::io::Error),
    /// A line of the results is not a campaign line.
    #[error("line {line} of the results: {source}")]
    Record {
        /// The 1-based line.
        line: usize,
        /// The cause.
        #[source]
        source: record::LineError,
    },
    /// A claim reads a figure a sample's line does not have.
    #[error("sample {sample}: {source}")]
    Figure {
        /// The sample's number.
        sample: u64,
        /// The cause.
        #[source]
        source: MissingFigure,
    },
    /// A line is not JSON.
    #[error(transparent)]
    Json(#[from] crate::sim::json::JsonError),
}

/// A campaign ready to run: its distribution, the base scenario, and the fingerprint every
/// line carries, so that lines of another configuration are never resumed or merged.
#[derive(Debug, Clone)]
// The fields are the crate's: the fingerprint is of the distribution and the base as loaded,
// and a caller who changed either would write lines under a fingerprint that is not theirs.
pub struct Campaign {
    pub(crate) distribution: Distribution,
    pub(crate) base: Scenario,
    /// Where sampled scenarios say they come from in an error.
    pub(crate) origin: PathBuf,
    config_hash: String,
}

impl Campaign {
    /// Reads and checks a campaign file and its base scenario.
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let (distribution, base) = Distribution::load(path)?;
        Ok(Self::new(distribution, base, path))
    }

    /// Parses and checks campaign text; its `base` resolves against `origin`'s folder.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Campaign, CampaignError> {
        let (distribution, base) = Distribution::from_toml_str(text, origin)?;
        Ok(Self::new(distribution, base, origin))
    }

    fn new(distribution: Distribution, base: Scenario, origin: &Path) -> Campaign {
        // What the results depend on: the ranges and the base scenario as resolved (its gains
        // included); not the sample count, the seed (each line has its own), the names.
        let mut ranges = distribution.clone();
        ranges.samples = 0;
        ranges.seed = 0;
        ranges.description.clear();
        ranges.base = PathBuf::new();
        let text = serde_json::to_string(&(&ranges, &base)).expect("a validated campaign");
        Campaign {
            distribution,
            base,
            origin: origin.to_path_buf(),
            config_hash: format!("{:016x}", crate::nets::fnv1a(&text)),
        }
    }

    /// The campaign's name.
    pub fn name(&self) -> &str {
        &self.distribution.name
    }

    /// The campaign as declared (its ranges, default sample count and seed).
    pub fn distribution(&self) -> &Distribution {
        &self.distribution
    }

    /// The base scenario, as loaded (its `base` chain resolved).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// The fingerprint of the ranges and the base scenario (hex FNV-1a of their JSON).
    pub fn config_hash(&self) -> &str {
        &self.config_hash
    }
}
