#!/usr/bin/env python3
"""Golden vectors for the Rust codec: cantools encodes chosen physical values of every message
of wmr.dbc (with AUTOSAR E2E profile 2 applied by cantools.autosar), and decodes the bytes back.
Floats are stored as their IEEE-754 bit patterns so nothing is lost in JSON.

usage: golden.py [OUT.json]   (default: golden.json next to this file)"""
import json
import math
import pathlib
import struct
import sys

import cantools
from cantools.autosar import apply_profile2_crc, check_profile2_crc

HERE = pathlib.Path(__file__).resolve().parent
db = cantools.database.load_file(str(HERE / "wmr.dbc"))


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", float(v)))[0]


TAU = 2 * math.pi
# Per message: physical values for the non-E2E signals; edge cases for rounding (exact half
# LSBs, negative halves), range ends and wrap-around.
CASES = {
    "WMR_TorqueCmd": [
        {"Torque_Mode": 1, "Torque_R": 12.345, "Torque_L": -7.005},
        {"Torque_Mode": 1, "Torque_R": 0.005, "Torque_L": -0.015},
        {"Torque_Mode": 1, "Torque_R": 320.0, "Torque_L": -320.0},
        {"Torque_Mode": 0, "Torque_R": 0.0, "Torque_L": 0.0},
        {"Torque_Mode": 1, "Torque_R": 28.917877537203296, "Torque_L": 35.08255611452893},
    ],
    "WMR_Commander": [
        {"Cmd_EStop": 0},
        {"Cmd_EStop": 1},
    ],
    "WMR_EncR": [
        {"EncR_Speed": 0.0, "EncR_Angle": 0.0},
        {"EncR_Speed": 17.70512345, "EncR_Angle": 3.14159265},
        {"EncR_Speed": -0.00015, "EncR_Angle": 6.283},
        {"EncR_Speed": 50.0, "EncR_Angle": 0.00004793689962},
        {"EncR_Speed": -50.0, "EncR_Angle": 1.0},
    ],
    "WMR_EncL": [
        {"EncL_Speed": 25.97, "EncL_Angle": 2.5},
        {"EncL_Speed": -0.00025, "EncL_Angle": 6.28308},
        {"EncL_Speed": 0.00005, "EncL_Angle": 0.000143810698864},
    ],
    "WMR_Pose": [
        {"Pose_X": -4.0, "Pose_Y": 0.0, "Pose_Theta": math.pi / 2},
        {"Pose_X": 3.00005, "Pose_Y": -2.49995, "Pose_Theta": 10.26 % TAU},
        {"Pose_X": 13.0, "Pose_Y": -13.0, "Pose_Theta": 6.28308},
        {"Pose_X": -0.00015, "Pose_Y": 0.00025, "Pose_Theta": 0.0},
    ],
    "WMR_PoseAge": [
        {"PoseAge_Age": 10000},
        {"PoseAge_Age": 0},
        {"PoseAge_Age": 1000000},
        {"PoseAge_Age": 123457},
    ],
    "WMR_Imu": [
        {"Imu_YawRate": 0.2},
        {"Imu_YawRate": -19.99995},
        {"Imu_YawRate": 0.00015},
    ],
    "WMR_Target": [
        {"Target_X": 2.99995, "Target_Y": -0.50005, "Target_Age": 0},
        {"Target_X": -13.0, "Target_Y": 13.0, "Target_Age": 655350},
        {"Target_X": 0.00015, "Target_Y": -0.00025, "Target_Age": 12345},
    ],
    "WMR_TargetMotion": [
        {"TargetMotion_Vx": 0.6, "TargetMotion_Vy": -0.0005, "TargetMotion_Ax": 0.12,
         "TargetMotion_Ay": -0.0015},
        {"TargetMotion_Vx": -4.096, "TargetMotion_Vy": 4.095, "TargetMotion_Ax": 4.095,
         "TargetMotion_Ay": -4.096},
        {"TargetMotion_Vx": 0.0, "TargetMotion_Vy": 0.0, "TargetMotion_Ax": 0.0,
         "TargetMotion_Ay": 0.0},
    ],
    "WMR_GatewayStatus": [
        {"Status_State": 1, "Status_StaleMask": 0, "Status_InvalidMask": 0,
         "Status_Rejected": 0, "Status_Fault": 0, "Status_DriveFault": 0, "Status_Overruns": 0},
        {"Status_State": 3, "Status_StaleMask": 5, "Status_InvalidMask": 1,
         "Status_Rejected": 65535, "Status_Fault": 3, "Status_DriveFault": 0,
         "Status_Overruns": 1234},
        {"Status_State": 6, "Status_StaleMask": 0, "Status_InvalidMask": 0,
         "Status_Rejected": 17, "Status_Fault": 0, "Status_DriveFault": 2, "Status_Overruns": 0},
        {"Status_State": 8, "Status_StaleMask": 0, "Status_InvalidMask": 0,
         "Status_Rejected": 0, "Status_Fault": 0, "Status_DriveFault": 0, "Status_Overruns": 0},
        {"Status_State": 9, "Status_StaleMask": 0, "Status_InvalidMask": 0,
         "Status_Rejected": 0, "Status_Fault": 0, "Status_DriveFault": 0, "Status_Overruns": 0},
    ],
}


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "golden.json"
    vectors = []
    counter = 0
    for msg in db.messages:
        cases = CASES[msg.name]
        data_id = msg.dbc.attributes["WmrE2EDataID"].value
        crc_sig = next(s.name for s in msg.signals if s.name.endswith("_CRC"))
        cnt_sig = next(s.name for s in msg.signals if s.name.endswith("_Counter"))
        for case in cases:
            values = dict(case)
            values[crc_sig] = 0
            values[cnt_sig] = counter % 16
            payload = apply_profile2_crc(msg.encode(values, strict=True), data_id)
            assert check_profile2_crc(payload, data_id)
            decoded = msg.decode(bytes(payload), decode_choices=False)
            vectors.append({
                "message": msg.name,
                "id": msg.frame_id,
                "counter": counter % 16,
                "inputs": {k: bits(v) for k, v in values.items()},
                "data": bytes(payload).hex().upper(),
                "decoded": {k: bits(v) for k, v in decoded.items()},
            })
            counter += 7
    missing = {m.name for m in db.messages} - {v["message"] for v in vectors}
    assert not missing, f"messages without vectors: {missing}"
    out.write_text(json.dumps({"cantools": cantools.__version__, "vectors": vectors}, indent=1) + "\n")
    print(f"wrote {len(vectors)} vectors for {len(db.messages)} messages to {out}")


if __name__ == "__main__":
    main()
