//! TensorBoard's event files: TFRecord records, each holding one `Event` protocol buffer with
//! scalar summaries — the file format TensorBoard, tbparse and TensorFlow's readers load from a
//! run's folder (`events.out.tfevents.*`).
//!
//! A record is
//!
//! ```text
//! u64 length (little-endian) · u32 masked CRC-32C of those 8 bytes · data · u32 masked CRC-32C of data
//! ```
//!
//! where the mask is TFRecord's: `((c >> 15) | (c << 17)) + 0xa282ead8` (mod 2³²), which keeps
//! the CRC of bytes that themselves hold CRCs from being degenerate.
//!
//! The data is an `Event` (tensorflow/core/util/event.proto) with the few fields scalars need:
//! `wall_time` (field 1, double, seconds since the Unix epoch), `step` (2, int64),
//! `file_version` (3, string: the first record of a file says `brain.Event:2`) or `summary` (5, a
//! `Summary`: repeated `value` (1), each a `Summary.Value` with `tag` (1, string) and
//! `simple_value` (2, float)). Five fields are encoded by hand here rather than with a protobuf
//! stack; [`decode`] reads back what [`scalars_event`] writes (and skips any other field).

use crate::error::{Error, Result};

/// The `file_version` of the first event of a file (what TensorFlow's writers put there).
pub const FILE_VERSION: &str = "brain.Event:2";

/// TFRecord's masked CRC-32C of `bytes`.
pub fn masked_crc32c(bytes: &[u8]) -> u32 {
    let c = crc32c::crc32c(bytes);
    c.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// Append one TFRecord record holding `data` to `out`.
pub fn push_record(out: &mut Vec<u8>, data: &[u8]) {
    let len = (data.len() as u64).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc32c(data).to_le_bytes());
}

/// The records of a TFRecord file's bytes, each checked against its two CRCs. A record cut
/// short at the end (a writer killed mid-record) is an error, as is a CRC that does not match.
pub fn records(bytes: &[u8]) -> Result<Vec<&[u8]>> {
    let mut out = Vec::new();
    let mut at = 0usize;
    let bad = |at: usize, what: &str| Error::bad_input(format!("TFRecord at byte {at}: {what}"));
    while at < bytes.len() {
        let head = bytes
            .get(at..at + 12)
            .ok_or_else(|| bad(at, "length cut short"))?;
        let (len, crc) = head.split_at(8);
        if masked_crc32c(len) != u32::from_le_bytes(crc.try_into().unwrap()) {
            return Err(bad(at, "the CRC of the length does not match"));
        }
        let n = u64::from_le_bytes(len.try_into().unwrap()) as usize;
        let body = at + 12;
        let data = bytes
            .get(body..body.saturating_add(n))
            .ok_or_else(|| bad(at, "data cut short"))?;
        let crc = bytes
            .get(body + n..body + n + 4)
            .ok_or_else(|| bad(at, "data CRC cut short"))?;
        if masked_crc32c(data) != u32::from_le_bytes(crc.try_into().unwrap()) {
            return Err(bad(at, "the CRC of the data does not match"));
        }
        out.push(data);
        at = body + n + 4;
    }
    Ok(out)
}

/// Protocol-buffer wire types used here.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LEN: u8 = 2;
const FIXED32: u8 = 5;

