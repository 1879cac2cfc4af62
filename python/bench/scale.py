"""Campaign scale on this machine: samples per second on 1 and 2 Dask workers (processes),
and Dask's per-task overhead at the default batch size (figures, not a test).

    python python/bench/scale.py [campaign.toml] [samples] [batch_size]
"""

import os
import statistics
import sys
import time
from pathlib import Path

from distributed import Client, LocalCluster

import wmr.campaign

def main() -> None:
    config = Path(sys.argv[1] if len(sys.argv) > 1 else "campaigns/robustness.toml").resolve()
    samples = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    batch = int(sys.argv[3]) if len(sys.argv) > 3 else wmr.campaign.DEFAULT_BATCH_SIZE

    # One batch natively, in this process: the task's own work.
    started = time.perf_counter()
    wmr.campaign._run_batch(str(config), 1, 0, batch)
    batch_s = time.perf_counter() - started

    rates = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            client.submit(os.getpid).result()  # workers up
            # Overhead: a round trip of a task that does nothing, one at a time.
            trips = []
            for i in range(50):
                t = time.perf_counter()
                client.submit(abs, -i, pure=False).result()
                trips.append(time.perf_counter() - t)
            started = time.perf_counter()
            wmr.campaign.run(config, samples=samples, seed=1, client=client, batch_size=batch)
            wall = time.perf_counter() - started
            rates[workers] = samples / wall
            print(f"{workers} worker(s): {samples} samples × {len(wmr.LAWS)} laws in {wall:.1f} s, "
                  f"{rates[workers]:.2f} samples/s; empty task round trip "
                  f"{statistics.median(trips) * 1000:.1f} ms median")
    overhead = statistics.median(trips)
    print(f"speed-up 1 → 2 workers: {rates[2] / rates[1]:.2f}×")
    print(f"batch of {batch} samples: {batch_s:.2f} s natively; per-task overhead "
          f"{overhead * 1000:.1f} ms = {100 * overhead / batch_s:.2f} % of it")
    print(f"10 000 samples at the 2-worker rate: {10_000 / rates[2] / 60:.1f} min")


if __name__ == "__main__":  # the workers are spawned processes: they import this file
    main()
