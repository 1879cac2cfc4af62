"""Wall time of the 60 s circle as a two-FMU co-simulation through fmpy (WmrController +
WmrRobot, 60 000 communication steps of 1 ms), FMI 2.0 and 3.0. Printed, never asserted.
Run: target/fmu-venv/bin/python fmu/bench_cosim.py (after `wmr fmu`)."""

import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).parent / "tests"))

import wmrfmu  # noqa: E402

for version in (2, 3):
    walls = []
    for _ in range(3):
        pair = wmrfmu.Pair(version, name=f"bench{version}")
        start = time.perf_counter()
        pair.run_until(60.0, record=False)
        walls.append(time.perf_counter() - start)
        pair.free()
    wall = sorted(walls)[1]
    print(f"FMI {version}.0: 60 s two-FMU co-simulation through fmpy: {wall:.2f} s wall "
          f"({60.0 / wall:.0f}x real time, {wall / 60000 * 1e6:.1f} us per communication step)")
