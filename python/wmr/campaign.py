"""Monte Carlo campaigns (``wmr campaign``) from Python, in-process or on a Dask cluster.

Sample *i* of a campaign is a pure function of (seed, *i*), so the samples split into batches
that run anywhere in any order: each batch is one task that runs natively (the GIL released)
and returns the JSON lines ``wmr campaign`` writes for its samples. :func:`run` gathers them
in the canonical order (sample, then law), so the records are the same, bit for bit, whatever
the number of workers, processes or the batch size. A worker that dies mid-run loses no
record: Dask runs its batches again elsewhere.

The same call runs on a laptop (``distributed.LocalCluster``), on Slurm or PBS
(``dask_jobqueue.SLURMCluster``) or on Kubernetes (``dask_kubernetes``): only the ``client``
changes. The workers need this package installed and the campaign's files at the same path.
"""

from __future__ import annotations

import json
import os
import tempfile
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import pandas as pd

from . import _wmr
from ._wmr import CampaignError

__all__ = ["CampaignError", "DEFAULT_BATCH_SIZE", "batches", "read", "run", "summary"]

PathLike = Union[str, "os.PathLike[str]"]

#: Samples per task when ``batch_size`` is not given: a sample is every law's run (about
#: 0.1–0.3 s of CPU on the shipped campaigns), so a task of 4 takes ~1 s against a few
#: milliseconds of Dask's own overhead.
DEFAULT_BATCH_SIZE = 4

#: The law order of the lines (``wmr campaign``'s canonical order).
_LAW_ORDER = {law: i for i, law in enumerate(_wmr.LAWS)}


def _run_batch(config: str, seed: int, start: int, stop: int) -> List[str]:
    """One task: the JSON lines of samples ``start..stop`` (every law), computed natively."""
    return list(_wmr._campaign_batch(config, seed, start, stop))


def batches(samples: Sequence[int], batch_size: int) -> List[Tuple[int, int]]:
    """Runs of consecutive samples, at most ``batch_size`` each, as ``(start, stop)``."""
    out: List[Tuple[int, int]] = []
    for s in sorted(samples):
        if out and out[-1][1] == s and out[-1][1] - out[-1][0] < batch_size:
            out[-1] = (out[-1][0], s + 1)
        else:
            out.append((s, s + 1))
    return out


def _batch_file(out: str, start: int, stop: int) -> str:
    return os.path.join(out, f"batch-{start:09d}-{stop:09d}.parquet")


def _write_batch(out: str, start: int, stop: int, lines: Sequence[str]) -> None:
    """One batch's lines as a Parquet file, written whole then renamed (never torn)."""
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    records = [json.loads(line) for line in lines]
    table = pa.table(
        {
            "sample": pa.array([r["sample"] for r in records], pa.int64()),
            "law": pa.array([r["law"] for r in records], pa.string()),
            "status": pa.array([r["status"] for r in records], pa.string()),
            "line": pa.array(list(lines), pa.string()),
        }
    )
    fd, tmp = tempfile.mkstemp(dir=out, suffix=".tmp")
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, _batch_file(out, start, stop))
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _read_lines(out: str) -> List[str]:
    """The lines of every batch file under ``out`` (an interrupted run's left-overs)."""
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    lines: List[str] = []
    for name in sorted(os.listdir(out)):
        if name.startswith("batch-") and name.endswith(".parquet"):
            lines.extend(pq.read_table(os.path.join(out, name), columns=["line"])["line"].to_pylist())
    return lines


def _records(lines: Sequence[str]) -> pd.DataFrame:
    """The lines as a DataFrame: one row per line, the nested objects flattened
    (``overrides.slip_scale``, ``figures.ss_max_norm_e_m``), and the line itself."""
    records = [json.loads(line) for line in lines]
    df = pd.json_normalize(records, sep=".")
    if "figures" in df.columns:  # every run diverged: no figure columns, only nulls
        df = df.drop(columns=["figures"])
    df["line"] = list(lines)
    return df


def _order(lines: Sequence[str]) -> List[str]:
    """Canonical order: sample, then law in ``wmr.LAWS`` order; one line per (sample, law)."""
    keyed = {}
    for line in lines:
        r = json.loads(line)
        keyed[(r["sample"], _LAW_ORDER[r["law"]])] = line
    return [keyed[k] for k in sorted(keyed)]


