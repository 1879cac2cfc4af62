"""A whole campaign's wall time on a Dask LocalCluster, streamed to Parquet as a user would run
it (a figure, not a test):

    python python/bench/wall.py [campaign.toml] [samples] [workers]
"""

import shutil
import sys
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

import wmr.campaign


def main() -> None:
    config = Path(sys.argv[1] if len(sys.argv) > 1 else "campaigns/robustness.toml").resolve()
    samples = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000
    workers = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    out = Path(tempfile.mkdtemp(prefix="wmr-wall-"))
    try:
        with LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            started = time.perf_counter()
            df = wmr.campaign.run(config, samples=samples, seed=1, client=client,
                                  out=out / "parquet")
            wall = time.perf_counter() - started
        statuses = df["status"].value_counts().to_dict()
        print(f"{samples} samples × {len(wmr.LAWS)} laws on {workers} worker(s): "
              f"{wall:.0f} s = {wall / 60:.1f} min, {samples / wall:.2f} samples/s; "
              f"{len(df)} records, statuses {statuses}")
        summary = wmr.campaign.summary(df)
        holds = ", ".join(f"{c['number']}: {100 * c['holds_fraction']:.1f} %"
                          for c in summary["claims"])
        print(f"claims hold in {holds}; all claims {100 * summary['all_claims_hold_fraction']:.1f} %")
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":  # the workers are spawned processes: they import this file
    main()
