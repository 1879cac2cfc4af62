"""wmr.campaign on Dask against `wmr campaign`'s own lines, bit for bit."""

import json
import os
import signal
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from distributed import Client, LocalCluster

import wmr
import wmr.campaign
from conftest import assert_same

SAMPLES = 40
SEED = 7


@pytest.fixture(scope="module")
def config(repo: Path, tmp_path_factory) -> Path:
    """campaigns/robustness.toml, its ranges unchanged, around the circle shortened to 8 s
    (the runs are what the shipped campaign runs, 7.5× shorter: the tests stay quick)."""
    folder = tmp_path_factory.mktemp("campaign-config")
    circle = repo / "scenarios" / "circle.toml"
    (folder / "short.toml").write_text(
        f'base = "{circle}"\nname = "short"\nduration_s = 8.0\n'
        "[metrics]\nsteady_from_s = 4.0\nsteady_to_s = 8.0\ninitial_to_s = 2.0\n"
    )
    text = (repo / "campaigns" / "robustness.toml").read_text()
    assert 'base = "../scenarios/circle.toml"' in text
    path = folder / "robustness.toml"
    path.write_text(text.replace('base = "../scenarios/circle.toml"', 'base = "short.toml"'))
    return path


@pytest.fixture(scope="module")
def cli_lines(cli, config: Path, tmp_path_factory) -> list:
    out = tmp_path_factory.mktemp("cli-campaign")
    cli("campaign", "--config", str(config), "--samples", str(SAMPLES), "--seed", str(SEED),
        "--threads", "2", "--out", str(out))
    lines = (out / "robustness.jsonl").read_text().splitlines()
    assert len(lines) == SAMPLES * len(wmr.LAWS)
    summary = json.loads((out / "robustness-summary.json").read_text())
    return [lines, summary]


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        yield c


def expected_frame(lines: list) -> pd.DataFrame:
    """The CLI's lines as records, read by pandas on its own (json_normalize)."""
    df = pd.json_normalize([json.loads(line) for line in lines], sep=".")
    return df.drop(columns=[c for c in ["figures"] if c in df.columns])


def check_records(df: pd.DataFrame, lines: list) -> None:
    assert list(df["line"]) == lines
    expected = expected_frame(lines)
    got = df.drop(columns=["line"])
    assert sorted(got.columns) == sorted(expected.columns)
    pd.testing.assert_frame_equal(got[expected.columns], expected, check_exact=True)
    for (_, row), line in zip(df.iterrows(), lines):
        record = json.loads(line)
        for key, value in (record["figures"] or {}).items():
            assert_same(float(row[f"figures.{key}"]), float(value), key) if isinstance(value, float) else None


def test_on_a_local_cluster_the_records_are_the_clis(client, config, cli_lines) -> None:
    lines, summary = cli_lines
    df = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, client=client)
    check_records(df, lines)
    assert len(client.scheduler_info()["workers"]) == 2
    # The summary is the CLI's, number for number.
    assert_same(wmr.campaign.summary(df), summary)


@pytest.mark.parametrize("batch_size", [14, SAMPLES])  # 3 batches (14, 14, 12), then 1
def test_the_batch_size_does_not_change_the_records(client, config, cli_lines, batch_size) -> None:
    assert len(wmr.campaign.batches(range(SAMPLES), batch_size)) == (3 if batch_size == 14 else 1)
    df = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, client=client, batch_size=batch_size)
    check_records(df, cli_lines[0])


def test_without_a_client_it_runs_in_process(config, cli_lines) -> None:
    df = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, batch_size=7)
    check_records(df, cli_lines[0])


def test_a_killed_worker_loses_no_record(client, config, cli_lines) -> None:
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    result: dict = {}

    def campaign() -> None:
        try:
            result["df"] = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, client=client,
                                            batch_size=2)
        except BaseException as e:  # reported below
            result["error"] = e

    thread = threading.Thread(target=campaign)
    thread.start()
    # Kill one worker's process once the campaign is under way (its tasks are running).
    deadline = time.time() + 60
    while time.time() < deadline and not client.processing():
        time.sleep(0.05)
    while time.time() < deadline and not any(client.processing().values()):
        time.sleep(0.05)
    time.sleep(0.5)
    assert thread.is_alive(), "the campaign ended before the worker could be killed"
    os.kill(victim, signal.SIGKILL)
    thread.join(timeout=300)
    assert not thread.is_alive()
    assert "error" not in result, result.get("error")
    check_records(result["df"], cli_lines[0])
    assert victim not in client.run(os.getpid).values()  # the nanny started a new one


def test_out_streams_to_parquet_and_resumes(config, cli_lines, tmp_path: Path) -> None:
    lines = cli_lines[0]
    out = tmp_path / "results"
    first = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, batch_size=10, out=out)
    check_records(first, lines)
    files = sorted(out.glob("batch-*.parquet"))
    assert len(files) == 4
    # pandas reads what was streamed, on its own.
    streamed = pd.read_parquet(out)
    assert sorted(streamed["line"]) == sorted(lines)
    # An interrupted run: two batches never finished, one write was torn (a .tmp left over).
    files[1].unlink()
    files[3].unlink()
    (out / "tmpxyz.tmp").write_bytes(b"PAR1 torn")
    calls = []
    original = wmr.campaign._run_batch

    def counting(config, seed, start, stop):
        calls.append((start, stop))
        return original(config, seed, start, stop)

    wmr.campaign._run_batch = counting
    try:
        resumed = wmr.campaign.run(config, samples=SAMPLES, seed=SEED, batch_size=10, out=out)
    finally:
        wmr.campaign._run_batch = original
    assert sorted(calls) == [(10, 20), (30, 40)]  # only what was missing ran
    check_records(resumed, lines)
    check_records(wmr.campaign.read(out), lines)
    # Lines of another seed are refused, as --resume refuses them.
    with pytest.raises(wmr.CampaignError, match="seed"):
        wmr.campaign.run(config, samples=SAMPLES, seed=SEED + 1, out=out)


def test_campaign_errors_are_exceptions(tmp_path: Path) -> None:
    with pytest.raises(wmr.CampaignError, match="missing.toml"):
        wmr.campaign.run(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nsamples = 3\nseed = 1\nbase = "nowhere.toml"\n')
    with pytest.raises(wmr.CampaignError):
        wmr.campaign.run(bad)
    with pytest.raises(ValueError, match="batch_size"):
        wmr.campaign.run(Path(__file__).resolve().parents[2] / "campaigns" / "robustness.toml",
                         samples=2, batch_size=0)
    with pytest.raises(ValueError, match="samples"):
        wmr.campaign.run(Path(__file__).resolve().parents[2] / "campaigns" / "robustness.toml",
                         samples=0)
