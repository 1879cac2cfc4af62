//! The SocketCAN adapter (socketcan crate): open with receive timestamps, error frames and
//! kernel filters for the ids the gateway uses, wait for a frame until an absolute deadline,
//! send. Ids keep their kind (standard or extended) both ways. Times are CLOCK_REALTIME µs,
//! the clock of SO_TIMESTAMPNS and of candump logs.

use std::io;

use socketcan::{
    CanDataFrame, CanFilter, CanFrame, CanSocket, EmbeddedFrame, ExtendedId, Id, Socket,
    SocketOptions, StandardId,
};

use super::{CanId, Frame};

/// CLOCK_REALTIME now \[µs\].
pub fn now_us() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid out-pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_REALTIME, &mut ts) };
    ts.tv_sec as u64 * 1_000_000 + ts.tv_nsec as u64 / 1000
}

fn timespec_of_us(t_us: u64) -> libc::timespec {
    libc::timespec {
        tv_sec: (t_us / 1_000_000) as libc::time_t,
        tv_nsec: ((t_us % 1_000_000) * 1000) as libc::c_long,
    }
}

/// Sleeps until the absolute CLOCK_REALTIME time `t_us`.
pub fn sleep_until_us(t_us: u64) {
    let ts = timespec_of_us(t_us);
    // SAFETY: valid pointers; EINTR just returns early.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_REALTIME,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
}

/// What an error frame reports, as far as the gateway acts on it (decoded by socketcan's
/// typed `CanError`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BusError {
    /// The controller went bus-off.
    BusOff,
    /// A controller problem (error warning or passive, overflow).
    Controller,
    /// The controller restarted after a bus-off.
    Restarted,
    /// Any other error class (protocol violation, no ack, …): counted, not acted on.
    Other,
}

impl BusError {
    fn of(frame: socketcan::CanErrorFrame) -> BusError {
        // `into_error` holds up to two causes inline; a frame with three or more (rare: only
        // some controllers report that many at once) allocates once.
        let e = frame.into_error();
        if e.is_bus_off() {
            BusError::BusOff
        } else if e.controller().is_some() {
            BusError::Controller
        } else if e
            .causes()
            .any(|c| matches!(c, socketcan::ErrorCause::Restarted))
        {
            BusError::Restarted
        } else {
            BusError::Other
        }
    }
}

/// An error frame: what it means, and its id bits (CAN_ERR_FLAG | class) and data for the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ErrorFrame {
    /// What it means.
    pub error: BusError,
    /// Its id: CAN_ERR_FLAG | the error class bits.
    pub id_bits: u32,
    /// Its data (the error's details).
    pub data: [u8; 8],
}

/// What waiting on the bus gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rx {
    /// A frame and its kernel receive time \[µs\].
    Frame(u64, Frame),
    /// An error frame and its receive time \[µs\].
    Error(u64, ErrorFrame),
    /// The deadline passed.
    Deadline,
}

/// The kernel filter passing data frames on exactly `id` (its kind included).
fn filter_of(id: CanId) -> CanFilter {
    const EFF: u32 = libc::CAN_EFF_FLAG;
    const RTR: u32 = libc::CAN_RTR_FLAG;
    match id {
        CanId::Standard(i) => CanFilter::new(u32::from(i), EFF | RTR | libc::CAN_SFF_MASK),
        CanId::Extended(i) => CanFilter::new(i | EFF, EFF | RTR | libc::CAN_EFF_MASK),
    }
}

fn socketcan_id(id: CanId) -> Option<Id> {
    match id {
        CanId::Standard(i) => StandardId::new(i).map(Id::Standard),
        CanId::Extended(i) => ExtendedId::new(i).map(Id::Extended),
    }
}

fn frame_of(d: &CanDataFrame) -> Frame {
    let id = match d.id() {
        Id::Standard(s) => CanId::Standard(s.as_raw()),
        Id::Extended(e) => CanId::Extended(e.as_raw()),
    };
    Frame::new(id, d.data())
}

