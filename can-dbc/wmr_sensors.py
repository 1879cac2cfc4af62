"""The robot's localization and IMU frames of wmr.dbc (E2E profile 2, by cantools), for the
python drive emulators: the gateway needs fresh pose and yaw rate to run its law, whatever
drives the robot has. A unicycle integrates the pose from the two wheel speeds."""
import math
import pathlib

import can
import cantools
from cantools.autosar import apply_profile2_crc

HERE = pathlib.Path(__file__).resolve().parent
WMR = cantools.database.load_file(str(HERE / "wmr.dbc"))
POSE = WMR.get_message_by_name("WMR_Pose")
POSE_AGE = WMR.get_message_by_name("WMR_PoseAge")
IMU = WMR.get_message_by_name("WMR_Imu")
COMMANDER = WMR.get_message_by_name("WMR_Commander")
WHEEL_R_M, TRACK_M = 0.1, 0.5


class Sensors:
    def __init__(self, bus):
        self.bus = bus
        self.x = self.y = self.theta = 0.0
        self.counters = {"Pose": 0, "Imu": 0, "Cmd": 0}
        self.k = 0

    def _send(self, msg, values, key, counter=None):
        values[key + "_CRC"] = 0
        values[key + "_Counter"] = self.counters[key] if counter is None else counter
        if counter is None:
            self.counters[key] = (self.counters[key] + 1) % 16
        payload = apply_profile2_crc(msg.encode(values), msg.dbc.attributes["WmrE2EDataID"].value)
        try:
            self.bus.send(can.Message(arbitration_id=msg.frame_id, data=bytes(payload),
                                      is_extended_id=False))
        except can.CanError:
            pass

    def step(self, wheel_r_rad_s, wheel_l_rad_s, dt):
        """Integrate over dt [s] and send the pose with its age (measured now: 0) and the IMU."""
        v = WHEEL_R_M * (wheel_r_rad_s + wheel_l_rad_s) / 2
        w = WHEEL_R_M * (wheel_r_rad_s - wheel_l_rad_s) / TRACK_M
        self.x += v * math.cos(self.theta) * dt
        self.y += v * math.sin(self.theta) * dt
        self.theta += w * dt
        counter = self.counters["Pose"]
        self._send(POSE, {"Pose_X": max(-13, min(13, self.x)), "Pose_Y": max(-13, min(13, self.y)),
                          "Pose_Theta": self.theta % (2 * math.pi) % 6.28308}, "Pose")
        # The pose's age goes with the pose's alive counter (the gateway pairs them by it).
        self._send(POSE_AGE, {"PoseAge_Age": 0}, "PoseAge", counter)
        self._send(IMU, {"Imu_YawRate": max(-20, min(20, w))}, "Imu")
        # The gateway stops the drives without a commander: this node is the bus's commander.
        if self.k % max(1, round(COMMANDER.cycle_time * 1e-3 / dt)) == 0:
            self._send(COMMANDER, {"Cmd_EStop": 0}, "Cmd")
        self.k += 1
