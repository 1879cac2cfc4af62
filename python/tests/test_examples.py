"""The examples run as a user runs them: the notebook executed by nbclient, the gain study as a
script; their pictures are drawn, and the ratios the example computes are the summary's."""

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
from nbclient import NotebookClient

SAMPLES = 8


def test_the_campaign_notebook_runs_and_draws(repo: Path, tmp_path: Path, monkeypatch) -> None:
    png = tmp_path / "campaign.png"
    monkeypatch.setenv("WMR_EXAMPLE_SAMPLES", str(SAMPLES))
    monkeypatch.setenv("WMR_EXAMPLE_PNG", str(png))
    nb = nbformat.read(repo / "examples" / "campaign.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    assert png.is_file() and png.stat().st_size > 20_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    outputs = "".join(str(o) for cell in nb.cells for o in cell.get("outputs", []))
    assert "wrote" in outputs


def test_the_examples_claim_ratios_are_the_summarys(repo: Path) -> None:
    sys.path.insert(0, str(repo / "examples"))
    try:
        import campaign as example
    finally:
        sys.path.pop(0)
    import wmr.campaign

    df = wmr.campaign.run(repo / "campaigns" / "robustness.toml", samples=SAMPLES, seed=1)
    summary = wmr.campaign.summary(df)
    ratios = example.claim_ratios(df, summary)
    checked = 0
    for claim in summary["claims"]:
        for condition in claim["conditions"]:
            q = condition["quantiles"]
            if q is None:
                continue
            r = ratios[condition["key"]]
            assert np.isclose(np.percentile(r, 50), q["p50"], rtol=1e-12), condition["key"]
            assert np.isclose(r.max(), q["max"], rtol=1e-12), condition["key"]
            checked += 1
    assert checked >= 6


def test_the_gain_study_draws_its_heat_map(repo: Path, tmp_path: Path) -> None:
    png = tmp_path / "gain.png"
    done = subprocess.run([sys.executable, str(repo / "examples" / "gain_study.py"), str(png)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert png.is_file() and png.stat().st_size > 10_000
    assert "best steady max‖e‖" in done.stdout
