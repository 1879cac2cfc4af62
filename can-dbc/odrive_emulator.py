#!/usr/bin/env python3
"""Two ODrive axes on a SocketCAN bus, written from ODrive's published CANSimple facts (not from
this project's Rust code): 11-bit ids node_id << 5 | cmd_id, little-endian, IEEE 754 floats.

  0x001 Heartbeat             axis -> host  u32 Axis_Error, u8 Axis_State, u8 Procedure_Result,
                                            u8 Trajectory_Done_Flag (8 bytes)
  0x007 Set_Axis_State        host -> axis  u32 Axis_Requested_State (1 IDLE, 8 CLOSED_LOOP_CONTROL)
  0x009 Get_Encoder_Estimates axis -> host  f32 Pos_Estimate [rev], f32 Vel_Estimate [rev/s]
  0x00B Set_Controller_Mode   host -> axis  u32 Control_Mode (1 TORQUE_CONTROL),
                                            u32 Input_Mode (1 PASSTHROUGH)
  0x00E Set_Input_Torque      host -> axis  f32 Input_Torque [N.m]
  0x018 Clear_Errors          host -> axis
  Any message to an axis feeds its watchdog; in closed loop an axis whose watchdog expires
  disarms to IDLE with Axis_Error WATCHDOG_TIMER_EXPIRED (0x01000000). Closed loop is refused
  while the axis has an error.

Each axis is a motor with inertia and viscous friction; the robot's pose (for the gateway's
localization input) goes out as WMR_Pose and WMR_Imu of wmr.dbc (wmr_sensors.py). Every frame the gateway sends
on an axis id is also decoded by cantools with can-dbc/odrive.dbc (by cmd_id = id & 0x1F, the
DBC being node 0's); a disagreement with the byte-level parse is recorded.

usage: odrive_emulator.py IFACE NODE_R NODE_L SECONDS TIME_SCALE OUT.json
Writes OUT.json (events per axis, counts, cantools mismatches) at the end or on SIGTERM, and
OUT.json.status (the axes' states now) every cycle."""
import json
import math
import pathlib
import signal
import struct
import sys
import time

import can
import cantools

from wmr_sensors import Sensors

HERE = pathlib.Path(__file__).resolve().parent
ODRIVE = cantools.database.load_file(str(HERE / "odrive.dbc"))

HEARTBEAT, SET_AXIS_STATE, ENCODER_ESTIMATES = 0x001, 0x007, 0x009
SET_CONTROLLER_MODE, SET_INPUT_TORQUE, CLEAR_ERRORS = 0x00B, 0x00E, 0x018
IDLE, CLOSED_LOOP = 1, 8
TORQUE_CONTROL, PASSTHROUGH = 1, 1
WATCHDOG_TIMER_EXPIRED = 0x01000000

GEAR = 10.0                                     # motor turns per wheel turn
INERTIA, FRICTION = 1e-3, 1e-3                  # motor side, robot reflected [kg m^2], [N m s]
VEL_LIMIT = 50.0                                # the axis' vel_limit [rev/s]


class Axis:
    def __init__(self, node, direction, scale):
        self.node, self.direction = node, direction
        self.state, self.error = IDLE, 0
        self.control_mode = self.input_mode = 0
        self.torque = 0.0
        self.pos = self.vel = 0.0
        self.last_msg = None
        self.watchdog_s = 0.1 * scale
        self.events = []          # (t, name, value)
        self.state_changed = True

    def event(self, name, value=None):
        self.events.append((time.time(), name, value))

    def set_state(self, s):
        if s != self.state:
            self.state = s
            self.state_changed = True
            self.event("state", s)

    def on_command(self, cmd, data):
        self.last_msg = time.monotonic()
        if cmd == SET_INPUT_TORQUE and len(data) >= 4:
            self.torque = struct.unpack_from("<f", data)[0]
            self.event("torque", self.torque)
        elif cmd == SET_AXIS_STATE and len(data) >= 4:
            requested = struct.unpack_from("<I", data)[0]
            self.event("request_state", requested)
            if requested == CLOSED_LOOP and self.error == 0:
                self.set_state(CLOSED_LOOP)
            elif requested == IDLE:
                self.set_state(IDLE)
        elif cmd == SET_CONTROLLER_MODE and len(data) >= 8:
            self.control_mode, self.input_mode = struct.unpack_from("<II", data)
            self.event("controller_mode", [self.control_mode, self.input_mode])
        elif cmd == CLEAR_ERRORS:
            self.error = 0
            self.state_changed = True
            self.event("clear_errors")

    def step(self, dt):
        if self.state == CLOSED_LOOP and (self.last_msg is None
                                          or time.monotonic() - self.last_msg > self.watchdog_s):
            self.error |= WATCHDOG_TIMER_EXPIRED
            self.event("watchdog_expired")
            self.set_state(IDLE)
        applied = 0.0
        if (self.state == CLOSED_LOOP and self.control_mode == TORQUE_CONTROL
                and self.input_mode == PASSTHROUGH):
            applied = self.torque
        omega = 2 * math.pi * self.vel
        omega += (applied - FRICTION * omega) / INERTIA * dt
        self.vel = max(-VEL_LIMIT, min(VEL_LIMIT, omega / (2 * math.pi)))
        self.pos += self.vel * dt

    def wheel_speed(self):
        return self.direction * self.vel * 2 * math.pi / GEAR


