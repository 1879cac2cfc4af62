"""FMU state: run to 20 s, serialize, run on to 30 s; restoring the state in a fresh
instance and in a separate process reruns identically (same bits)."""

import os
import subprocess
import sys

import pytest

import wmrfmu


@pytest.mark.parametrize("version", [2, 3])
def test_serialized_state_reruns_identically_here_and_in_another_process(version, tmp_path):
    pair = wmrfmu.Pair(version, name="first")
    pair.run_until(20.0, record=False)
    saved = pair.save()
    assert saved["ctrl"][:8] == b"WMRFMUST" and saved["robot"][:8] == b"WMRFMUST"
    pair.run_until(30.0)
    first = pair.rows
    assert len(first) == 10000

    # The same instance, rewound.
    pair.rows = []
    pair.restore(saved)
    pair.run_until(30.0)
    assert pair.rows == first
    pair.free()

    # A fresh pair of instances in this process.
    fresh = wmrfmu.Pair(version, name="fresh")
    fresh.restore(saved)
    fresh.run_until(30.0)
    fresh.free()
    assert fresh.rows == first

    # Another process.
    (tmp_path / "ctrl.bin").write_bytes(saved["ctrl"])
    (tmp_path / "robot.bin").write_bytes(saved["robot"])
    out = subprocess.run(
        [sys.executable, os.path.join(os.path.dirname(__file__), "restore_and_run.py"), str(version),
         str(tmp_path / "ctrl.bin"), str(tmp_path / "robot.bin"), saved["t"].hex(), "30.0"],
        check=True, capture_output=True, text=True, env=os.environ | {"PYTHONPATH": os.path.dirname(__file__)},
    ).stdout
    other = [tuple(float.fromhex(v) for v in line.split()) for line in out.splitlines()]
    assert other == first


@pytest.mark.parametrize("version", [2, 3])
def test_a_state_of_the_other_model_or_a_corrupt_one_is_refused(version):
    ctrl = wmrfmu.Slave("WmrController", version)
    robot = wmrfmu.Slave("WmrRobot", version)
    ctrl.initialize()
    robot.initialize()
    data = robot.save()
    with pytest.raises(Exception):
        ctrl.restore(data)
    assert "state of model code 2" in ctrl.log.text()
    with pytest.raises(Exception):
        robot.restore(data[: len(data) // 2])
    assert "damaged" in robot.log.text()
    with pytest.raises(Exception):
        robot.restore(data[:6])
    assert "truncated" in robot.log.text()
    # A flipped bit anywhere (one per 97 bytes here, every bit in tests/fmu_state.rs) is
    # refused and leaves the live instance as it was.
    ctrl_data = ctrl.save()
    before = ctrl.get_reals(["tau_R", "tau_L"])
    for byte in range(0, len(ctrl_data), 97):
        bad = bytearray(ctrl_data)
        bad[byte] ^= 1 << (byte % 8)
        with pytest.raises(Exception):
            ctrl.restore(bytes(bad))
    assert ctrl.get_reals(["tau_R", "tau_L"]) == before
    ctrl.restore(ctrl_data)
    # Both still work.
    ctrl.get_reals(["tau_R"])
    robot.step(0.0, wmrfmu.H)
    ctrl.free()
    robot.free()