fn key(field: u8, wire: u8) -> u8 {
    // Every field number here is below 16, so its key is one byte.
    (field << 3) | wire
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn bytes_field(out: &mut Vec<u8>, field: u8, b: &[u8]) {
    out.push(key(field, LEN));
    varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

fn event_head(wall_time: f64, step: i64) -> Vec<u8> {
    let mut e = vec![key(1, FIXED64)];
    e.extend_from_slice(&wall_time.to_le_bytes());
    if step != 0 {
        // proto3 leaves a zero scalar out; an int64 is its two's complement as a varint.
        e.push(key(2, VARINT));
        varint(&mut e, step as u64);
    }
    e
}

/// The first event of a file: `wall_time` and `file_version` [`FILE_VERSION`].
pub fn file_version_event(wall_time: f64) -> Vec<u8> {
    let mut e = event_head(wall_time, 0);
    bytes_field(&mut e, 3, FILE_VERSION.as_bytes());
    e
}

/// An event at `step` (TensorBoard's x axis) and `wall_time` (s since the Unix epoch) holding one
/// scalar summary value per `(tag, value)`.
pub fn scalars_event(wall_time: f64, step: i64, values: &[(&str, f32)]) -> Vec<u8> {
    let mut summary = Vec::new();
    for (tag, v) in values {
        let mut value = Vec::new();
        bytes_field(&mut value, 1, tag.as_bytes());
        value.push(key(2, FIXED32));
        value.extend_from_slice(&v.to_le_bytes());
        bytes_field(&mut summary, 1, &value);
    }
    let mut e = event_head(wall_time, step);
    bytes_field(&mut e, 5, &summary);
    e
}

/// What [`decode`] reads from an event.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Event {
    pub wall_time: f64,
    pub step: i64,
    pub file_version: Option<String>,
    /// The summary's scalar values, in order.
    pub scalars: Vec<(String, f32)>,
}

/// One protobuf field: its number and its payload (a varint's value, or a slice).
enum Field<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Fixed32([u8; 4]),
    Bytes(&'a [u8]),
}

fn fields(mut b: &[u8]) -> Result<Vec<(u64, Field<'_>)>> {
    let bad = || Error::bad_input("event: malformed protocol buffer");
    fn read_varint(b: &mut &[u8]) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&byte, rest) = b.split_first()?;
            *b = rest;
            v |= u64::from(byte & 0x7f) << shift;
            if byte < 0x80 {
                return Some(v);
            }
        }
        None
    }
    let mut out = Vec::new();
    while !b.is_empty() {
        let k = read_varint(&mut b).ok_or_else(bad)?;
        let f = match (k & 7) as u8 {
            VARINT => Field::Varint(read_varint(&mut b).ok_or_else(bad)?),
            FIXED64 => {
                let (x, rest) = b.split_at_checked(8).ok_or_else(bad)?;
                b = rest;
                Field::Fixed64(x.try_into().unwrap())
            }
            FIXED32 => {
                let (x, rest) = b.split_at_checked(4).ok_or_else(bad)?;
                b = rest;
                Field::Fixed32(x.try_into().unwrap())
            }
            LEN => {
                let n = read_varint(&mut b).ok_or_else(bad)? as usize;
                let (x, rest) = b.split_at_checked(n).ok_or_else(bad)?;
                b = rest;
                Field::Bytes(x)
            }
            _ => return Err(bad()),
        };
        out.push((k >> 3, f));
    }
    Ok(out)
}

