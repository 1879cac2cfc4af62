//! candump `-L -x` logs: `(sec.usec) iface ID#DATA R|T`. Written without allocation (a fixed
//! line buffer into a BufWriter); read back through socketcan's `dump` reader, which gives a
//! typed error for a line it cannot parse. An id's width carries its kind (3 hex digits
//! standard, 8 extended); error frames carry CAN_ERR_FLAG in an 8-digit id. The gateway's
//! watchdog ticks are lines too: an empty frame on id 000 of the pseudo-interface
//! [`TICK_DEVICE`], which candump readers (socketcan's, python-can's) parse as a frame on a
//! channel of its own and a reader filtering on the bus's interface skips.

use std::fs::File;
use std::io::{self, BufReader, BufWriter, Write};
use std::path::Path;

use socketcan::dump::{CanDumpRecord, ParseError, Reader};
use socketcan::{CanAnyFrame, EmbeddedFrame, Id};

use crate::can::{CanId, Frame};

/// Whether a logged frame was received or sent (candump's `R` and `T`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameDirection {
    /// Received (`R`).
    Rx,
    /// Sent (`T`).
    Tx,
}

const HEX: &[u8; 16] = b"0123456789ABCDEF";

/// The pseudo-interface of a tick line (`(t) wmr-tick 000# T`).
pub const TICK_DEVICE: &str = "wmr-tick";

/// One line being assembled in a fixed buffer (the longest line is well under its size).
struct Line {
    buf: [u8; 128],
    n: usize,
}

impl Line {
    fn put(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.n) {
            *slot = b;
            self.n += 1;
        }
    }

    fn hex(&mut self, value: u32, digits: u32) {
        for i in (0..digits).rev() {
            self.put(HEX[((value >> (4 * i)) & 0xF) as usize]);
        }
    }

    fn decimal(&mut self, mut v: u64, min_digits: usize) {
        let mut digits = [0u8; 20];
        let mut k = 0;
        while k < digits.len() && (v > 0 || k < min_digits.max(1)) {
            digits[k] = b'0' + (v % 10) as u8;
            v /= 10;
            k += 1;
        }
        for &d in digits[..k].iter().rev() {
            self.put(d);
        }
    }
}

/// Writes frames as candump log lines (`(t) iface id#data R|T`), buffered.
pub struct LogWriter {
    out: BufWriter<File>,
    iface: [u8; 16],
    iface_len: usize,
}

impl LogWriter {
    /// A new log at `path` whose lines name `iface` (at most 16 bytes of it).
    pub fn create(path: &Path, iface: &str) -> io::Result<LogWriter> {
        let mut name = [0u8; 16];
        let n = iface.len().min(16);
        name[..n].copy_from_slice(&iface.as_bytes()[..n]);
        Ok(LogWriter {
            out: BufWriter::with_capacity(1 << 20, File::create(path)?),
            iface: name,
            iface_len: n,
        })
    }

    fn write(
        &mut self,
        t_us: u64,
        id: (u32, u32),
        data: &[u8],
        dir: FrameDirection,
    ) -> io::Result<()> {
        let (iface, n) = (self.iface, self.iface_len);
        self.write_on(&iface[..n], t_us, id, data, dir)
    }

    fn write_on(
        &mut self,
        device: &[u8],
        t_us: u64,
        id: (u32, u32),
        data: &[u8],
        dir: FrameDirection,
    ) -> io::Result<()> {
        let mut l = Line {
            buf: [0; 128],
            n: 0,
        };
        l.put(b'(');
        l.decimal(t_us / 1_000_000, 1);
        l.put(b'.');
        l.decimal(t_us % 1_000_000, 6);
        l.put(b')');
        l.put(b' ');
        for &b in device {
            l.put(b);
        }
        l.put(b' ');
        l.hex(id.0, id.1);
        l.put(b'#');
        for &b in data.iter().take(8) {
            l.hex(u32::from(b), 2);
        }
        l.put(b' ');
        l.put(match dir {
            FrameDirection::Rx => b'R',
            FrameDirection::Tx => b'T',
        });
        l.put(b'\n');
        self.out.write_all(&l.buf[..l.n])
    }

    /// A data frame.
    pub fn frame(&mut self, t_us: u64, f: &Frame, dir: FrameDirection) -> io::Result<()> {
        let id = match f.id {
            CanId::Standard(i) => (u32::from(i), 3),
            CanId::Extended(i) => (i, 8),
        };
        self.write(t_us, id, f.bytes(), dir)
    }

    /// An error frame: `id_bits` = CAN_ERR_FLAG | its error class bits.
    pub fn error(&mut self, t_us: u64, id_bits: u32, data: &[u8; 8]) -> io::Result<()> {
        self.write(t_us, (id_bits, 8), data, FrameDirection::Rx)
    }

    /// The gateway's watchdog tick at `t_us` (what replay feeds back as the tick it was).
    pub fn tick(&mut self, t_us: u64) -> io::Result<()> {
        self.write_on(
            TICK_DEVICE.as_bytes(),
            t_us,
            (0, 3),
            &[],
            FrameDirection::Tx,
        )
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// What a log line holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// A data frame.
    Data(Frame),
    /// A remote (RTR) request on this id.
    Remote(CanId),
    /// An error frame: CAN_ERR_FLAG | class bits, and its data.
    Error(u32, [u8; 8]),
    /// The gateway's watchdog tick (a line on [`TICK_DEVICE`]).
    Tick,
}

/// One parsed log line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogLine {
    /// The line's time stamp \[µs\].
    pub t_us: u64,
    /// What it holds.
    pub entry: Entry,
    /// Received or sent, if the line says.
    pub dir: Option<FrameDirection>,
}

