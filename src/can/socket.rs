//! The SocketCAN adapter (socketcan crate): open with receive timestamps and error frames,
//! wait for a frame until an absolute deadline, send. Times are CLOCK_REALTIME µs, the clock
//! of SO_TIMESTAMPNS and of candump logs.

use std::io;

use socketcan::{
    CanDataFrame, CanFrame, CanSocket, EmbeddedFrame, Frame as _, Socket, SocketOptions, StandardId,
};

use super::Frame;

/// CLOCK_REALTIME now [µs].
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

/// What waiting on the bus gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rx {
    Frame(u64, Frame),
    /// An error frame: its CAN ID's error class bits (CAN_ERR_*) and data.
    Error(u64, u32, [u8; 8]),
    /// The deadline passed.
    Deadline,
}

pub const CAN_ERR_BUSOFF: u32 = 0x40;
pub const CAN_ERR_CRTL: u32 = 0x04;

pub struct Bus {
    sock: CanSocket,
}

impl Bus {
    pub fn open(iface: &str) -> io::Result<Bus> {
        let sock = CanSocket::open(iface)?;
        sock.set_recv_timestamp(true)?;
        sock.set_error_filter_accept_all()?;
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
                        CanFrame::Data(d) => {
                            Rx::Frame(t_us, Frame::new(d.raw_id() & 0x1FFF_FFFF, d.data()))
                        }
                        CanFrame::Error(e) => {
                            let mut data = [0; 8];
                            data[..e.data().len()].copy_from_slice(e.data());
                            Rx::Error(t_us, e.error_bits(), data)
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
        let id = StandardId::new(f.id as u16)
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not an 11-bit ID"))?;
        let frame = CanDataFrame::new(id, f.bytes())
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "bad frame"))?;
        self.sock.write_frame(&frame)
    }
}
