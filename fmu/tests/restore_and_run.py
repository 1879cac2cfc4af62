"""Run in a separate process by test_state and test_sensing: restores a pair of serialized
FMU states from files and runs on, printing the rows as hexadecimal floats (exact)."""

import sys

import wmrfmu

version, ctrl_file, robot_file, t_start, t_end, *raw = sys.argv[1:]
# The states hold the configuration (scenario, `inputs`); `raw` connects the raw sensors.
pair = wmrfmu.Pair(int(version), name="other-process", raw=raw == ["raw"])
pair.restore({"t": float.fromhex(t_start), "ctrl": open(ctrl_file, "rb").read(),
              "robot": open(robot_file, "rb").read()})
pair.run_until(float(t_end))
pair.free()
for row in pair.rows:
    print(" ".join(v.hex() for v in row))
