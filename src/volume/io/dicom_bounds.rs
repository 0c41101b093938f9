//! Checks on a DICOM file's pixel data before anything is allocated or decoded from what the
//! file claims, so a hostile file gets one clear error instead of exhausting memory, hanging
//! or making a decoder panic (the DICOM reader, [`super::dicom`], calls them):
//!
//! * **Declared lengths** ([`declared_lengths`]): every element of the data set, the top-level
//!   PixelData (7FE0,0010) and, when it is encapsulated (undefined length, PS3.5 A.4), each of its
//!   items included, must fit in the bytes left in the file. A parser that trusts a length
//!   allocates it first (an 800-byte file claiming 0xFFFFFFF0 bytes made 4.2 GB). The walk reads
//!   element headers only and seeks past the values (PS3.5 7.1, 7.5: sequences and items of
//!   undefined length are followed to their delimiters), so it costs a few reads.
//! * **Frame count** ([`frames_fit`]): NumberOfFrames frames of Rows × Columns samples must fit
//!   in the file: uncompressed, exactly (`frames × frame bytes ≤ file length`); encapsulated,
//!   at least one 8-byte item per frame; deflated, within deflate's largest ratio (1032:1).
//!   The per-frame tables the reader builds are then bounded by the file's size too
//!   (`NumberOfFrames = 2³² − 1` on a 1 × 1 image asked for 206 GB).
//! * **JPEG frames** ([`jpeg_frame`]): each frame's start-of-frame header (ITU T.81 B.2.2) must
//!   describe the image the DICOM header does: Columns × Rows, one component, and a precision
//!   that fits BitsAllocated (8 bits in an 8-bit file, 9 to 16 in a 16-bit one: an 8-bit JPEG
//!   in a `BitsAllocated 16` file would otherwise be read as byte pairs; pydicom refuses it).
//!   A SOF claiming 65535 × 65535 made the JPEG decoder allocate gigabytes.
//! * **RLE frames** ([`rle_frame`]): the 64-byte RLE header (PS3.5 G.5) must give one segment
//!   per byte of a sample, each starting inside the fragment, in order, the first at byte 64;
//!   dicom-rs's RLE decoder panics on an empty, garbage or truncated header.

/// DICOM's encapsulated item tag (FFFE,E000) and sequence delimiter (FFFE,E0DD).
const ITEM: u32 = 0xFFFE_E000;
const DELIMITER: u32 = 0xFFFE_E0DD;

/// How the data set is encoded, for reading element headers by hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    ExplicitLittle,
    ImplicitLittle,
    ExplicitBig,
    /// Deflated: the data set is compressed, its bytes cannot be scanned.
    Deflated,
}

impl Encoding {
    /// The encoding a transfer syntax UID names (the encapsulated ones are explicit VR little
    /// endian, PS3.5 A.4).
    pub fn of(ts: &str) -> Encoding {
        match ts {
            "1.2.840.10008.1.2" => Encoding::ImplicitLittle,
            "1.2.840.10008.1.2.2" => Encoding::ExplicitBig,
            "1.2.840.10008.1.2.1.99" => Encoding::Deflated,
            _ => Encoding::ExplicitLittle,
        }
    }
}

/// What is wrong with the declared lengths, for the reader's error.
#[derive(Debug, PartialEq, Eq)]
pub struct TooLong {
    /// What claims the bytes (`PixelData (7FE0,0010)`, `PixelData item 3`).
    pub what: String,
    pub claimed: u64,
    pub left: u64,
}

fn u32_at(b: &[u8], i: usize, big: bool) -> Option<u32> {
    let w: [u8; 4] = b.get(i..i + 4)?.try_into().ok()?;
    Some(if big {
        u32::from_be_bytes(w)
    } else {
        u32::from_le_bytes(w)
    })
}