/// A raw SocketCAN socket on one interface, with kernel receive time stamps (SO_TIMESTAMPNS).
pub struct Bus {
    sock: CanSocket,
}

impl Bus {
    /// Opens `iface` for every data frame (an observer's view).
    pub fn open(iface: &str) -> io::Result<Bus> {
        Self::open_filtered(iface, None)
    }

    /// Opens `iface`; with `only`, the kernel passes data frames on exactly those ids (both
    /// kinds kept apart) and error frames, nothing else.
    pub fn open_filtered(iface: &str, only: Option<&[CanId]>) -> io::Result<Bus> {
        let sock = CanSocket::open(iface)?;
        sock.set_recv_timestamp(true)?;
        sock.set_error_filter_accept_all()?;
        if let Some(ids) = only {
            let filters: Vec<CanFilter> = ids.iter().map(|&i| filter_of(i)).collect();
            if filters.is_empty() {
                sock.set_filter_drop_all()?;
            } else {
                sock.set_filters(&filters)?;
            }
        }
        sock.set_nonblocking(true)?;
        Ok(Bus { sock })
    }

    /// Waits for one frame until the absolute time `deadline_us`.
    pub fn recv_until(&self, deadline_us: u64) -> io::Result<Rx> {
        use std::os::fd::AsRawFd;
        loop {
            match self.sock.read_frame_with_timestamps() {
                Ok((frame, ts)) => {
                    let t_us = ts
                        .socket
                        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                        .map(|d| d.as_micros() as u64)
                        .unwrap_or_else(now_us);
                    return Ok(match frame {
                        CanFrame::Data(d) => Rx::Frame(t_us, frame_of(&d)),
                        CanFrame::Error(e) => {
                            let mut data = [0; 8];
                            for (d, b) in data.iter_mut().zip(e.data()) {
                                *d = *b;
                            }
                            let id_bits = libc::CAN_ERR_FLAG | e.error_bits();
                            Rx::Error(
                                t_us,
                                ErrorFrame {
                                    error: BusError::of(e),
                                    id_bits,
                                    data,
                                },
                            )
                        }
                        CanFrame::Remote(_) => continue,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(e),
            }
            let now = now_us();
            if now >= deadline_us {
                return Ok(Rx::Deadline);
            }
            let wait = deadline_us - now;
            let ts = timespec_of_us(wait);
            let mut pfd = libc::pollfd {
                fd: self.sock.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd, valid timeout, no signal mask.
            let r = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
            if r < 0 {
                let e = io::Error::last_os_error();
                if e.kind() != io::ErrorKind::Interrupted {
                    return Err(e);
                }
                return Ok(Rx::Deadline);
            }
            if r == 0 {
                return Ok(Rx::Deadline);
            }
            if pfd.revents & (libc::POLLERR | libc::POLLHUP | libc::POLLNVAL) != 0
                && pfd.revents & libc::POLLIN == 0
            {
                return Err(io::Error::from_raw_os_error(libc::ENETDOWN));
            }
        }
    }

    /// Sends one frame once (never retried: a command that cannot go now is dropped, so an old
    /// torque never goes out late).
    pub fn send(&self, f: &Frame) -> io::Result<()> {
        let frame = socketcan_id(f.id)
            .and_then(|id| CanDataFrame::new(id, f.bytes()))
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "bad frame"))?;
        self.sock.write_frame(&frame)
    }
}

impl BusError {
    /// What a logged error frame (CAN_ERR_FLAG | class bits, data) reports; `None` when the
    /// bits do not make an error frame.
    pub fn from_logged(id_bits: u32, data: &[u8; 8]) -> Option<BusError> {
        socketcan::CanErrorFrame::new_error(id_bits & libc::CAN_ERR_MASK, data)
            .ok()
            .map(BusError::of)
    }
}
