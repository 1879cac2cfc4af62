//! Two of Foxglove's well-known message types, which its 3-D panel draws: a pose in a frame
//! and a frame transform. Their schemas name the fields Foxglove reads (timestamps as
//! `{sec, nsec}`, orientations as quaternions); a planar pose is turned about z.

use std::fmt::Write as _;

/// `foxglove.PoseInFrame`'s name and JSON schema.
pub(crate) const POSE_IN_FRAME: (&str, &str) = (
    "foxglove.PoseInFrame",
    concat!(
        r#"{"title":"foxglove.PoseInFrame","type":"object","properties":{"#,
        r#""timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"#,
        r#""frame_id":{"type":"string"},"#,
        r#""pose":{"type":"object","properties":{"#,
        r#""position":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"#,
        r#""orientation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#,
        r#"}}}}"#
    ),
);

/// `foxglove.FrameTransform`'s name and JSON schema.
pub(crate) const FRAME_TRANSFORM: (&str, &str) = (
    "foxglove.FrameTransform",
    concat!(
        r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"#,
        r#""timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"#,
        r#""parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"#,
        r#""translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"#,
        r#""rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#,
        r#"}}"#
    ),
);

/// A pose in the plane: position \[m\] and heading about z \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pose2d {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
}

fn timestamp(out: &mut String, t_ns: u64) {
    let _ = write!(
        out,
        r#""timestamp":{{"sec":{},"nsec":{}}}"#,
        t_ns / 1_000_000_000,
        t_ns % 1_000_000_000
    );
}

/// A finite number for JSON (a non-finite one would make the message unreadable: 0 instead,
/// which a viewer shows as a jump rather than losing the message).
fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

/// The quaternion (x, y, z, w) of a turn by `heading_rad` about z.
fn about_z(heading_rad: f64) -> [f64; 4] {
    let (s, c) = (finite(heading_rad) / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

/// `"<position>":{"x":…,"y":…,"z":0},"<rotation>":{"x":…,"y":…,"z":…,"w":…}` of `pose`.
fn placed(out: &mut String, position: &str, rotation: &str, pose: Pose2d) {
    let q = about_z(pose.heading_rad);
    let _ = write!(
        out,
        r#""{position}":{{"x":{},"y":{},"z":0}},"{rotation}":{{"x":{},"y":{},"z":{},"w":{}}}"#,
        finite(pose.x_m),
        finite(pose.y_m),
        q[0],
        q[1],
        q[2],
        q[3]
    );
}

/// A `foxglove.PoseInFrame` message of `pose` in `frame`.
pub(crate) fn pose_in_frame(out: &mut String, t_ns: u64, frame: &str, pose: Pose2d) {
    out.push('{');
    timestamp(out, t_ns);
    let _ = write!(out, r#","frame_id":"{frame}","pose":{{"#);
    placed(out, "position", "orientation", pose);
    out.push_str("}}");
}

/// A `foxglove.FrameTransform` message: `child` at `pose` in `parent`.
pub(crate) fn frame_transform(
    out: &mut String,
    t_ns: u64,
    parent: &str,
    child: &str,
    pose: Pose2d,
) {
    out.push('{');
    timestamp(out, t_ns);
    let _ = write!(
        out,
        r#","parent_frame_id":"{parent}","child_frame_id":"{child}","#
    );
    placed(out, "translation", "rotation", pose);
    out.push('}');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_json_with_the_fields_foxglove_reads() {
        let mut s = String::new();
        let pose = Pose2d {
            x_m: 1.5,
            y_m: -2.0,
            heading_rad: std::f64::consts::PI,
        };
        pose_in_frame(&mut s, 3_000_000_001, "world", pose);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["timestamp"]["sec"], 3);
        assert_eq!(v["timestamp"]["nsec"], 1);
        assert_eq!(v["pose"]["position"]["x"], 1.5);
        assert!((v["pose"]["orientation"]["z"].as_f64().unwrap() - 1.0).abs() < 1e-15);
        s.clear();
        frame_transform(
            &mut s,
            0,
            "world",
            "robot",
            Pose2d {
                heading_rad: f64::NAN,
                ..pose
            },
        );
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["child_frame_id"], "robot");
        assert_eq!(v["rotation"]["w"], 1.0);
        for (_, schema) in [POSE_IN_FRAME, FRAME_TRANSFORM] {
            serde_json::from_str::<serde_json::Value>(schema).unwrap();
        }
    }
}