/// VRs whose explicit-VR header has a 16-bit length (PS3.5 7.1.2, Table 7.1-2). Every other
/// VR, an unknown one included, has two reserved bytes and a 32-bit length: dicom-rs reads an
/// unknown VR as UN, so the walk must too, or it would lose its place where the parser does not.
const SHORT_VRS: [&[u8; 2]; 21] = [
    b"AE", b"AS", b"AT", b"CS", b"DA", b"DS", b"DT", b"FL", b"FD", b"IS", b"LO", b"LT", b"PN",
    b"SH", b"SL", b"SS", b"ST", b"TM", b"UI", b"UL", b"US",
];

/// A stream that can only be read forward (an inflated data set) as `Read + Seek` for the
/// walker: a forward seek reads and drops the bytes, so a value is checked to be there without
/// being kept; a seek past the end is `UnexpectedEof`, with the position at the end.
struct Forward<R> {
    r: R,
    pos: u64,
}

impl<R: std::io::Read> std::io::Read for Forward<R> {
    fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> {
        let n = self.r.read(b)?;
        self.pos += n as u64;
        Ok(n)
    }
}

impl<R: std::io::Read> std::io::Seek for Forward<R> {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        use std::io::{Error, ErrorKind, SeekFrom};
        let target = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
            SeekFrom::End(_) => None,
        };
        let Some(target) = target.filter(|&t| t >= self.pos) else {
            return Err(Error::from(ErrorKind::Unsupported));
        };
        let want = target - self.pos;
        let got = std::io::copy(
            &mut std::io::Read::take(&mut self.r, want),
            &mut std::io::sink(),
        )?;
        self.pos += got;
        if got < want {
            return Err(Error::from(ErrorKind::UnexpectedEof));
        }
        Ok(self.pos)
    }
}

/// Reads data elements' headers from a data set, skipping their values (a seek, never an
/// allocation): the structure PS3.5 7.1 and 7.5 define, enough to find where the top-level
/// PixelData is and whether every declared length fits.
struct Walker<R> {
    r: R,
    enc: Encoding,
    len: u64,
}

/// One element header: tag as (group << 16 | element), VR (explicit only), length.
struct Head {
    tag: u32,
    vr: [u8; 2],
    len: u32,
}

impl<R: std::io::Read + std::io::Seek> Walker<R> {
    fn pos(&mut self) -> std::io::Result<u64> {
        self.r.stream_position()
    }

    fn read<const N: usize>(&mut self) -> std::io::Result<[u8; N]> {
        let mut b = [0u8; N];
        self.r.read_exact(&mut b)?;
        Ok(b)
    }

    fn u16(&mut self, big: bool) -> std::io::Result<u16> {
        let b = self.read::<2>()?;
        Ok(if big {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        })
    }

