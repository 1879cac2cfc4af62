//! candump `-L -x` lines: `(sec.usec) iface ID#DATA R|T`; written without allocation (a fixed
//! line buffer into a BufWriter), parsed for replay.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::can::Frame;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Rx,
    Tx,
}

const HEX: &[u8; 16] = b"0123456789ABCDEF";

pub struct LogWriter {
    out: BufWriter<File>,
    iface: [u8; 16],
    iface_len: usize,
}

impl LogWriter {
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

    /// One line; an error frame is written with CAN_ERR_FLAG set in `id`.
    pub fn write(&mut self, t_us: u64, id: u32, data: &[u8], dir: Direction) -> io::Result<()> {
        let mut line = [0u8; 96];
        let mut n = 0;
        let mut put = |b: u8, n: &mut usize| {
            line[*n] = b;
            *n += 1;
        };
        put(b'(', &mut n);
        let mut digits = [0u8; 20];
        let mut secs = t_us / 1_000_000;
        let mut k = 0;
        loop {
            digits[k] = b'0' + (secs % 10) as u8;
            secs /= 10;
            k += 1;
            if secs == 0 {
                break;
            }
        }
        for i in (0..k).rev() {
            put(digits[i], &mut n);
        }
        put(b'.', &mut n);
        let usec = t_us % 1_000_000;
        for p in [100_000, 10_000, 1000, 100, 10, 1] {
            put(b'0' + (usec / p % 10) as u8, &mut n);
        }
        put(b')', &mut n);
        put(b' ', &mut n);
        for i in 0..self.iface_len {
            put(self.iface[i], &mut n);
        }
        put(b' ', &mut n);
        let width = if id > 0x7FF { 8 } else { 3 };
        for i in (0..width).rev() {
            put(HEX[((id >> (4 * i)) & 0xF) as usize], &mut n);
        }
        put(b'#', &mut n);
        for &b in data {
            put(HEX[usize::from(b >> 4)], &mut n);
            put(HEX[usize::from(b & 0xF)], &mut n);
        }
        put(b' ', &mut n);
        put(
            match dir {
                Direction::Rx => b'R',
                Direction::Tx => b'T',
            },
            &mut n,
        );
        put(b'\n', &mut n);
        self.out.write_all(&line[..n])
    }

    pub fn frame(&mut self, t_us: u64, f: &Frame, dir: Direction) -> io::Result<()> {
        self.write(t_us, f.id, f.bytes(), dir)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// One parsed log line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogLine {
    pub t_us: u64,
    /// The frame; its `id` keeps CAN_ERR_FLAG (0x2000_0000) for error frames.
    pub frame: Frame,
    pub dir: Option<Direction>,
}

/// Parses `(sec.usec) iface ID#DATA [R|T]`.
pub fn parse_line(line: &str) -> Option<LogLine> {
    let mut parts = line.split_whitespace();
    let ts = parts.next()?.strip_prefix('(')?.strip_suffix(')')?;
    let (sec, usec) = ts.split_once('.')?;
    let t_us = sec.parse::<u64>().ok()? * 1_000_000 + usec.get(..6)?.parse::<u64>().ok()?;
    let _iface = parts.next()?;
    let (id, data) = parts.next()?.split_once('#')?;
    let id = u32::from_str_radix(id, 16).ok()?;
    if data.len() % 2 != 0 || data.len() > 16 {
        return None;
    }
    let mut bytes = [0u8; 8];
    for (i, b) in bytes.iter_mut().enumerate().take(data.len() / 2) {
        *b = u8::from_str_radix(data.get(2 * i..2 * i + 2)?, 16).ok()?;
    }
    let dir = match parts.next() {
        Some("R") | Some("r") => Some(Direction::Rx),
        Some("T") | Some("t") => Some(Direction::Tx),
        _ => None,
    };
    Some(LogLine {
        t_us,
        frame: Frame::new(id, &bytes[..data.len() / 2]),
        dir,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip() {
        let dir = std::env::temp_dir().join(format!("wmr-log-{}", std::process::id()));
        let mut w = LogWriter::create(&dir, "vcan0").unwrap();
        w.write(
            1_702_467_600_000_123,
            0x110,
            &[0xAB, 0x01, 0xFF],
            Direction::Rx,
        )
        .unwrap();
        w.flush().unwrap();
        let text = std::fs::read_to_string(&dir).unwrap();
        assert_eq!(text, "(1702467600.000123) vcan0 110#AB01FF R\n");
        let l = parse_line(text.trim()).unwrap();
        assert_eq!(l.t_us, 1_702_467_600_000_123);
        assert_eq!(l.frame.bytes(), &[0xAB, 0x01, 0xFF]);
        assert_eq!(l.dir, Some(Direction::Rx));
        std::fs::remove_file(dir).ok();
    }
}
