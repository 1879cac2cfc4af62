#!/usr/bin/env python3
"""cantools listening on a SocketCAN bus: decodes every gateway frame (torque command and
status) with wmr.dbc, checks its AUTOSAR E2E profile 2 CRC, and writes one JSON line per frame
(floats as IEEE-754 bit patterns) until SIGTERM or the time limit. Its socket gets a large
receive buffer and, after SIGTERM, it drains what is queued, so a slow interpreter loses no frame
(frames are dropped only if the kernel buffer overflows; the count is printed).

usage: listen.py IFACE OUT.jsonl [SECONDS]"""
import json
import pathlib
import signal
import socket
import struct
import sys
import time

import can
import cantools
from cantools.autosar import check_profile2_crc

HERE = pathlib.Path(__file__).resolve().parent
db = cantools.database.load_file(str(HERE / "wmr.dbc"))
GATEWAY = {m.frame_id: m for m in db.messages if m.senders == ["Gateway"]}


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", float(v)))[0]


def main():
    iface, out = sys.argv[1], sys.argv[2]
    limit = float(sys.argv[3]) if len(sys.argv) > 3 else 600.0
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    bus = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": i, "can_mask": 0x7FF} for i in GATEWAY])
    try:  # root (as in the test guest) may exceed rmem_max
        bus.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUFFORCE, 64 << 20)
    except (AttributeError, OSError):
        bus.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 << 20)
    end = time.monotonic() + limit
    n = 0
    with open(out, "w") as f:
        print("listening", flush=True)
        while time.monotonic() < end:
            try:
                msg = bus.recv(0.5 if stop else 0.1)
            except can.CanOperationError:  # link down: keep listening
                time.sleep(0.01)
                continue
            if msg is None and stop:
                break  # stopped and drained
            if msg is None or msg.is_error_frame or msg.arbitration_id not in GATEWAY:
                continue
            m = GATEWAY[msg.arbitration_id]
            data = bytes(msg.data)
            decoded = m.decode(data, decode_choices=False)
            crc_ok = bool(check_profile2_crc(data, m.dbc.attributes["WmrE2EDataID"].value))
            f.write(json.dumps({"id": msg.arbitration_id, "data": data.hex().upper(),
                                "crc_ok": crc_ok,
                                "decoded": {k: bits(v) for k, v in decoded.items()}}) + "\n")
            n += 1
    bus.shutdown()
    print(f"cantools decoded {n} gateway frames", flush=True)


if __name__ == "__main__":
    main()
