//! Bus load from the DBC: every cyclic message at its `GenMsgCycleTime`, worst case with bit
//! stuffing (Davis et al. 2007: an 11-bit frame of n bytes has at most 8n + 47 + ⌊(34 + 8n − 1)/4⌋
//! bits including the 3-bit interframe space, a 29-bit one 8n + 67 + ⌊(54 + 8n − 1)/4⌋), and
//! nominal without stuffing (8n + 47, 8n + 67).

use std::fmt;

use super::plan::Plan;

/// Bits on the wire of a data frame with `len` bytes, worst-case stuffing.
pub fn frame_bits_worst(len: u8, extended: bool) -> u32 {
    let n = u32::from(len);
    let stuffable = if extended { 54 } else { 34 } + 8 * n;
    frame_bits_nominal(len, extended) + (stuffable - 1) / 4
}

/// Bits on the wire without stuffing.
pub fn frame_bits_nominal(len: u8, extended: bool) -> u32 {
    8 * u32::from(len) + if extended { 67 } else { 47 }
}

/// One cyclic message's load.
#[derive(Debug, Clone, PartialEq)]
pub struct BusLoadRow {
    /// The message's name.
    pub name: String,
    /// Its id.
    pub id: crate::can::CanId,
    /// Its length \[bytes\].
    pub len: u8,
    /// How often it is sent \[Hz\].
    pub rate_hz: f64,
    /// Its frame's length with worst-case bit stuffing \[bits\].
    pub worst_bits: u32,
    /// Share of the bus, worst case [%].
    pub worst_percent: f64,
    /// Share of the bus without stuffing [%].
    pub nominal_percent: f64,
}

/// The load of every cyclic message and the total.
#[derive(Debug, Clone, PartialEq)]
pub struct BusLoad {
    /// The bus's bit rate [bit/s].
    pub bitrate: u32,
    /// Each cyclic message.
    pub rows: Vec<BusLoadRow>,
    /// The total, worst case [%].
    pub worst_percent: f64,
    /// The total without stuffing [%].
    pub nominal_percent: f64,
}

impl BusLoadRow {
    /// A frame of `len` bytes on `id` at `rate_hz` on a bus of `bitrate`.
    pub fn new(
        name: &str,
        id: crate::can::CanId,
        len: u8,
        rate_hz: f64,
        bitrate: u32,
    ) -> BusLoadRow {
        let ext = id.is_extended();
        let worst_bits = frame_bits_worst(len, ext);
        let share = |bits: u32| 100.0 * f64::from(bits) * rate_hz / f64::from(bitrate.max(1));
        BusLoadRow {
            name: name.to_string(),
            id,
            len,
            rate_hz,
            worst_bits,
            worst_percent: share(worst_bits),
            nominal_percent: share(frame_bits_nominal(len, ext)),
        }
    }
}

impl BusLoad {
    /// Every cyclic message of the plan.
    pub fn of(plan: &Plan) -> BusLoad {
        Self::of_messages(plan, |_| true, Vec::new())
    }

    /// The cyclic messages of the plan that `keep` keeps, and `more` rows.
    pub fn of_messages(plan: &Plan, keep: impl Fn(&str) -> bool, more: Vec<BusLoadRow>) -> BusLoad {
        let mut rows: Vec<BusLoadRow> = plan
            .messages
            .iter()
            .filter(|m| m.cycle_us > 0 && keep(&m.name))
            .map(|m| {
                BusLoadRow::new(
                    &m.name,
                    m.id,
                    m.len,
                    1e6 / f64::from(m.cycle_us),
                    plan.bitrate,
                )
            })
            .collect();
        rows.extend(more);
        BusLoad {
            bitrate: plan.bitrate,
            worst_percent: rows.iter().map(|r| r.worst_percent).sum(),
            nominal_percent: rows.iter().map(|r| r.nominal_percent).sum(),
            rows,
        }
    }
}

impl fmt::Display for BusLoad {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "bus load at {} kbit/s (worst case = maximal bit stuffing)",
            self.bitrate / 1000
        )?;
        writeln!(
            f,
            "{:<20} {:>8} {:>4} {:>9} {:>11} {:>10} {:>10}",
            "message", "id", "len", "rate Hz", "worst bits", "worst %", "nominal %"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:<20} {:>8} {:>4} {:>9.1} {:>11} {:>10.2} {:>10.2}",
                r.name,
                r.id.to_string(),
                r.len,
                r.rate_hz,
                r.worst_bits,
                r.worst_percent,
                r.nominal_percent
            )?;
        }
        writeln!(
            f,
            "{:<20} {:>8} {:>4} {:>9} {:>11} {:>10.2} {:>10.2}",
            "total", "", "", "", "", self.worst_percent, self.nominal_percent
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_match_the_literature() {
        assert_eq!(frame_bits_worst(8, false), 135);
        assert_eq!(frame_bits_nominal(8, false), 111);
        assert_eq!(frame_bits_worst(8, true), 160);
        assert_eq!(frame_bits_nominal(8, true), 131);
    }
}
