//! The parallel runner: every (sample, law) not yet known is a job; worker threads take jobs
//! in order from a shared counter, and the calling thread writes the lines in the canonical
//! order (sample, then law in [`LawKind::ALL`] order), known ones and new ones alike. The lines
//! are therefore the same for any thread count, and a resumed run writes what one run would.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use super::record::{Identity, LineError, Record, run_one};
use super::sample::draw;
use super::{Campaign, CampaignError};
use crate::laws::LawKind;

/// How many samples, under which seed, on how many threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Samples 0..samples are run.
    pub samples: u64,
    /// The campaign's seed (each sample draws from its own stream of it).
    pub seed: u64,
    /// Worker threads (at least 1).
    pub threads: usize,
}

/// Jobs done out of the jobs to do (known lines are not jobs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Jobs done.
    pub done: usize,
    /// Jobs to do.
    pub total: usize,
}

/// Why a line kept from an earlier run cannot be merged with this one.
#[derive(Debug, thiserror::Error)]
pub enum ResumeReason {
    /// The line cannot be read back.
    #[error(transparent)]
    Line(LineError),
    /// The line's overrides are not what this campaign draws for its sample.
    #[error("sample {sample}'s overrides are not what this campaign draws for it")]
    Overrides {
        /// The sample's number.
        sample: u64,
    },
    /// Another line has the same sample and law with other results.
    #[error("sample {sample}, law {law} is already known with other results")]
    Conflict {
        /// The sample's number.
        sample: u64,
        /// The law.
        law: LawKind,
    },
}

/// Lines of earlier runs of the same campaign and seed, by (sample, law).
#[derive(Debug, Clone, Default)]
pub struct Known {
    lines: BTreeMap<(u64, usize), String>,
    /// Incomplete last lines dropped (a run interrupted while writing).
    pub torn: usize,
    /// Lines of samples beyond the requested count, left out.
    pub beyond: usize,
}

fn slot(law: LawKind) -> usize {
    LawKind::ALL
        .iter()
        .position(|&l| l == law)
        .expect("every law is in ALL")
}

impl Known {
    /// Reads the lines of `files` (one run's, or several to merge). Each line must come from
    /// this campaign's configuration and seed and carry the overrides its sample draws; a
    /// (sample, law) found twice must be the same line. A last line without its newline that
    /// does not parse is the tail of an interrupted write: it is dropped and counted.
    pub fn read(
        campaign: &Campaign,
        options: &Options,
        files: &[PathBuf],
    ) -> Result<Known, CampaignError> {
        let mut known = Known::default();
        let identity = Identity {
            campaign: campaign.name(),
            config_hash: campaign.config_hash(),
            seed: options.seed,
        };
        for path in files {
            let text = std::fs::read_to_string(path).map_err(|source| CampaignError::Read {
                path: path.clone(),
                source,
            })?;
            known.add_file(campaign, options, &identity, path, &text)?;
        }
        Ok(known)
    }

    fn add_file(
        &mut self,
        campaign: &Campaign,
        options: &Options,
        identity: &Identity,
        path: &Path,
        text: &str,
    ) -> Result<(), CampaignError> {
        let complete = text.is_empty() || text.ends_with('\n');
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let error = |reason: ResumeReason| CampaignError::Resume {
                path: path.to_path_buf(),
                line: i + 1,
                reason: Box::new(reason),
            };
            if line.trim().is_empty() {
                continue;
            }
            let record = match Record::parse(line, identity) {
                Ok(r) => r,
                Err(_) if i + 1 == lines.len() && !complete => {
                    self.torn += 1;
                    continue;
                }
                Err(e) => return Err(error(ResumeReason::Line(e))),
            };
            if record.sample >= options.samples {
                self.beyond += 1;
                continue;
            }
            let drawn = draw(
                &campaign.distribution,
                &campaign.base,
                options.seed,
                record.sample,
            );
            if record.overrides != drawn {
                return Err(error(ResumeReason::Overrides {
                    sample: record.sample,
                }));
            }
            let key = (record.sample, slot(record.law));
            match self.lines.get(&key) {
                Some(earlier) if earlier != line => {
                    return Err(error(ResumeReason::Conflict {
                        sample: record.sample,
                        law: record.law,
                    }));
                }
                Some(_) => {}
                None => {
                    self.lines.insert(key, (*line).to_owned());
                }
            }
        }
        Ok(())
    }

    /// [`Known::read`] of lines held elsewhere than in files (a Parquet column): `origin`
    /// names them in an error.
    pub fn from_text(
        campaign: &Campaign,
        options: &Options,
        origin: &Path,
        text: &str,
    ) -> Result<Known, CampaignError> {
        let mut known = Known::default();
        let identity = Identity {
            campaign: campaign.name(),
            config_hash: campaign.config_hash(),
            seed: options.seed,
        };
        known.add_file(campaign, options, &identity, origin, text)?;
        Ok(known)
    }

    /// The samples below `samples` of which some law's line is not known, ascending.
    pub fn incomplete_samples(&self, samples: u64) -> Vec<u64> {
        (0..samples)
            .filter(|&s| (0..LawKind::ALL.len()).any(|l| !self.lines.contains_key(&(s, l))))
            .collect()
    }

    /// Lines known.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// No line is known.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// Runs what `known` lacks of the campaign's `options.samples` samples × every law, writes
