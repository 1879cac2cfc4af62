"""`wmr simulate --telemetry` writes MCAP that Foxglove's own reader (the `mcap` package)
reads back: the channels and schemas, one message per kept instant, the values equal to the
CSV's, and a layout whose every plot path names a channel and a field that exist."""

import json
from pathlib import Path

from mcap.reader import make_reader

from conftest import read_csv


def test_telemetry_reads_back_with_foxglove_s_reader(repo: Path, cli, tmp_path: Path) -> None:
    scenario = repo / "scenarios" / "realistic-sensing.toml"
    out = cli("simulate", "--scenario", str(scenario), "--law", "ch4", "--out", str(tmp_path),
              "--telemetry", "--telemetry-rate-hz", "200")
    assert "realistic-sensing-ch4.mcap" in out
    csv = read_csv(tmp_path / "realistic-sensing-ch4.csv")
    rows = len(csv["t_s"])
    kept = list(range(0, rows, 5))  # 200 Hz of the 1 kHz control rate

    with open(tmp_path / "realistic-sensing-ch4.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        channels = {c.topic: c for c in summary.channels.values()}
        schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        counts = summary.statistics.channel_message_counts
        messages = {}
        for schema, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))

    expected = {"/robot", "/tracking", "/torque", "/wheels", "/learning", "/estimator", "/sensors",
                "/robot/pose", "/target/pose", "/estimator/pose", "/tf"}
    assert set(channels) == expected
    assert schemas["/robot/pose"].name == "foxglove.PoseInFrame"
    assert schemas["/tf"].name == "foxglove.FrameTransform"
    for topic, schema in schemas.items():
        assert schema.encoding == "jsonschema" and channels[topic].message_encoding == "json"
        json.loads(schema.data)
    for topic in expected - {"/estimator/pose"}:
        assert counts[channels[topic].id] == len(kept) == len(messages[topic]), topic
    # No estimate before the first pose (10 ms): its pose channel starts later.
    assert 0 < len(messages["/estimator/pose"]) < len(kept)

    # Values: the CSV's at the same instants, to the bit (both print the shortest round trip).
    for k, (log_time, msg) in zip(kept, messages["/tracking"]):
        assert msg["t_s"] == csv["t_s"][k]
        assert log_time == round(csv["t_s"][k] * 1e9)
        assert msg["e1_m"] == csv["e1_m"][k] and msg["x_d_m"] == csv["x_d_m"][k]
    for k, (_, msg) in zip(kept, messages["/estimator"]):
        if "est_x_m" in msg:
            assert msg["est_x_m"] == csv["est_x_m"][k]
    for k, (_, msg) in zip(kept, messages["/robot/pose"]):
        assert msg["pose"]["position"]["x"] == csv["x_m"][k]
        assert msg["frame_id"] == "world"

    layout = json.loads((tmp_path / "realistic-sensing-ch4.layout.json").read_text())
    fields = {t: set(m[-1][1]) for t, m in messages.items()}
    paths = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    assert len(paths) >= 6
    for p in paths:
        topic, field = p.rsplit(".", 1)
        assert field in fields[topic], p
    scene = layout["configById"]["3D!scene"]["topics"]
    assert set(scene) <= set(channels)
