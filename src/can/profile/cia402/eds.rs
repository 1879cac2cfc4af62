//! An EDS file (CiA 306: INI sections per object and sub-index) read into the object
//! dictionary the emulated drive serves: each entry's data type, access and default value
//! (`$NODEID+…` resolved). Only what a drive of this kind needs: VAR, ARRAY and RECORD objects
//! of the numeric types up to 32 bits.

use std::collections::BTreeMap;

/// A CiA 301 data type this dictionary holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    Bool,
    I8,
    I16,
    I32,
    U8,
    U16,
    U32,
}

impl DataType {
    fn of_code(code: u32) -> Option<DataType> {
        Some(match code {
            0x0001 => DataType::Bool,
            0x0002 => DataType::I8,
            0x0003 => DataType::I16,
            0x0004 => DataType::I32,
            0x0005 => DataType::U8,
            0x0006 => DataType::U16,
            0x0007 => DataType::U32,
            _ => return None,
        })
    }

    /// Size on the bus \[bytes\].
    pub fn bytes(self) -> usize {
        match self {
            DataType::Bool | DataType::I8 | DataType::U8 => 1,
            DataType::I16 | DataType::U16 => 2,
            DataType::I32 | DataType::U32 => 4,
        }
    }

    pub fn signed(self) -> bool {
        matches!(self, DataType::I8 | DataType::I16 | DataType::I32)
    }
}

/// One entry (index, sub-index) of the dictionary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Entry {
    pub index: u16,
    pub sub: u8,
    pub data_type: DataType,
    pub readable: bool,
    pub writable: bool,
    pub pdo_mappable: bool,
    /// The value as its little-endian raw bits (sign-extended types stored as two's complement
    /// in the low bytes).
    pub value: u32,
}

/// An EDS that cannot serve as this drive's dictionary.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EdsError {
    #[error("EDS line {line}: {reason}")]
    Syntax { line: usize, reason: String },
    #[error("EDS object {section}: {reason}")]
    Object { section: String, reason: String },
}

fn parse_int(text: &str, node_id: u8) -> Option<i64> {
    let t = text.trim();
    let upper = t.to_ascii_uppercase();
    if let Some(rest) = upper.strip_prefix("$NODEID") {
        let rest = rest.trim_start().strip_prefix('+').unwrap_or(rest).trim();
        let add = if rest.is_empty() {
            0
        } else {
            parse_int(rest, node_id)?
        };
        return Some(i64::from(node_id) + add);
    }
    if let Some(h) = upper.strip_prefix("0X") {
        i64::from_str_radix(h, 16).ok()
    } else if let Some(stripped) = upper.strip_prefix('-') {
        stripped.parse::<i64>().ok().map(|v| -v)
    } else {
        upper.parse().ok()
    }
}

/// The sections of an INI text: name → key → value (keys lower-cased).
fn sections(text: &str) -> Result<BTreeMap<String, BTreeMap<String, String>>, EdsError> {
    let mut out: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    let mut current: Option<String> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with(';') {
            continue;
        }
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            let name = name.trim().to_ascii_uppercase();
            out.entry(name.clone()).or_default();
            current = Some(name);
            continue;
        }
        let (k, v) = line.split_once('=').ok_or_else(|| EdsError::Syntax {
            line: i + 1,
            reason: "expected KEY=VALUE or [SECTION]".into(),
        })?;
        let section = current.as_ref().ok_or_else(|| EdsError::Syntax {
            line: i + 1,
            reason: "a key outside any section".into(),
        })?;
        out.entry(section.clone())
            .or_default()
            .insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
    }
    Ok(out)
}

