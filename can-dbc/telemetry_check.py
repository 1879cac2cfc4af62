"""Two MCAP files as Foxglove's reader (the `mcap` package) reads them: the messages per topic of
the first, and whether both hold the same messages (log time and payload, in order, per
topic). For tests/vcan.rs: a gateway's telemetry against its replay's."""
import json
import sys
from collections import defaultdict

from mcap.reader import make_reader


def messages(path):
    out = defaultdict(list)
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            out[channel.topic].append((message.log_time, message.data))
    return out


def main():
    a, b = messages(sys.argv[1]), messages(sys.argv[2])
    torque = json.loads(a["/torque"][-1][1]) if a.get("/torque") else {}
    print(json.dumps({
        "counts": {t: len(v) for t, v in sorted(a.items())},
        "same": a == b,
        "last_torque": torque,
    }))


if __name__ == "__main__":
    main()
