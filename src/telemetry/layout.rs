//! A Foxglove layout (the JSON file its "Import layout" reads): a 3-D panel following the
//! robot beside a column of plots, each plot a list of message paths (`/tracking.e1_m`).

use serde_json::{Value, json};

/// One plot panel: its title and the message paths it draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub title: String,
    /// `topic.field` paths.
    pub paths: Vec<String>,
}

/// A layout: the topics the 3-D panel shows and the plots beside it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layout {
    /// Topics the 3-D panel draws (poses, transforms).
    pub scene_topics: Vec<String>,
    /// The frame the 3-D panel follows.
    pub follow_frame: String,
    pub plots: Vec<Plot>,
}

impl Layout {
    /// The layout as Foxglove's JSON.
    pub fn to_json(&self) -> Value {
        let mut config = serde_json::Map::new();
        let topics: serde_json::Map<String, Value> = self
            .scene_topics
            .iter()
            .map(|t| (t.clone(), json!({ "visible": true })))
            .collect();
        config.insert(
            "3D!scene".into(),
            json!({
                "followTf": self.follow_frame,
                "followMode": "follow-position",
                "topics": topics,
                "cameraState": { "distance": 12.0, "perspective": false, "phi": 0.0, "thetaOffset": 0.0 },
            }),
        );
        let ids: Vec<String> = (0..self.plots.len()).map(|i| format!("Plot!{i}")).collect();
        for (id, plot) in ids.iter().zip(&self.plots) {
            let paths: Vec<Value> = plot
                .paths
                .iter()
                .map(|p| json!({ "value": p, "enabled": true, "timestampMethod": "receiveTime" }))
                .collect();
            config.insert(
                id.clone(),
                json!({ "title": plot.title, "paths": paths, "showLegend": true }),
            );
        }
        json!({
            "configById": config,
            "globalVariables": {},
            "userNodes": {},
            "playbackConfig": { "speed": 1.0 },
            "layout": {
                "direction": "row",
                "first": "3D!scene",
                "second": column(&ids),
                "splitPercentage": 45,
            },
        })
    }
}

/// Panels `ids` stacked in a column (a binary tree of splits, as Foxglove stores them).
fn column(ids: &[String]) -> Value {
    match ids {
        [] => Value::Null,
        [one] => json!(one),
        [first, rest @ ..] => json!({
            "direction": "column",
            "first": first,
            "second": column(rest),
            "splitPercentage": 100.0 / ids.len() as f64,
        }),
    }
}
