"""One Controller.step from Python beside the same step natively (figures, not a test).

Closed loop on the built-in circle: the plant's readings (a dict, as Plant.step returns them)
handed to Controller.step; the native side drives the same FMU controller from Rust.
"""

import statistics
import time

import wmr

STEPS = 20_000

for law in ("baseline", "ch4"):
    controller, plant = wmr.Controller(None, law), wmr.Plant(None)
    m = plant.measurement()
    times = []
    for _ in range(STEPS):
        started = time.perf_counter_ns()
        tau = controller.step(m["t_s"], m)
        times.append(time.perf_counter_ns() - started)
        m = plant.step(tau)
    native = wmr._wmr._native_step_ns(None, law, STEPS)
    print(
        f"Controller.step {law:8}: Python {statistics.median(times) / 1000:.2f} µs median "
        f"(p90 {sorted(times)[int(0.9 * STEPS)] / 1000:.2f}), native "
        f"{statistics.median(native) / 1000:.2f} µs median, over {STEPS} steps"
    )