    fn u32(&mut self, big: bool) -> std::io::Result<u32> {
        let b = self.read::<4>()?;
        Ok(if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    /// The next element header; items and delimiters (group FFFE) have no VR.
    fn head(&mut self) -> std::io::Result<Head> {
        let big = self.enc == Encoding::ExplicitBig;
        let group = self.u16(big)?;
        let element = self.u16(big)?;
        let tag = (group as u32) << 16 | element as u32;
        if group == 0xFFFE {
            // items and delimiters are little-endian in little-endian syntaxes
            let len = self.u32(big)?;
            return Ok(Head {
                tag,
                vr: *b"  ",
                len,
            });
        }
        if self.enc == Encoding::ImplicitLittle {
            let len = self.u32(big)?;
            return Ok(Head {
                tag,
                vr: implicit_vr(tag),
                len,
            });
        }
        let vr = self.read::<2>()?;
        let len = if SHORT_VRS.iter().any(|v| **v == vr) {
            self.u16(big)? as u32
        } else {
            self.read::<2>()?;
            self.u32(big)?
        };
        Ok(Head { tag, vr, len })
    }

    /// Skips `n` bytes of value, refusing a length past the end of the file.
    fn skip(&mut self, n: u32, what: impl Fn() -> String) -> Result<(), Stop> {
        let at = self.pos()?;
        let left = self.len.saturating_sub(at);
        if n as u64 > left {
            return Err(Stop::TooLong(TooLong {
                what: what(),
                claimed: n as u64,
                left,
            }));
        }
        match self.r.seek(std::io::SeekFrom::Current(n as i64)) {
            // a forward-only stream (inflated) ends or breaks inside the value: it claims what
            // is not there (dicom-object allocates the claim before it reads, so a corrupt
            // deflate stream after the claim is no defence)
            Err(_) if self.len == u64::MAX => Err(Stop::TooLong(TooLong {
                what: what(),
                claimed: n as u64,
                left: self.pos()?.saturating_sub(at),
            })),
            r => r.map(|_| ()).map_err(Stop::from),
        }
    }

    /// Walks the items of a sequence up to its delimiter (FFFE,E0DD) or, for a sequence of
    /// defined length, to byte `end`; each item's elements are walked too (`depth`: nesting).
    fn items(&mut self, depth: usize, end: Option<u64>) -> Result<(), Stop> {
        loop {
            if end.is_some_and(|e| self.pos().is_ok_and(|p| p >= e)) {
                return Ok(());
            }
            let h = self.head()?;
            match h.tag {
                DELIMITER => return Ok(()),
                ITEM if h.len == u32::MAX => self.elements(depth + 1, None)?,
                ITEM => {
                    let at = self.pos()?;
                    let left = self.len.saturating_sub(at);
                    if h.len as u64 > left {
                        return Err(Stop::TooLong(TooLong {
                            what: "a sequence item".into(),
                            claimed: h.len as u64,
                            left,
                        }));
                    }
                    self.elements(depth + 1, Some(at + h.len as u64))?;
                    self.r.seek(std::io::SeekFrom::Start(at + h.len as u64))?;
                }
                _ => return Err(Stop::Structure),
            }
        }
    }

    /// Walks elements up to an item delimiter (FFFE,E00D) (`end` None, in an item of undefined
    /// length) or to byte `end`; sequences (VR SQ, or any undefined length) are walked into,
    /// other values skipped.
    fn elements(&mut self, depth: usize, end: Option<u64>) -> Result<(), Stop> {
        if depth > MAX_DEPTH {
            return Err(Stop::TooLong(TooLong {
                what: "a sequence".into(),
                claimed: depth as u64,
                left: MAX_DEPTH as u64,
            }));
        }
        loop {
            if end.is_some_and(|e| self.pos().is_ok_and(|p| p >= e)) {
                return Ok(());
            }
            let h = self.head()?;
            if end.is_none() && h.tag == 0xFFFE_E00D {
                return Ok(());
            }
            self.value(&h, depth)?;
        }
    }

    /// Walks or skips the value of element `h`.
    fn value(&mut self, h: &Head, depth: usize) -> Result<(), Stop> {
        if h.len == u32::MAX {
            return self.items(depth, None);
        }
        if &h.vr == b"SQ" {
            let at = self.pos()?;
            let left = self.len.saturating_sub(at);
            if h.len as u64 > left {
                let tag = h.tag;
                return Err(Stop::TooLong(TooLong {
                    what: format!("sequence ({:04X},{:04X})", tag >> 16, tag & 0xFFFF),
                    claimed: h.len as u64,
                    left,
                }));
            }
            self.items(depth, Some(at + h.len as u64))?;
            self.r.seek(std::io::SeekFrom::Start(at + h.len as u64))?;
            return Ok(());
        }
        let tag = h.tag;
        self.skip(consumed(h), || {
            format!("element ({:04X},{:04X})", tag >> 16, tag & 0xFFFF)
        })
    }
}

/// The VR dicom-parser gives an implicit-VR element (PS3.5 7.1.3): OW for PixelData and
/// overlay data, else the standard dictionary's (PS3.6), else UN. The walk needs it to walk a
/// sequence of defined length as the parser does, and to read numbers as it does.
fn implicit_vr(tag: u32) -> [u8; 2] {
    use dicom_core::dictionary::{DataDictionary, DataDictionaryEntry};
    if tag == 0x7FE0_0010 || (tag >> 24 == 0x60 && tag & 0xFFFF == 0x3000) {
        return *b"OW";
    }
    let t = dicom_core::Tag((tag >> 16) as u16, tag as u16);
    dicom_dictionary_std::StandardDataDictionary
        .by_tag(t)
        .map_or(*b"UN", |e| e.vr().relaxed().to_bytes())
}

/// The bytes dicom-parser reads for the value of `h`: a value of numbers (US, SS, UL, FL, FD,
/// AT, OW, …) is read as `len / size` whole numbers, so a length that is not a multiple of the
/// number's size leaves the rest unread, and the next header starts there (a fuzzed
/// `(0020,000D) SL` of 42 bytes shifted the parser 2 bytes, into a length of 775 MB). The walk
/// follows the parser, not the standard, so that it sees the lengths the parser will allocate.
fn consumed(h: &Head) -> u32 {
    let size = match &h.vr {
        b"US" | b"OW" | b"SS" => 2,
        b"AT" | b"FL" | b"OF" | b"SL" | b"OL" | b"UL" => 4,
        b"FD" | b"OD" | b"SV" | b"OV" | b"UV" => 8,
        _ => 1,
    };
    h.len - h.len % size
}

/// The deepest nesting of sequences read (items within items): dicom-object parses them by
/// recursion, and 5 000 levels overflowed a worker thread's stack.
pub const MAX_DEPTH: usize = 64;

/// Why a walk stopped early: a declared length past the end of the file, a structure the walk
/// does not follow (left to the parser, which names it), or a read error.
enum Stop {
    TooLong(TooLong),
    Structure,
    Io,
}

impl From<std::io::Error> for Stop {
    fn from(_: std::io::Error) -> Stop {
        Stop::Io
    }
}

impl<R: std::io::Read + std::io::Seek> Walker<R> {
    /// Walks the top-level data set from here to the end of the file: every element's value
    /// is skipped or walked into, PixelData's own value or (encapsulated) items skipped, and
    /// the elements after PixelData too (dicom-object reads them when it reads the pixels: a
    /// fuzzed element after PixelData claiming 4 GB was allocated). The end of the file ends
    /// the walk.
    fn data_set(&mut self) -> Result<(), Stop> {
        loop {
            let h = self.head()?;
            if h.tag != 0x7FE0_0010 {
                self.value(&h, 0)?;
                continue;
            }
            if h.len != u32::MAX {
                self.skip(consumed(&h), || "PixelData (7FE0,0010)".into())?;
                continue;
            }
            // encapsulated: the offset table and the fragments, each an item
            let mut k = 0usize;
            loop {
                let i = self.head()?;
                match i.tag {
                    DELIMITER => break,
                    ITEM => self.skip(i.len, || {
                        if k == 0 {
                            "PixelData's offset table item".into()
                        } else {
                            format!("PixelData fragment {k}")
                        }
                    })?,
                    _ => return Err(Stop::Structure),
                }
                k += 1;
            }
        }
    }
}

/// Walks the data set of `r` (a file of `len` bytes, positioned after the 128-byte preamble and
/// `DICM`; positions and `len` both count from the file's start) and checks that every declared
/// length in the data set (PixelData's items and the elements after it included) fits in the file
/// (module documentation). The file meta group (group 0002) is always explicit VR little endian
/// (PS3.10 7.1); the data set after it is in `enc`. A deflated data set (PS3.5 A.5: raw deflate of
/// an explicit VR little endian data set) is inflated as a stream and walked as it comes, each
/// value read and dropped, so a length is checked against the inflated bytes that are really there,
/// in constant memory (dicom-object would allocate it first: a fuzzed deflated file claiming 1.9 GB
/// reached 1.9 GB of RSS).
pub fn declared_lengths<R: std::io::Read + std::io::Seek>(r: R, len: u64) -> Result<(), TooLong> {
    let mut w = Walker {
        r,
        enc: Encoding::ExplicitLittle,
        len,
    };
    // the meta group, explicit little endian, with the transfer syntax of the rest. Where it
    // starts with its group length (0002,0000), dicom-object reads whole elements until that
    // many bytes are read, whatever their group, and the data set starts after them; without
    // it, the first element of another group starts the data set.
    let meta = (|| -> Result<Encoding, Stop> {
        let mut enc = Encoding::ExplicitLittle;
        let mut end: Option<u64> = None;
        loop {
            let at = w.pos()?;
            if end.is_some_and(|e| at >= e) {
                return Ok(enc);
            }
            let h = w.head()?;
            if end.is_none() && h.tag >> 16 != 0x0002 {
                w.r.seek(std::io::SeekFrom::Start(at))?;
                return Ok(enc);
            }
            if h.tag == 0x0002_0000 && h.len == 4 && end.is_none() {
                let n = u32::from_le_bytes(w.read::<4>()?);
                end = Some(w.pos()? + n as u64);
                continue;
            }
            if h.tag == 0x0002_0010 && h.len <= 64 {
                let mut uid = vec![0u8; h.len as usize];
                w.r.read_exact(&mut uid)?;
                enc = Encoding::of(String::from_utf8_lossy(&uid).trim_end_matches(['\0', ' ']));
            } else {
                w.skip(h.len, || "the file meta information".into())?;
            }
        }
    })();
    let walk = match meta {
        Ok(Encoding::Deflated) => Walker {
            r: Forward {
                r: flate2::read::DeflateDecoder::new(w.r),
                pos: 0,
            },
            enc: Encoding::ExplicitLittle,
            len: u64::MAX,
        }
        .data_set()
        .map_err(|e| match e {
            Stop::TooLong(t) if t.what != "a sequence" => Stop::TooLong(TooLong {
                what: format!("{} (in the deflated data set)", t.what),
                ..t
            }),
            e => e,
        }),
        Ok(enc) => {
            w.enc = enc;
            w.data_set()
        }
        Err(e) => Err(e),
    };
    match walk {
        Err(Stop::TooLong(t)) => Err(t),
        _ => Ok(()),
    }
}

/// Whether `frames` frames of `frame_bytes` bytes can be in a file of `file_len` bytes
/// encoded as `enc` (`encapsulated`: compressed frames in items). `Err` says why not.
pub fn frames_fit(
    frames: u64,
    frame_bytes: u64,
    file_len: u64,
    enc: Encoding,
    encapsulated: bool,
) -> Result<(), String> {
    let (most, why) = if encapsulated {
        (file_len / 8, "at least one 8-byte item each")
    } else if enc == Encoding::Deflated {
        (
            file_len.saturating_mul(1032) / frame_bytes.max(1),
            "deflate expands at most 1032 times",
        )
    } else {
        (file_len / frame_bytes.max(1), "uncompressed")
    };
    if frames > most {
        return Err(format!(
            "is {frames}, but a file of {file_len} bytes holds at most {most} frames of {frame_bytes} bytes ({why}); the file is truncated or its header is wrong"
        ));
    }
    Ok(())
}

/// The start-of-frame header of a JPEG stream: precision, height, width, components.
fn start_of_frame(jpeg: &[u8]) -> Option<(u8, u16, u16, u8)> {
    if jpeg.get(0..2) != Some(&[0xFF, 0xD8]) {
        return None;
    }
    let mut i = 2;
    while i + 4 <= jpeg.len() {
        if jpeg[i] != 0xFF {
            return None;
        }
        let m = jpeg[i + 1];
        if m == 0xFF {
            i += 1; // fill byte
            continue;
        }
        let len = u16::from_be_bytes([jpeg[i + 2], jpeg[i + 3]]) as usize;
        // SOF0..SOF15 but DHT (C4), JPG (C8) and DAC (CC)
        if (0xC0..=0xCF).contains(&m) && ![0xC4, 0xC8, 0xCC].contains(&m) {
            let s = jpeg.get(i + 4..i + 10)?;
            return Some((
                s[0],
                u16::from_be_bytes([s[1], s[2]]),
                u16::from_be_bytes([s[3], s[4]]),
                s[5],
            ));
        }
        if m == 0xDA || len < 2 {
            return None; // scan data before any SOF
        }
        i += 2 + len;
    }
    None
}

/// Checks one JPEG frame against the DICOM header (module documentation); `Err` says what
/// differs.
pub fn jpeg_frame(jpeg: &[u8], cols: usize, rows: usize, bits: u16) -> Result<(), String> {
    let Some((p, y, x, nf)) = start_of_frame(jpeg) else {
        return Err("a JPEG frame without a start-of-frame header".into());
    };
    if (x as usize, y as usize) != (cols, rows) {
        return Err(format!(
            "a JPEG frame of {x} × {y} in an image of Columns × Rows {cols} × {rows}"
        ));
    }
    if nf != 1 {
        return Err(format!(
            "a JPEG frame of {nf} components in a greyscale image"
        ));
    }
    let fits = match bits {
        8 => p <= 8,
        16 => (9..=16).contains(&p),
        _ => false,
    };
    if !fits {
        return Err(format!(
            "a {p}-bit JPEG frame in a file whose BitsAllocated is {bits} (its samples would be read as {}; pydicom refuses it too)",
            if bits > 8 && p <= 8 {
                "byte pairs"
            } else {
                "the wrong width"
            }
        ));
    }
    Ok(())
}

/// Checks one RLE fragment's header (PS3.5 G.5) for samples of `bytes` bytes.
pub fn rle_frame(fragment: &[u8], bytes: usize) -> Result<(), String> {
    let word = |i: usize| u32_at(fragment, 4 * i, false).map(|w| w as usize);
    let Some(n) = word(0) else {
        return Err(format!(
            "an RLE fragment of {} bytes, shorter than its 64-byte header",
            fragment.len()
        ));
    };
    if fragment.len() < 64 {
        return Err(format!(
            "an RLE fragment of {} bytes, shorter than its 64-byte header",
            fragment.len()
        ));
    }
    if n != bytes {
        return Err(format!(
            "an RLE header of {n} segments for {bytes}-byte samples (one segment per byte)"
        ));
    }
    let mut last = 63;
    for s in 1..=n {
        let o = word(s).unwrap_or(0);
        if o <= last || o >= fragment.len() || (s == 1 && o != 64) {
            return Err(format!(
                "an RLE header whose segment {s} starts at byte {o} of a {}-byte fragment (segments start at 64, in order, inside the fragment)",
                fragment.len()
            ));
        }
        last = o;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An explicit-VR little-endian tail: some element, then PixelData with `len`.
    fn tail(len: u32, payload: usize) -> Vec<u8> {
        let mut b = vec![0u8; 132];
        b.extend([0x28, 0x00, 0x10, 0x00, b'U', b'S', 2, 0, 1, 0]);
        b.extend([0xE0, 0x7F, 0x10, 0x00, b'O', b'W', 0, 0]);
        b.extend(len.to_le_bytes());
        b.extend(vec![7u8; payload]);
        b
    }

    fn check(b: &[u8], enc: Encoding) -> Result<(), TooLong> {
        let mut b = b.to_vec();
        if enc == Encoding::Deflated {
            // the data set deflated (raw deflate, PS3.5 A.5), a meta group naming it first
            use std::io::Write;
            let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
            z.write_all(&b[132..]).unwrap();
            b.truncate(132);
            b.extend(z.finish().unwrap());
            let uid = b"1.2.840.10008.1.2.1.99";
            let mut m = vec![0x02, 0x00, 0x10, 0x00, b'U', b'I', uid.len() as u8, 0];
            m.extend(uid);
            b.splice(132..132, m);
        }
        let mut c = std::io::Cursor::new(&b[..]);
        c.set_position(132);
        declared_lengths(c, b.len() as u64)
    }

    #[test]
    fn a_pixel_data_longer_than_the_file_is_caught_before_parsing() {
        assert_eq!(check(&tail(16, 16), Encoding::ExplicitLittle), Ok(()));
        let e = check(&tail(0xFFFF_FFF0, 10), Encoding::ExplicitLittle).unwrap_err();
        assert_eq!((e.claimed, e.left), (0xFFFF_FFF0, 10));
        assert_eq!(e.what, "PixelData (7FE0,0010)");
        // encapsulated: an item that claims more than is left
        let mut b = tail(u32::MAX, 0);
        b.extend([0xFE, 0xFF, 0x00, 0xE0, 0, 0, 0, 0]); // empty offset table
        b.extend([0xFE, 0xFF, 0x00, 0xE0]);
        b.extend(1_000_000u32.to_le_bytes());
        b.extend([1, 2, 3]);
        let e = check(&b, Encoding::ExplicitLittle).unwrap_err();
        assert_eq!(e.what, "PixelData fragment 1");
        // a sequence of undefined length before it is walked through
        let mut s = vec![0u8; 132];
        s.extend([
            0x08, 0x00, 0x15, 0x11, b'S', b'Q', 0, 0, 0xFF, 0xFF, 0xFF, 0xFF,
        ]);
        s.extend([0xFE, 0xFF, 0x00, 0xE0, 0xFF, 0xFF, 0xFF, 0xFF]);
        s.extend([0x08, 0x00, 0x50, 0x11, b'U', b'I', 2, 0, b'1', 0]);
        s.extend([0xFE, 0xFF, 0x0D, 0xE0, 0, 0, 0, 0]);
        s.extend([0xFE, 0xFF, 0xDD, 0xE0, 0, 0, 0, 0]);
        s.extend(&tail(0xFFFF_FFF0, 4)[132..]);
        assert!(check(&s, Encoding::ExplicitLittle).is_err());
        // a meta group first, then the data set
        let mut m = vec![0u8; 132];
        m.extend([
            0x02, 0x00, 0x10, 0x00, b'U', b'I', 4, 0, b'1', b'.', b'2', 0,
        ]);
        m.extend(&tail(8, 8)[132..]);
        assert_eq!(check(&m, Encoding::ExplicitLittle), Ok(()));
        // deflated data sets are walked as they inflate: a length is checked against the
        // inflated bytes (the deflated file is much shorter than what it holds)
        assert_eq!(check(&tail(4000, 4000), Encoding::Deflated), Ok(()));
        let e = check(&tail(0xFFFF_FFF0, 10), Encoding::Deflated).unwrap_err();
        assert_eq!((e.claimed, e.left), (0xFFFF_FFF0, 10));
        assert_eq!(e.what, "PixelData (7FE0,0010) (in the deflated data set)");
        // an element after PixelData is walked too (dicom-object reads it with the pixels)
        let mut after = tail(8, 8);
        after.extend([0xA9, 0x05, 0x59, 0x05, b'O', b'B', 0, 0]);
        after.extend(0xFFFC_FFFCu32.to_le_bytes());
        after.extend([0u8; 16]);
        let e = check(&after, Encoding::ExplicitLittle).unwrap_err();
        assert_eq!((e.what.as_str(), e.left), ("element (05A9,0559)", 16));
        // a numeric value whose length is not a multiple of its size: the parser reads whole
        // numbers and the next header starts where it stopped, as here
        let mut odd = vec![0u8; 132];
        odd.extend([0x20, 0x00, 0x0D, 0x00, b'S', b'L', 6, 0, 1, 0, 0, 0]);
        odd.extend([0x21, 0x00, 0x0D, 0x00, b'O', b'B', 0, 0]);
        odd.extend(0x7000_0000u32.to_le_bytes());
        odd.extend([0u8; 8]);
        let e = check(&odd, Encoding::ExplicitLittle).unwrap_err();
        assert_eq!(
            (e.what.as_str(), e.claimed),
            ("element (0021,000D)", 0x7000_0000)
        );
        // implicit VR: the VR comes from the dictionary, Rows (0028,0010) is US, so a length
        // of 3 is read as one number and the next header starts a byte early
        let mut imp = vec![0u8; 132];
        let uid = b"1.2.840.10008.1.2\0";
        imp.extend([0x02, 0x00, 0x10, 0x00, b'U', b'I', uid.len() as u8, 0]);
        imp.extend(uid);
        imp.extend([0x28, 0x00, 0x10, 0x00, 3, 0, 0, 0, 8, 0]);
        imp.extend([0x28, 0x00, 0x11, 0x00]);
        imp.extend(0x7000_0000u32.to_le_bytes());
        imp.extend([0u8; 8]);
        let mut c = std::io::Cursor::new(&imp[..]);
        c.set_position(132);
        let e = declared_lengths(c, imp.len() as u64).unwrap_err();
        assert_eq!(
            (e.what.as_str(), e.claimed),
            ("element (0028,0011)", 0x7000_0000)
        );
        // an unknown VR has a 32-bit length, as dicom-rs reads it (UN)
        let mut u = vec![0u8; 132];
        u.extend([0x73, 0x73, 0x73, 0x73, b's', b's', 0, 0]);
        u.extend(0x7000_0000u32.to_le_bytes());
        u.extend(&tail(8, 8)[132..]);
        let e = check(&u, Encoding::ExplicitLittle).unwrap_err();
        assert_eq!(
            (e.what.as_str(), e.claimed),
            ("element (7373,7373)", 0x7000_0000)
        );
    }

    #[test]
    fn frame_counts_are_bounded_by_the_file() {
        assert!(frames_fit(10, 100, 1000, Encoding::ExplicitLittle, false).is_ok());
        let e = frames_fit(u32::MAX as u64, 1, 800, Encoding::ExplicitLittle, false).unwrap_err();
        assert!(
            e.starts_with("is 4294967295") && e.contains("at most 800"),
            "{e}"
        );
        assert!(frames_fit(100_000_000, 1, 800, Encoding::ExplicitLittle, true).is_err());
        assert!(frames_fit(100, 1, 800, Encoding::ExplicitLittle, true).is_ok());
    }

    fn jpeg(p: u8, y: u16, x: u16, nf: u8) -> Vec<u8> {
        let mut b = vec![0xFF, 0xD8, 0xFF, 0xE0, 0, 4, 0, 0, 0xFF, 0xC0, 0, 11, p];
        b.extend(y.to_be_bytes());
        b.extend(x.to_be_bytes());
        b.extend([nf, 1, 0x11, 0]);
        b
    }

    #[test]
    fn a_jpeg_frame_must_be_the_image_the_header_describes() {
        assert_eq!(jpeg_frame(&jpeg(8, 4, 6, 1), 6, 4, 8), Ok(()));
        assert_eq!(jpeg_frame(&jpeg(12, 4, 6, 1), 6, 4, 16), Ok(()));
        assert!(
            jpeg_frame(&jpeg(8, 65535, 65535, 1), 6, 4, 8)
                .unwrap_err()
                .contains("65535 × 65535")
        );
        assert!(
            jpeg_frame(&jpeg(8, 4, 6, 1), 6, 4, 16)
                .unwrap_err()
                .contains("byte pairs")
        );
        assert!(jpeg_frame(&jpeg(8, 4, 6, 3), 6, 4, 8).is_err());
        assert!(jpeg_frame(&[0xFF, 0xD8, 0xFF, 0xDA, 0, 2], 6, 4, 8).is_err());
        assert!(jpeg_frame(&[], 6, 4, 8).is_err());
    }

    #[test]
    fn rle_headers_are_checked_before_decoding() {
        let mut f = vec![0u8; 70];
        f[0] = 1;
        f[4] = 64;
        assert_eq!(rle_frame(&f, 1), Ok(()));
        assert!(rle_frame(&[], 1).is_err());
        assert!(rle_frame(&f[..40], 1).is_err());
        assert!(rle_frame(&f, 2).unwrap_err().contains("1 segments"));
        f[4] = 200;
        assert!(rle_frame(&f, 1).is_err());
        let g = vec![0xAB; 100];
        assert!(rle_frame(&g, 1).is_err());
    }
}