impl LogLine {
    /// The data frame of this line, if it is one.
    pub fn frame(&self) -> Option<&Frame> {
        match &self.entry {
            Entry::Data(f) => Some(f),
            _ => None,
        }
    }

    /// Sent by the logging node.
    pub fn is_tx(&self) -> bool {
        self.dir == Some(FrameDirection::Tx)
    }

    /// Received: a frame from the bus (a tick is the gateway's own).
    pub fn is_rx(&self) -> bool {
        self.dir != Some(FrameDirection::Tx) && self.entry != Entry::Tick
    }
}

/// Why a log cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The log cannot be read.
    #[error("cannot read `{path}`: {source}")]
    Open {
        /// The log file.
        path: String,
        /// The cause.
        source: io::Error,
    },
    /// A line is not a candump line.
    #[error("`{path}` line {line}: {source}")]
    Parse {
        /// The log file.
        path: String,
        /// The 1-based line.
        line: usize,
        /// The cause.
        source: ParseError,
    },
    /// A CAN FD frame (not used here).
    #[error("`{path}` line {line}: CAN FD frames are not used here")]
    Fd {
        /// The log file.
        path: String,
        /// The 1-based line.
        line: usize,
    },
}

fn can_id(id: Id) -> CanId {
    match id {
        Id::Standard(s) => CanId::Standard(s.as_raw()),
        Id::Extended(e) => CanId::Extended(e.as_raw()),
    }
}

fn entry_of(r: &CanDumpRecord) -> Option<Entry> {
    if r.device == TICK_DEVICE {
        return Some(Entry::Tick);
    }
    match &r.frame {
        CanAnyFrame::Normal(d) => Some(Entry::Data(Frame::new(can_id(d.id()), d.data()))),
        CanAnyFrame::Error(e) => {
            let mut data = [0u8; 8];
            for (d, b) in data.iter_mut().zip(e.data()) {
                *d = *b;
            }
            Some(Entry::Error(libc::CAN_ERR_FLAG | e.error_bits(), data))
        }
        CanAnyFrame::Remote(r) => Some(Entry::Remote(can_id(r.id()))),
        CanAnyFrame::Fd(_) => None,
    }
}

/// Reads a whole candump log; the first line that does not parse is an error naming it.
pub fn read_log(path: &Path) -> Result<Vec<LogLine>, LogError> {
    let p = || path.display().to_string();
    let file = File::open(path).map_err(|source| LogError::Open { path: p(), source })?;
    let mut reader = Reader::from_reader(file);
    read_records(&mut reader, &p())
}

fn read_records(
    reader: &mut Reader<BufReader<File>>,
    path: &str,
) -> Result<Vec<LogLine>, LogError> {
    let mut lines = Vec::new();
    for (i, rec) in reader.by_ref().enumerate() {
        let line = i + 1;
        let rec = rec.map_err(|source| LogError::Parse {
            path: path.to_string(),
            line,
            source,
        })?;
        let entry = entry_of(&rec).ok_or_else(|| LogError::Fd {
            path: path.to_string(),
            line,
        })?;
        lines.push(LogLine {
            t_us: rec.t_us,
            entry,
            dir: rec.direction.map(|d| match d {
                socketcan::dump::Direction::Received => FrameDirection::Rx,
                socketcan::dump::Direction::Transmitted => FrameDirection::Tx,
            }),
        });
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip_with_their_id_kind() {
        let path = std::env::temp_dir().join(format!("wmr-log-{}", std::process::id()));
        let mut w = LogWriter::create(&path, "vcan0").unwrap();
        let std_frame = Frame::std(0x110, &[0xAB, 0x01, 0xFF]);
        let ext_frame = Frame::new(CanId::Extended(0x110), &[1, 2]);
        w.frame(1_702_467_600_000_123, &std_frame, FrameDirection::Rx)
            .unwrap();
        w.frame(1_702_467_600_000_124, &ext_frame, FrameDirection::Tx)
            .unwrap();
        w.error(5, 0x2000_0040, &[0; 8]).unwrap();
        w.tick(1_702_467_600_000_500).unwrap();
        w.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "(1702467600.000123) vcan0 110#AB01FF R\n\
             (1702467600.000124) vcan0 00000110#0102 T\n\
             (0.000005) vcan0 20000040#0000000000000000 R\n\
             (1702467600.000500) wmr-tick 000# T\n"
        );
        let lines = read_log(&path).unwrap();
        assert_eq!(lines[0].t_us, 1_702_467_600_000_123);
        assert_eq!(lines[0].entry, Entry::Data(std_frame));
        assert_eq!(lines[0].dir, Some(FrameDirection::Rx));
        assert_eq!(lines[1].entry, Entry::Data(ext_frame));
        assert_eq!(lines[2].entry, Entry::Error(0x2000_0040, [0; 8]));
        assert_eq!(lines[3].entry, Entry::Tick);
        assert_eq!(lines[3].t_us, 1_702_467_600_000_500);
        assert!(!lines[3].is_rx() && lines[3].frame().is_none());
        std::fs::write(&path, "(1.000000) vcan0 110#ABC R\n").unwrap();
        let e = read_log(&path).unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        std::fs::remove_file(path).ok();
    }
}