def run(
    config: PathLike,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    client: Any = None,
    batch_size: Optional[int] = None,
    out: Optional[PathLike] = None,
) -> pd.DataFrame:
    """Runs a campaign: every law on samples ``0..samples`` under ``seed``.

    Args:
        config: the campaign file (TOML), as ``wmr campaign --config``.
        samples, seed: the file's when None, as the CLI's ``--samples`` and ``--seed``.
        client: a ``distributed.Client``: each batch is one of its tasks. None: in-process,
            on as many threads as cores.
        batch_size: samples per task (:data:`DEFAULT_BATCH_SIZE` when None).
        out: a folder the results stream to, one Parquet file per finished batch (columns
            ``sample``, ``law``, ``status``, ``line``); run again with the same ``out`` and
            it resumes like ``wmr campaign --resume``: the lines there are checked against
            the campaign and seed, and only the missing samples run.

    Returns:
        One row per (sample, law) in the CLI's order, the same records as ``wmr campaign``'s
        JSON lines: ``campaign``, ``config_hash``, ``seed``, ``sample``, ``law``, ``status``,
        ``reason`` and ``diverged_at_s`` (diverged runs), ``overrides.*``, ``figures.*``, and
        ``line``, the JSON line itself. ``df.attrs["wmr_campaign"]`` names the configuration
        for :func:`summary`.
    """
    config = os.path.abspath(os.fspath(config))
    info = _wmr._campaign_info(config)
    samples = int(info["samples"] if samples is None else samples)
    seed = int(info["seed"] if seed is None else seed)
    if samples < 1:
        raise ValueError("`samples` must be ≥ 1")
    if seed < 0:
        raise ValueError("`seed` must be ≥ 0")
    size = DEFAULT_BATCH_SIZE if batch_size is None else int(batch_size)
    if size < 1:
        raise ValueError("`batch_size` must be ≥ 1")

    known: List[str] = []
    todo: Sequence[int] = range(samples)
    out_dir = None if out is None else os.fspath(out)
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
        known = _read_lines(out_dir)
        if known:
            todo = _wmr._campaign_incomplete(config, samples, seed, out_dir, known)
            missing = set(todo)
            known = [
                line
                for line in known
                if json.loads(line)["sample"] < samples
                and json.loads(line)["sample"] not in missing
            ]
    jobs = batches(todo, size)

    done: List[str] = list(known)
    for (start, stop), lines in _execute(jobs, config, seed, client):
        if out_dir is not None:
            _write_batch(out_dir, start, stop, lines)
        done.extend(lines)

    df = _records(_order(done))
    df.attrs["wmr_campaign"] = {"config": config, "samples": samples, "seed": seed}
    return df


def _execute(
    jobs: Sequence[Tuple[int, int]], config: str, seed: int, client: Any
) -> Iterator[Tuple[Tuple[int, int], List[str]]]:
    """Each batch's lines as it finishes (any order)."""
    if not jobs:
        return
    if client is None:
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            futures = [
                (job, pool.submit(_run_batch, config, seed, job[0], job[1])) for job in jobs
            ]
            for job, future in futures:
                yield job, future.result()
        return
    from distributed import as_completed

    by_key = {}
    futures = []
    for start, stop in jobs:
        f = client.submit(
            _run_batch,
            config,
            seed,
            start,
            stop,
            key=f"wmr-campaign-{seed}-{start}-{stop}-{os.getpid()}-{id(jobs)}",
            pure=False,
        )
        by_key[f.key] = (start, stop)
        futures.append(f)
    for f in as_completed(futures):
        yield by_key[f.key], f.result()


def read(out: PathLike) -> pd.DataFrame:
    """The records streamed to ``out`` by :func:`run` (any order of batches), in the
    canonical order, as :func:`run` returns them (without ``attrs``)."""
    return _records(_order(_read_lines(os.fspath(out))))


def summary(
    df: pd.DataFrame,
    config: Optional[PathLike] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
) -> Dict[str, Any]:
    """The CLI's summary of a campaign's records (``<name>-summary.json``), computed by the
    same function from the ``line`` column: per claim the fraction of samples where it holds
    and its worst case, per law the diverged fraction and quantiles of its figures.

    ``config``, ``samples`` and ``seed`` default to those :func:`run` recorded in
    ``df.attrs``.
    """
    meta = dict(df.attrs.get("wmr_campaign", {}))
    cfg = config if config is not None else meta.get("config")
    if cfg is None:
        raise ValueError("`config`: the campaign file (df.attrs has none)")
    n = samples if samples is not None else meta.get("samples", int(df["sample"].max()) + 1)
    s = seed if seed is not None else meta.get("seed", int(df["seed"].iloc[0]))
    text, _table = _wmr._campaign_summary(
        os.path.abspath(os.fspath(cfg)), int(n), int(s), list(df["line"])
    )
    result: Dict[str, Any] = json.loads(text)
    return result
