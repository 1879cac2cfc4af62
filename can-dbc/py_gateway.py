#!/usr/bin/env python3
"""The reference for the latency benchmark: a minimal python-can + cantools gateway loop doing
the gateway's per-frame work — decode every feedback frame with wmr.dbc, check its E2E CRC and
alive counter and its DBC range, and on each fresh encoder pair encode and send a torque
command with counter and CRC. The law itself is replaced by a one-line damping term (the Rust
law's step takes ~0.2 µs; this favours Python). It answers on ID 0x102 (same layout as
WMR_TorqueCmd; an id wmr.dbc leaves free: 0x101 is the commander's) so both loops can run on
one bus side by side.

usage: py_gateway.py IFACE SECONDS"""
import sys
import time

import can
import cantools
from cantools.autosar import apply_profile2_crc, check_profile2_crc

db = cantools.database.load_file(__file__.rsplit("/", 1)[0] + "/wmr.dbc")
# frame ID -> (message, its E2E DataID), looked up once, as the Rust plan does.
INPUTS = {m.frame_id: (m, m.dbc.attributes["WmrE2EDataID"].value)
          for m in map(db.get_message_by_name, ("WMR_EncR", "WMR_EncL", "WMR_Pose", "WMR_Imu"))}
CMD = db.get_message_by_name("WMR_TorqueCmd")
CMD_ID = CMD.dbc.attributes["WmrE2EDataID"].value
ANSWER_ID = 0x102


def main():
    iface, seconds = sys.argv[1], float(sys.argv[2])
    bus = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": i, "can_mask": 0x7FF} for i in INPUTS])
    last_counter, fresh, values = {}, set(), {}
    counter, rejected, sent = 0, 0, 0
    end = time.monotonic() + seconds
    print("py-gateway ready", flush=True)
    while time.monotonic() < end:
        msg = bus.recv(0.05)
        if msg is None or msg.arbitration_id not in INPUTS:
            continue
        m, data_id = INPUTS[msg.arbitration_id]
        data = bytes(msg.data)
        if len(data) != m.length or not check_profile2_crc(data, data_id):
            rejected += 1
            continue
        c = data[1] & 0xF
        prev = last_counter.get(m.frame_id)
        last_counter[m.frame_id] = c
        if prev is not None and (c - prev) % 16 != 1:
            rejected += 1
            continue
        v = m.decode(data, decode_choices=False)
        if any(s.minimum is not None and not (s.minimum <= v[s.name] <= s.maximum)
               for s in m.signals):
            rejected += 1
            continue
        values.update(v)
        if m.name in ("WMR_EncR", "WMR_EncL"):
            fresh.add(m.name)
        if fresh == {"WMR_EncR", "WMR_EncL"}:
            fresh.clear()
            cmd = {"Torque_CRC": 0, "Torque_Counter": counter, "Torque_Mode": 1,
                   "Torque_R": max(-320.0, min(320.0, -0.5 * values["EncR_Speed"])),
                   "Torque_L": max(-320.0, min(320.0, -0.5 * values["EncL_Speed"]))}
            payload = apply_profile2_crc(CMD.encode(cmd), CMD_ID)
            bus.send(can.Message(arbitration_id=ANSWER_ID, data=payload, is_extended_id=False))
            counter = (counter + 1) % 16
            sent += 1
    bus.shutdown()
    print(f"py-gateway: sent {sent}, rejected {rejected}", flush=True)


if __name__ == "__main__":
    main()
