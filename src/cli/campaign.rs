//! `wmr campaign`: the command around [`wmr::campaign::run`], with a progress bar on stderr, the
//! lines written to `<out>/<name>.jsonl`, the summary to `<name>-summary.json` and
//! `<name>.svg`, and the summary table on stdout.

use std::fs::{self, File};
use std::io::LineWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use wmr::campaign::{Campaign, Known, Options, Report, run};

/// Monte Carlo over a distribution of scenarios: every law on every sample.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Campaign file (TOML): a base scenario and the ranges its parameters are drawn from.
    #[arg(long)]
    pub(crate) config: PathBuf,
    /// Number of samples (default: the file's `samples`).
    #[arg(long)]
    pub(crate) samples: Option<u64>,
    /// Seed (default: the file's `seed`).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub(crate) out: PathBuf,
    /// Lines of an earlier run of this campaign and seed to keep (an interrupted run's
    /// `<name>.jsonl.part`, or a finished one's lines when asking for more samples); repeat to
    /// merge several runs.
    #[arg(long)]
    pub(crate) resume: Vec<PathBuf>,
    /// Print the summary as markdown tables (the docs') instead of the aligned text table.
    #[arg(long)]
    pub(crate) markdown: bool,
}

pub(crate) fn campaign(args: &Args) -> Result<(), String> {
    let campaign =
        Campaign::load(&args.config).map_err(|e| format!("`{}`: {e}", args.config.display()))?;
    let threads = match args.threads {
        Some(0) => return Err("--threads must be ≥ 1".into()),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let options = Options {
        samples: args.samples.unwrap_or(campaign.distribution().samples),
        seed: args.seed.unwrap_or(campaign.distribution().seed),
        threads,
    };
    if options.samples == 0 {
        return Err("--samples must be ≥ 1".into());
    }
    let known = Known::read(&campaign, &options, &args.resume).map_err(|e| e.to_string())?;
    if !args.resume.is_empty() {
        eprintln!(
            "resuming: {} lines known{}{}",
            known.len(),
            if known.torn > 0 {
                format!(", {} torn last line(s) dropped", known.torn)
            } else {
                String::new()
            },
            if known.beyond > 0 {
                format!(
                    ", {} line(s) beyond sample {} left out",
                    known.beyond, options.samples
                )
            } else {
                String::new()
            }
        );
    }
    fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    let name = campaign.name();
    let lines_path = args.out.join(format!("{name}.jsonl"));
    // Lines go to a .part file, renamed when complete: an interrupted run leaves what it did
    // for --resume (each line is flushed as written), and a resumed file is never truncated
    // before its lines are rewritten.
    let part = args.out.join(format!("{name}.jsonl.part"));
    let file =
        File::create(&part).map_err(|e| format!("cannot write `{}`: {e}", part.display()))?;
    let bar = ProgressBar::new(0).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}")
            .expect("a valid template"),
    );
    let started = Instant::now();
    let lines = run(
        &campaign,
        &options,
        &known,
        &mut LineWriter::new(file),
        &mut |p| {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
        },
    )
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    fs::rename(&part, &lines_path)
        .map_err(|e| format!("cannot rename `{}`: {e}", part.display()))?;
    let report = Report::of(&campaign, &options, &lines).map_err(|e| e.to_string())?;
    let summary_path = write(
        &args.out.join(format!("{name}-summary.json")),
        &report.json(),
    )?;
    let svg_path = write(&args.out.join(format!("{name}.svg")), &report.svg())?;
    let computed = lines.len() - known.len();
    let wrote = format!(
        "wrote {}, {} and {}",
        lines_path.display(),
        summary_path.display(),
        svg_path.display()
    );
    let took = format!(
        "{computed} runs in {seconds:.1} s on {} threads",
        options.threads
    );
    if args.markdown {
        // How long it took goes to stderr: the markdown is the same for a campaign and seed.
        print!("{}", report.markdown());
        eprintln!("\n{took}");
        println!("{wrote}");
    } else {
        print!("{}", report.table());
        println!("\n{took}; {wrote}");
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<PathBuf, String> {
    fs::write(path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    Ok(path.to_path_buf())
}
