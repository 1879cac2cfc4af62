#!/usr/bin/env python3
"""Two CiA 402 drives for the gateway to master, made of python-canopen's LocalNode on the
project's EDS (wmr-drive.eds): python-canopen serves their SDOs, handles NMT and produces the
heartbeat; this script adds a few lines of CiA 402 (the power state machine on the controlword,
the statusword), the TPDOs on SYNC from whatever mapping the master wrote, a motor per drive and
the robot's pose and IMU frames (wmr_sensors.py). It records what the master did.

After SILENT_AT seconds of operation enabled it goes silent for SILENT_FOR seconds (no TPDO, no
pose): the gateway must quick-stop the drives, and enable them again afterwards.

usage: drive_emulator.py IFACE NODE_R NODE_L SECONDS TIME_SCALE SILENT_AT SILENT_FOR OUT.json"""
import json
import math
import pathlib
import signal
import sys
import threading
import time

import can
import canopen

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from wmr_sensors import Sensors  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
EDS = str(HERE / "wmr-drive.eds")
GEAR, CPR, RATED_NM = 15.0, 16384, 1.0
INERTIA, FRICTION = 1e-3, 1e-3

# CiA 402: statusword of each state, and the controlword's transitions.
SW = {"SWITCH ON DISABLED": 0x0240, "READY TO SWITCH ON": 0x0221, "SWITCHED ON": 0x0233,
      "OPERATION ENABLED": 0x0237, "QUICK STOP ACTIVE": 0x0217, "FAULT": 0x0208}


def next_state(state, cw):
    if cw & 0x0002 == 0:
        return "SWITCH ON DISABLED"                          # disable voltage
    if cw & 0x0006 == 0x0002:                                # quick stop
        return "QUICK STOP ACTIVE" if state == "OPERATION ENABLED" else (
            state if state == "QUICK STOP ACTIVE" else "SWITCH ON DISABLED")
    command = cw & 0x008F
    if state == "SWITCH ON DISABLED" and cw & 0x0087 == 0x0006:
        return "READY TO SWITCH ON"
    if state == "READY TO SWITCH ON" and command in (0x0007, 0x000F):
        return "SWITCHED ON"
    if state in ("SWITCHED ON", "QUICK STOP ACTIVE") and command == 0x000F:
        return "OPERATION ENABLED"
    if state in ("SWITCHED ON", "OPERATION ENABLED") and cw & 0x0087 == 0x0006:
        return "READY TO SWITCH ON"
    return state