def main():
    iface, node_r, node_l = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    seconds, scale, out = float(sys.argv[4]), int(sys.argv[5]), sys.argv[6]
    axes = {node_r: Axis(node_r, 1, scale), node_l: Axis(node_l, -1, scale)}
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    bus = can.Bus(interface="socketcan", channel=iface, receive_own_messages=False)
    period = 1e-3 * scale                       # encoder_msg_rate_ms = 1, bus time scaled
    heartbeat_every = 100                       # heartbeat_msg_rate_ms = 100
    sensors = Sensors(bus)
    mismatches, decoded = [], 0
    end = time.monotonic() + seconds
    next_cycle, k = time.monotonic(), 0
    print("odrive emulator ready", flush=True)

    def send(arbitration_id, payload):
        try:
            bus.send(can.Message(arbitration_id=arbitration_id, data=payload, is_extended_id=False))
        except can.CanError:
            pass

    while not stop and time.monotonic() < end:
        msg = bus.recv(max(0.0, next_cycle - time.monotonic()))
        if msg is not None and not msg.is_error_frame and not msg.is_extended_id:
            node, cmd = msg.arbitration_id >> 5, msg.arbitration_id & 0x1F
            if node in axes and cmd != HEARTBEAT and cmd != ENCODER_ESTIMATES:
                data = bytes(msg.data)
                axes[node].on_command(cmd, data)
                # The same frame through cantools and the project's DBC (node 0's ids).
                try:
                    m = ODRIVE.get_message_by_frame_id(cmd)
                    values = m.decode(data, decode_choices=False)
                    decoded += 1
                    if cmd == SET_INPUT_TORQUE and values["Input_Torque"] != struct.unpack_from("<f", data)[0]:
                        mismatches.append([msg.arbitration_id, data.hex()])
                    if cmd == SET_AXIS_STATE and values["Axis_Requested_State"] != struct.unpack_from("<I", data)[0]:
                        mismatches.append([msg.arbitration_id, data.hex()])
                    if cmd == SET_CONTROLLER_MODE and [values["Control_Mode"], values["Input_Mode"]] != list(struct.unpack_from("<II", data)):
                        mismatches.append([msg.arbitration_id, data.hex()])
                except (KeyError, cantools.database.DecodeError) as e:
                    mismatches.append([msg.arbitration_id, data.hex(), str(e)])
        if time.monotonic() < next_cycle:
            continue
        next_cycle += period
        dt = 1e-3                                # simulated time per cycle
        for a in axes.values():
            a.step(dt)
        sensors.step(axes[node_r].wheel_speed(), axes[node_l].wheel_speed(), dt)
        for a in (axes[node_l], axes[node_r]):
            if k % heartbeat_every == 0 or a.state_changed:
                a.state_changed = False
                send(a.node << 5 | HEARTBEAT, struct.pack("<IBBBB", a.error, a.state, 0, 0, 0))
            send(a.node << 5 | ENCODER_ESTIMATES, struct.pack("<ff", a.pos, a.vel))
        k += 1
        pathlib.Path(out + ".status").write_text(
            json.dumps({str(n): a.state for n, a in axes.items()}))
    bus.shutdown()
    result = {
        "cycles": k,
        "cantools_decoded": decoded,
        "cantools_mismatches": mismatches,
        "axes": {str(n): {"events": a.events, "error": a.error, "state": a.state}
                 for n, a in axes.items()},
    }
    pathlib.Path(out).write_text(json.dumps(result))
    print(f"odrive emulator: {k} cycles, cantools decoded {decoded} commands, "
          f"{len(mismatches)} mismatches", flush=True)


if __name__ == "__main__":
    main()