fn entry(
    section: &str,
    keys: &BTreeMap<String, String>,
    index: u16,
    sub: u8,
    node_id: u8,
) -> Result<Entry, EdsError> {
    let err = |reason: &str| EdsError::Object {
        section: section.to_string(),
        reason: reason.to_string(),
    };
    let code = keys
        .get("datatype")
        .and_then(|d| parse_int(d, node_id))
        .ok_or_else(|| err("no DataType"))?;
    let data_type = u32::try_from(code)
        .ok()
        .and_then(DataType::of_code)
        .ok_or_else(|| err("a data type other than a number of up to 32 bits"))?;
    let access = keys
        .get("accesstype")
        .map(|a| a.to_ascii_lowercase())
        .ok_or_else(|| err("no AccessType"))?;
    let (readable, writable) = match access.as_str() {
        "ro" | "const" => (true, false),
        "wo" => (false, true),
        "rw" | "rwr" | "rww" => (true, true),
        _ => return Err(err("AccessType not ro, wo, rw, rwr, rww or const")),
    };
    let default = match keys.get("defaultvalue").map(|d| d.trim()) {
        None | Some("") => 0,
        Some(d) => parse_int(d, node_id).ok_or_else(|| err("DefaultValue is not a number"))?,
    };
    let bits = 8 * data_type.bytes() as u32;
    let fits = if data_type.signed() {
        let half = 1i64 << (bits - 1);
        (-half..half).contains(&default)
    } else {
        (0..(1i64 << bits)).contains(&default)
    };
    if !fits {
        return Err(err("DefaultValue does not fit its data type"));
    }
    Ok(Entry {
        index,
        sub,
        data_type,
        readable,
        writable,
        pdo_mappable: keys.get("pdomapping").is_some_and(|p| p.trim() == "1"),
        value: (default as u32)
            & if bits == 32 {
                u32::MAX
            } else {
                (1 << bits) - 1
            },
    })
}

/// Every entry of the EDS text for a drive at `node_id`, sorted by (index, sub-index).
pub(crate) fn parse(text: &str, node_id: u8) -> Result<Vec<Entry>, EdsError> {
    let sections = sections(text)?;
    let mut entries = Vec::new();
    for (name, keys) in &sections {
        let (idx, sub) = match name.split_once("SUB") {
            Some((i, s)) => (i, Some(s)),
            None => (name.as_str(), None),
        };
        let Ok(index) = u16::from_str_radix(idx, 16) else {
            continue; // FileInfo, DeviceInfo, …
        };
        if idx.len() != 4 {
            continue;
        }
        let object_type = keys.get("objecttype").and_then(|o| parse_int(o, node_id));
        match (sub, object_type) {
            (None, Some(0x8 | 0x9)) => {} // ARRAY/RECORD: its subs are sections of their own
            (None, _) => entries.push(entry(name, keys, index, 0, node_id)?),
            (Some(s), _) => {
                let sub = u8::from_str_radix(s, 16).map_err(|_| EdsError::Object {
                    section: name.clone(),
                    reason: "bad sub-index".into(),
                })?;
                entries.push(entry(name, keys, index, sub, node_id)?);
            }
        }
    }
    entries.sort_by_key(|e| (e.index, e.sub));
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drive_eds_resolves_node_ids_and_types() {
        let entries = parse(super::super::DRIVE_EDS, 3).unwrap();
        let get = |i: u16, s: u8| entries.iter().find(|e| e.index == i && e.sub == s).unwrap();
        assert_eq!(get(0x1800, 1).value, 0x183);
        assert_eq!(get(0x1400, 1).value, 0x203);
        assert_eq!(get(0x1000, 0).value, 0x0002_0192);
        assert_eq!(get(0x6071, 0).data_type, DataType::I16);
        assert!(get(0x6040, 0).writable && get(0x6040, 0).pdo_mappable);
        assert!(!get(0x6041, 0).writable);
        assert_eq!(get(0x605A, 0).value, 6);
        assert!(parse("[1000]\nDataType=0x0009\nAccessType=ro\n", 1).is_err());
        assert!(parse("junk", 1).is_err());
    }
}
