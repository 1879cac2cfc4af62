//! The CSV forms a target file may take, told apart by their header (line 1):
//!
//! - samples: `t_s,x_m,y_m` — time-stamped positions;
//! - waypoints: `x_m,y_m` — positions whose timing the scenario's speed profile sets;
//! - a ROS `nav_msgs/Path` exported one pose per row (as `ros2 bag` / rosbag-to-CSV tools and
//!   pandas' `json_normalize(msg["poses"])` write it): the columns whose names end in
//!   `pose.position.x` and `pose.position.y` are the waypoints (a prefix such as `poses.` or
//!   `field.` is accepted); every other column (header stamps, frame id, orientation, z) is
//!   ignored.
//!
//! Fields are separated by commas and may be double-quoted (a frame id `"map"`); blank lines
//! are skipped. Line numbers are 1-based, as an editor shows them.

use std::path::Path;

use super::error::TargetFileError;

/// What a file's header says it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Form {
    Samples,
    Waypoints,
    RosPath,
}

/// One data row's numbers, with the line it is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Row {
    pub line: usize,
    /// t \[s\] for samples, else NaN.
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
}

/// A parsed file: its form, its rows and the number of its last line.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Table {
    pub form: Form,
    pub rows: Vec<Row>,
    pub last_line: usize,
}

/// The columns a form reads, by index into a line's fields.
struct Columns {
    form: Form,
    t: Option<usize>,
    x: usize,
    y: usize,
    width: usize,
}

/// Splits one CSV line into fields, stripping double quotes around a field.
fn fields(line: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut quoted = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                out.push(unquote(&line[start..i]));
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(unquote(&line[start..]));
    out
}

fn unquote(field: &str) -> &str {
    let f = field.trim();
    f.strip_prefix('"')
        .and_then(|f| f.strip_suffix('"'))
        .unwrap_or(f)
}

fn columns(header: &[&str]) -> Option<Columns> {
    let find = |name: &str| header.iter().position(|h| *h == name);
    let width = header.len();
    if let (Some(t), Some(x), Some(y)) = (find("t_s"), find("x_m"), find("y_m")) {
        return (width == 3).then_some(Columns {
            form: Form::Samples,
            t: Some(t),
            x,
            y,
            width,
        });
    }
    if let (Some(x), Some(y)) = (find("x_m"), find("y_m")) {
        return (width == 2).then_some(Columns {
            form: Form::Waypoints,
            t: None,
            x,
            y,
            width,
        });
    }
    let ends = |suffix: &str| {
        let mut hits = header.iter().enumerate().filter(|(_, h)| {
            h.strip_suffix(suffix)
                .is_some_and(|prefix| prefix.is_empty() || prefix.ends_with('.'))
        });
        let first = hits.next().map(|(i, _)| i);
        // A second match (several poses on one row) is not the one-pose-per-row form.
        if hits.next().is_some() { None } else { first }
    };
    let (x, y) = (ends("pose.position.x")?, ends("pose.position.y")?);
    Some(Columns {
        form: Form::RosPath,
        t: None,
        x,
        y,
        width,
    })
}

/// Reads `text` (the contents of `file`) into rows, checking its header, its widths and that
/// every number it reads is finite.
pub(super) fn parse(file: &Path, text: &str) -> Result<Table, TargetFileError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((header_line, header)) = lines.next() else {
        return Err(TargetFileError::Empty { file: file.into() });
    };
    let header = fields(header);
    let cols = columns(&header).ok_or_else(|| TargetFileError::Header {
        file: file.into(),
        line: header_line,
        found: header.join(","),
    })?;
    let mut rows = Vec::new();
    let mut last_line = header_line;
    for (line, text) in lines {
        last_line = line;
        let f = fields(text);
        if f.len() != cols.width {
            return Err(TargetFileError::Width {
                file: file.into(),
                line,
                expected: cols.width,
                found: f.len(),
            });
        }
        let number = |i: usize| -> Result<f64, TargetFileError> {
            let value: f64 = f[i].parse().map_err(|_| TargetFileError::Number {
                file: file.into(),
                line,
                column: header[i].to_owned(),
                text: f[i].to_owned(),
            })?;
            if value.is_finite() {
                Ok(value)
            } else {
                Err(TargetFileError::NonFinite {
                    file: file.into(),
                    line,
                    column: header[i].to_owned(),
                    value,
                })
            }
        };
        rows.push(Row {
            line,
            t_s: cols.t.map(number).transpose()?.unwrap_or(f64::NAN),
            x_m: number(cols.x)?,
            y_m: number(cols.y)?,
        });
    }
    Ok(Table {
        form: cols.form,
        rows,
        last_line,
    })
}
