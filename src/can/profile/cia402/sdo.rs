//! SDO (CiA 301 §7.2.4), expedited transfers only: every object this profile reads or writes
//! fits in 4 bytes. Client requests on 0x600 + node, server responses on 0x580 + node; an
//! abort carries its reason as a 32-bit code.

/// Client command specifiers (byte 0 of the request).
const CCS_DOWNLOAD_INITIATE: u8 = 1 << 5;
const CCS_UPLOAD_INITIATE: u8 = 2 << 5;
/// Server command specifiers.
const SCS_UPLOAD_INITIATE: u8 = 2 << 5;
const SCS_DOWNLOAD_INITIATE: u8 = 3 << 5;
const CS_ABORT: u8 = 4 << 5;

/// Abort codes (CiA 301 table 22) this profile uses.
pub(crate) mod abort {
    pub(crate) const COMMAND_SPECIFIER: u32 = 0x0504_0001;
    pub(crate) const READ_WRITE_ONLY: u32 = 0x0601_0001;
    pub(crate) const WRITE_READ_ONLY: u32 = 0x0601_0002;
    pub(crate) const NO_OBJECT: u32 = 0x0602_0000;
    pub(crate) const CANNOT_MAP: u32 = 0x0604_0041;
    pub(crate) const PDO_LENGTH: u32 = 0x0604_0042;
    pub(crate) const LENGTH_MISMATCH: u32 = 0x0607_0010;
    pub(crate) const NO_SUB: u32 = 0x0609_0011;
    pub(crate) const VALUE_RANGE: u32 = 0x0609_0030;
    pub(crate) const DEVICE_STATE: u32 = 0x0800_0022;
}

/// An object's address.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Address {
    pub index: u16,
    pub sub: u8,
}

/// What a client asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Request {
    /// Write `len` (1..=4) bytes of `value`.
    Download {
        at: Address,
        value: u32,
        len: u8,
    },
    Upload {
        at: Address,
    },
}

/// What a server answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Response {
    Downloaded { at: Address },
    Uploaded { at: Address, value: u32, len: u8 },
    Aborted { at: Address, code: u32 },
}

fn address(d: &[u8; 8]) -> Address {
    Address {
        index: u16::from_le_bytes([d[1], d[2]]),
        sub: d[3],
    }
}

fn header(cs: u8, at: Address) -> [u8; 8] {
    let [lo, hi] = at.index.to_le_bytes();
    [cs, lo, hi, at.sub, 0, 0, 0, 0]
}

fn with_value(mut d: [u8; 8], value: u32) -> [u8; 8] {
    d[4..].copy_from_slice(&value.to_le_bytes());
    d
}

/// Expedited, size indicated: bit 1 (e) and bit 0 (s), n = 4 − len in bits 2–3.
fn expedited(cs: u8, len: u8) -> u8 {
    let len = len.clamp(1, 4);
    cs | ((4 - len) << 2) | 0b11
}

/// An expedited frame's value and length from its command byte: with the size indicated
/// (bit 0), n = 4 − len in bits 2–3 and the unused bytes masked off; otherwise all 4 bytes.
fn expedited_value(cs: u8, value: u32) -> (u32, u8) {
    let len = if cs & 0b01 != 0 {
        4 - ((cs >> 2) & 0b11)
    } else {
        4
    };
    let mask = u32::MAX.checked_shr(32 - 8 * u32::from(len)).unwrap_or(0);
    (value & mask, len)
}

impl Request {
    pub(crate) fn encode(self) -> [u8; 8] {
        match self {
            Request::Download { at, value, len } => {
                with_value(header(expedited(CCS_DOWNLOAD_INITIATE, len), at), value)
            }
            Request::Upload { at } => header(CCS_UPLOAD_INITIATE, at),
        }
    }

    /// A request frame's payload; `Err(address, abort code)` for what this server does not
    /// support (segmented or block transfers, unknown specifiers), `None` when too short to
    /// name an object.
    pub(crate) fn decode(data: &[u8]) -> Option<Result<Request, (Address, u32)>> {
        let d: [u8; 8] = data.try_into().ok()?;
        let at = address(&d);
        let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        Some(match d[0] & 0xE0 {
            CCS_DOWNLOAD_INITIATE if d[0] & 0b10 != 0 => {
                let (value, len) = expedited_value(d[0], value);
                Ok(Request::Download { at, value, len })
            }
            CCS_UPLOAD_INITIATE => Ok(Request::Upload { at }),
            _ => Err((at, abort::COMMAND_SPECIFIER)),
        })
    }
}

impl Response {
    pub(crate) fn encode(self) -> [u8; 8] {
        match self {
            Response::Downloaded { at } => header(SCS_DOWNLOAD_INITIATE, at),
            Response::Uploaded { at, value, len } => {
                with_value(header(expedited(SCS_UPLOAD_INITIATE, len), at), value)
            }
            Response::Aborted { at, code } => with_value(header(CS_ABORT, at), code),
        }
    }

    /// A response frame's payload (`None`: not an expedited answer this client understands).
    pub(crate) fn decode(data: &[u8]) -> Option<Response> {
        let d: [u8; 8] = data.try_into().ok()?;
        let at = address(&d);
        let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        match d[0] & 0xE0 {
            SCS_DOWNLOAD_INITIATE => Some(Response::Downloaded { at }),
            SCS_UPLOAD_INITIATE if d[0] & 0b10 != 0 => {
                let (value, len) = expedited_value(d[0], value);
                Some(Response::Uploaded { at, value, len })
            }
            CS_ABORT => Some(Response::Aborted { at, code: value }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expedited_frames_are_those_of_cia_301() {
        let at = Address {
            index: 0x6060,
            sub: 0,
        };
        // Download 1 byte (0x2F), value 10.
        let d = Request::Download {
            at,
            value: 10,
            len: 1,
        }
        .encode();
        assert_eq!(d, [0x2F, 0x60, 0x60, 0x00, 10, 0, 0, 0]);
        assert_eq!(
            Request::decode(&d),
            Some(Ok(Request::Download {
                at,
                value: 10,
                len: 1
            }))
        );
        // Upload request 0x40; a 4-byte answer 0x43.
        assert_eq!(Request::Upload { at }.encode()[0], 0x40);
        let up = Response::Uploaded {
            at,
            value: 0x0002_0192,
            len: 4,
        }
        .encode();
        assert_eq!(up[0], 0x43);
        assert_eq!(
            Response::decode(&up),
            Some(Response::Uploaded {
                at,
                value: 0x0002_0192,
                len: 4
            })
        );
        assert_eq!(Response::Downloaded { at }.encode()[0], 0x60);
        let ab = Response::Aborted {
            at,
            code: abort::NO_OBJECT,
        }
        .encode();
        assert_eq!(ab, [0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x02, 0x06]);
        // Segmented download initiate (0x21) is refused; short frames are nothing.
        assert!(
            Request::decode(&[0x21, 0, 0x10, 0, 9, 0, 0, 0])
                .unwrap()
                .is_err()
        );
        assert_eq!(Request::decode(&[0x40, 0]), None);
    }
}