/// every line (known and new, in canonical order) to `out`, and returns them. `progress`
/// hears of each finished job.
pub fn run(
    campaign: &Campaign,
    options: &Options,
    known: &Known,
    out: &mut dyn Write,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<String>, CampaignError> {
    let slots: Vec<(u64, usize)> = (0..options.samples)
        .flat_map(|s| (0..LawKind::ALL.len()).map(move |l| (s, l)))
        .collect();
    let jobs: Vec<(u64, usize)> = slots
        .iter()
        .copied()
        .filter(|k| !known.lines.contains_key(k))
        .collect();
    let total = jobs.len();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Result<String, CampaignError>)>();
    std::thread::scope(|scope| {
        for _ in 0..options.threads.max(1).min(total.max(1)) {
            let tx = tx.clone();
            let (jobs, next, stop) = (&jobs, &next, &stop);
            scope.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(sample, law)) = jobs.get(j) else {
                        break;
                    };
                    let line = run_one(campaign, options.seed, sample, LawKind::ALL[law]);
                    if tx.send((j, line)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let result = write_in_order(&slots, known, &rx, out, total, progress);
        if result.is_err() {
            stop.store(true, Ordering::Relaxed);
        }
        result
    })
}

/// The lines of samples `samples` under `seed`, every law of each, in the canonical order,
/// computed on the calling thread: one batch of a campaign that an outside scheduler (Dask)
/// splits into batches. The lines are [`run`]'s for the same samples, bit for bit.
pub fn batch_lines(
    campaign: &Campaign,
    seed: u64,
    samples: std::ops::Range<u64>,
) -> Result<Vec<String>, CampaignError> {
    samples
        .flat_map(|s| LawKind::ALL.iter().map(move |&law| (s, law)))
        .map(|(sample, law)| run_one(campaign, seed, sample, law))
        .collect()
}

/// The writing half of [`run`]: each slot's line in turn, waiting for the workers' as needed.
fn write_in_order(
    slots: &[(u64, usize)],
    known: &Known,
    rx: &mpsc::Receiver<(usize, Result<String, CampaignError>)>,
    out: &mut dyn Write,
    total: usize,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<String>, CampaignError> {
    let mut pending: BTreeMap<usize, String> = BTreeMap::new();
    let mut lines = Vec::with_capacity(slots.len());
    let (mut job, mut done) = (0, 0);
    for key in slots {
        let line = match known.lines.get(key) {
            Some(line) => line.clone(),
            None => {
                while !pending.contains_key(&job) {
                    let (j, line) = rx.recv().expect("a worker sends every job it takes");
                    pending.insert(j, line?);
                    done += 1;
                    progress(Progress { done, total });
                }
                let line = pending.remove(&job).expect("just received");
                job += 1;
                line
            }
        };
        writeln!(out, "{line}").map_err(CampaignError::Write)?;
        lines.push(line);
    }
    out.flush().map_err(CampaignError::Write)?;
    Ok(lines)
}