/// Read an event's wall time, step, file version and scalar values (other fields are skipped).
pub fn decode(data: &[u8]) -> Result<Event> {
    let text = |b: &[u8]| {
        String::from_utf8(b.to_vec()).map_err(|_| Error::bad_input("event: a string is not UTF-8"))
    };
    let mut e = Event::default();
    for (n, f) in fields(data)? {
        match (n, f) {
            (1, Field::Fixed64(x)) => e.wall_time = f64::from_le_bytes(x),
            (2, Field::Varint(x)) => e.step = x as i64,
            (3, Field::Bytes(x)) => e.file_version = Some(text(x)?),
            (5, Field::Bytes(summary)) => {
                for (n, f) in fields(summary)? {
                    let (1, Field::Bytes(value)) = (n, f) else {
                        continue;
                    };
                    let (mut tag, mut v) = (None, None);
                    for (n, f) in fields(value)? {
                        match (n, f) {
                            (1, Field::Bytes(x)) => tag = Some(text(x)?),
                            (2, Field::Fixed32(x)) => v = Some(f32::from_le_bytes(x)),
                            _ => {}
                        }
                    }
                    if let (Some(t), Some(v)) = (tag, v) {
                        e.scalars.push((t, v));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_and_its_mask_match_the_published_values() {
        // The check value of CRC-32C (RFC 3720's polynomial) over "123456789".
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        // The mask by hand: rotate right by 15 (0x2507c60d), add 0xa282ead8. The masked values
        // are also what TensorBoard's own Python implementation gives
        // (tensorboard.compat.tensorflow_stub.pywrap_tensorflow.masked_crc32c).
        let c: u32 = 0xe306_9283;
        assert_eq!(c.rotate_right(15), 0x2507_c60d);
        assert_eq!(masked_crc32c(b"123456789"), 0xc78a_b0e5);
        assert_eq!(masked_crc32c(&3u64.to_le_bytes()), 0x0e49_99b0);
        assert_eq!(masked_crc32c(b"abc"), 0x21f1_576e);
    }

    #[test]
    fn a_record_is_length_crc_data_crc_and_reads_back() {
        let mut f = Vec::new();
        push_record(&mut f, b"abc");
        push_record(&mut f, b"");
        assert_eq!(&f[..8], &3u64.to_le_bytes());
        assert_eq!(&f[8..12], &masked_crc32c(&3u64.to_le_bytes()).to_le_bytes());
        assert_eq!(&f[12..15], b"abc");
        assert_eq!(&f[15..19], &masked_crc32c(b"abc").to_le_bytes());
        assert_eq!(f.len(), 19 + 16);
        assert_eq!(records(&f).unwrap(), vec![&b"abc"[..], &b""[..]]);
        // A flipped data byte, and a file cut mid-record, are errors.
        let mut g = f.clone();
        g[13] ^= 1;
        assert!(records(&g).unwrap_err().message.contains("CRC of the data"));
        assert!(records(&f[..17]).unwrap_err().message.contains("cut short"));
    }

    #[test]
    fn events_encode_to_the_hand_computed_protocol_buffer() {
        // file_version event at wall time 1.0: 09 <1.0 as f64 LE> 1a 0d "brain.Event:2".
        let mut want = vec![0x09];
        want.extend_from_slice(&1.0f64.to_le_bytes());
        want.extend_from_slice(&[0x1a, 0x0d]);
        want.extend_from_slice(b"brain.Event:2");
        assert_eq!(file_version_event(1.0), want);
        // step 300 (varint ac 02), one value: tag "a/b", simple_value 0.5 (f32 00 00 00 3f).
        // Value: 0a 03 'a' '/' 'b' 15 00 00 00 3f (10 bytes); Summary: 0a 0a <Value> (12 bytes).
        let mut want = vec![0x09];
        want.extend_from_slice(&2.5f64.to_le_bytes());
        want.extend_from_slice(&[0x10, 0xac, 0x02, 0x2a, 0x0c, 0x0a, 0x0a, 0x0a, 0x03]);
        want.extend_from_slice(b"a/b");
        want.extend_from_slice(&[0x15, 0x00, 0x00, 0x00, 0x3f]);
        assert_eq!(scalars_event(2.5, 300, &[("a/b", 0.5)]), want);
        let e = decode(&want).unwrap();
        assert_eq!(
            e,
            Event {
                wall_time: 2.5,
                step: 300,
                file_version: None,
                scalars: vec![("a/b".into(), 0.5)]
            }
        );
        let e = decode(&scalars_event(0.0, 1 << 40, &[("x", -1.0), ("y", 3.0)])).unwrap();
        assert_eq!(e.step, 1 << 40);
        assert_eq!(e.scalars, vec![("x".into(), -1.0), ("y".into(), 3.0)]);
        assert_eq!(
            decode(&file_version_event(7.0)).unwrap().file_version.as_deref(),
            Some(FILE_VERSION)
        );
        assert!(decode(&[0x0a, 0x05, 0x01]).is_err());
    }
}
