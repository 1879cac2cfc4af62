#!/usr/bin/env python3
"""python-canopen as the master of the robot node's two emulated CiA 402 drives, with its own
BaseNode402 on the project's EDS: NMT pre-operational, the PDO configuration read back over SDO
(setup_402_state_machine), the mode of operation set to cyclic synchronous torque (0x6502 checked
by python-canopen, 0x6060 written, 0x6061 read back), NMT operational, SYNC, the power state
machine walked to OPERATION ENABLED, a torque in RPDO1, position and velocity read from the
TPDOs, then QUICK STOP ACTIVE. Writes what it saw as JSON.

usage: canopen_master.py IFACE NODE_R NODE_L TIME_SCALE OUT.json"""
import json
import pathlib
import sys
import time

import canopen
from canopen.profiles.p402 import BaseNode402

HERE = pathlib.Path(__file__).resolve().parent
EDS = str(HERE / "wmr-drive.eds")


def main():
    iface, node_r, node_l, scale, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), \
        int(sys.argv[4]), sys.argv[5]
    network = canopen.Network()
    network.connect(interface="socketcan", channel=iface)
    nodes = {}
    for nid in (node_r, node_l):
        node = BaseNode402(nid, EDS)
        # The emulated guest is slow: python-canopen's own waits, longer.
        node.TIMEOUT_SWITCH_STATE_SINGLE = 5.0
        node.TIMEOUT_SWITCH_STATE_FINAL = 20.0
        node.TIMEOUT_CHECK_TPDO = 5.0
        node.TIMEOUT_SWITCH_OP_MODE = 5.0
        node.sdo.RESPONSE_TIMEOUT = 5.0
        network.add_node(node)
        nodes[nid] = node
    result = {"nodes": {}}
    for nid, node in nodes.items():
        node.nmt.state = "PRE-OPERATIONAL"
        node.sdo[0x1017].raw = 100 * scale                 # heartbeat producer [ms]
        node.setup_402_state_machine()                     # reads the PDO configuration
        node.op_mode = "CYCLIC SYNCHRONOUS TORQUE"
        result["nodes"][str(nid)] = {
            "device_type": node.sdo[0x1000].raw,
            "op_mode": node.op_mode,
            "rated_torque_mnm": node.sdo[0x6076].raw,
            "tpdo1": [v.index for v in node.tpdo[1]],
            "tpdo2": [v.index for v in node.tpdo[2]],
            "rpdo1": [v.index for v in node.rpdo[1]],
        }
    for node in nodes.values():
        node.nmt.state = "OPERATIONAL"
    network.sync.start(0.01 * scale)                       # SYNC, sent by the kernel (BCM)
    for node in nodes.values():
        node.state = "OPERATION ENABLED"
    for nid, node in nodes.items():
        node.nmt.wait_for_heartbeat(timeout=30)
        r = result["nodes"][str(nid)]
        r["state_enabled"] = node.state
        r["nmt"] = node.nmt.state

    def sample():
        for node in nodes.values():
            node.tpdo[2].wait_for_reception(timeout=5)
        return {str(nid): {"pos": n.tpdo[1]["Position actual value"].raw,
                           "vel": n.tpdo[2]["Velocity actual value"].raw}
                for nid, n in nodes.items()}

    result["before"] = sample()
    # Forward on both wheels: the left motor is mounted mirrored.
    for nid, node in nodes.items():
        node.rpdo[1]["Target torque"].raw = 150 if nid == node_r else -150
        node.rpdo[1].transmit()
    time.sleep(1.0 * scale)
    result["driving"] = sample()
    for node in nodes.values():
        node.state = "QUICK STOP ACTIVE"
    for nid, node in nodes.items():
        result["nodes"][str(nid)]["state_stopped"] = node.state
    network.sync.stop()
    network.disconnect()
    pathlib.Path(out).write_text(json.dumps(result))
    print("canopen master: done", flush=True)


if __name__ == "__main__":
    main()