class Drive:
    def __init__(self, network, node_id, direction, events, lock):
        self.node = canopen.LocalNode(node_id, EDS)
        network.add_node(self.node)
        self.id, self.direction, self.events, self.lock = node_id, direction, events, lock
        self.state = "SWITCH ON DISABLED"
        self.omega = 0.0          # motor [rad/s]
        self.angle = 0.0          # motor [rad]
        self.torques = 0
        self.set(0x6041, SW[self.state])
        self.node.add_write_callback(self.on_write)
        self.node.nmt.state = "INITIALISING"      # sends the boot-up message
        self.node.nmt.state = "PRE-OPERATIONAL"
        self.pdo_ready = False

    def event(self, name, value=None):
        with self.lock:
            self.events.append([time.time(), self.id, name, value])

    def set(self, index, value):
        # Straight into the dictionary (a local update, not an SDO write: no callback).
        self.node.data_store.setdefault(index, {})[0] = \
            self.node.object_dictionary[index].encode_raw(value)

    def on_write(self, index, subindex, od, data):
        value = int.from_bytes(data, "little", signed=od.data_type in (2, 3, 4))
        self.event("sdo_write", [index, subindex, value])
        if index == 0x6040:
            self.on_controlword(value)
        elif index == 0x6060:
            self.node.data_store.setdefault(0x6061, {})[0] = bytes(data)

    def on_controlword(self, cw):
        new = next_state(self.state, cw)
        if new != self.state:
            self.state = new
            self.set(0x6041, SW[new])
            self.event("state", new)

    def on_rpdo(self, pdo):
        cw, torque = pdo["Controlword"].raw, pdo["Target torque"].raw
        self.event("controlword", cw) if cw != getattr(self, "_cw", None) else None
        self._cw = cw
        self.on_controlword(cw)
        self.set(0x6071, torque)
        if torque != 0:
            self.torques += 1
            self.event("torque", torque)

    def setup_pdos(self):
        # The master wrote the mapping over SDO: read it back from this node's dictionary.
        self.node.tpdo.read(from_od=False)
        self.node.rpdo.read(from_od=False)
        self.node.rpdo[1].add_callback(self.on_rpdo)
        self.pdo_ready = True
        self.event("pdo_mapping", [[v.index for v in self.node.tpdo[1]],
                                   [v.index for v in self.node.tpdo[2]],
                                   [v.index for v in self.node.rpdo[1]]])

    def step(self, dt):
        torque = 0.0
        if self.state == "OPERATION ENABLED":
            permille = int.from_bytes(self.node.data_store.get(0x6071, {}).get(0, b"\0\0"),
                                      "little", signed=True)
            torque = permille / 1000 * RATED_NM
        self.omega += (torque - FRICTION * self.omega) / INERTIA * dt
        self.omega = max(-300.0, min(300.0, self.omega))
        self.angle += self.omega * dt

    def on_sync(self):
        if not self.pdo_ready or self.node.nmt.state != "OPERATIONAL":
            return
        self.syncs = getattr(self, "syncs", 0) + 1
        values = {0x6041: SW[self.state], 0x6064: int(self.angle / (2 * math.pi) * CPR),
                  0x606C: int(self.omega / (2 * math.pi) * CPR)}
        for tpdo in (self.node.tpdo[1], self.node.tpdo[2]):
            # Synchronous transmission types 1..240: on every n-th SYNC.
            if not tpdo.enabled or not 1 <= tpdo.trans_type <= 240 \
                    or self.syncs % tpdo.trans_type:
                continue
            for var in tpdo:
                var.raw = values.get(var.index, 0)
            tpdo.transmit()

    def wheel_speed(self):
        return self.direction * self.omega / GEAR


def main():
    iface, node_r, node_l = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    seconds, scale = float(sys.argv[4]), int(sys.argv[5])
    silent_at, silent_for, out = float(sys.argv[6]), float(sys.argv[7]), sys.argv[8]
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    network = canopen.Network()
    network.connect(interface="socketcan", channel=iface)
    events, lock = [], threading.Lock()
    drives = [Drive(network, node_r, 1, events, lock), Drive(network, node_l, -1, events, lock)]
    quiet = [False]

    def on_sync(*_):
        if not quiet[0]:
            for d in drives:
                d.on_sync()
    network.subscribe(0x080, on_sync)
    sensors = Sensors(network.bus)
    period = 1e-3 * scale
    end = time.monotonic() + seconds
    enabled_since, silent = None, None
    print("cia402 drive emulator ready", flush=True)
    next_cycle = time.monotonic()
    while not stop and time.monotonic() < end:
        time.sleep(max(0.0, next_cycle - time.monotonic()))
        next_cycle += period
        for d in drives:
            if not d.pdo_ready and d.node.nmt.state == "OPERATIONAL":
                d.setup_pdos()
            d.step(1e-3)
        now = time.monotonic()
        if enabled_since is None and all(d.state == "OPERATION ENABLED" for d in drives):
            enabled_since = now
        if enabled_since is not None and silent is None and now - enabled_since > silent_at:
            silent = now
            with lock:
                events.append([time.time(), 0, "silent", True])
        was_quiet = quiet[0]
        quiet[0] = silent is not None and now - silent < silent_for
        if was_quiet and not quiet[0]:
            with lock:
                events.append([time.time(), 0, "loud", True])
        if not quiet[0]:
            sensors.step(drives[0].wheel_speed(), drives[1].wheel_speed(), 1e-3)
    network.disconnect()
    pathlib.Path(out).write_text(json.dumps({
        "events": events,
        "torques": {str(d.id): d.torques for d in drives},
        "states": {str(d.id): d.state for d in drives},
    }))
    print("cia402 drive emulator: done", flush=True)


if __name__ == "__main__":
    main()
