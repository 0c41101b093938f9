//! A decoder for the JPEG process that `jpeg-decoder` refuses and DICOM uses for 12-bit CT and
//! MR: sequential DCT with Huffman coding at 12-bit sample precision (ITU-T T.81, the
//! "extended" process, SOF1; DICOM transfer syntax 1.2.840.10008.1.2.4.51, PS3.5 A.4.1), one
//! component (greyscale, as DICOM's MONOCHROME images are). 8-bit sequential streams decode
//! too, so the decoder can be tested against any baseline file.
//!
//! Rules, by section of T.81:
//!
//! * Markers (B.1.1): SOI, then tables and miscellany (DQT B.2.4.1, DHT B.2.4.2, DRI B.2.4.4,
//!   APPn/COM skipped), the frame header SOF0 or SOF1 (B.2.2), one scan (SOS, B.2.3) and EOI.
//!   Progressive, lossless, hierarchical and arithmetic-coded frames are refused here
//!   (`jpeg-decoder` reads those it supports before this decoder is tried).
//! * Entropy-coded data (F.1.2, F.2.2): Huffman codes of the DC difference and the AC
//!   run/size pairs, `RECEIVE`/`EXTEND` of the magnitude bits, a stuffed zero byte after each
//!   0xFF (B.1.1.5), and restart markers every DRI MCUs, which reset the DC prediction (F.2.1.3.1).
//! * Coefficients in zig-zag order (A.3.6) times the quantisation table (A.3.4, 8- or 16-bit
//!   entries); the inverse DCT of A.3.3 evaluated in f64
//!   `s(x,y) = ¼ Σu Σv C(u) C(v) S(v,u) cos((2x+1)uπ/16) cos((2y+1)vπ/16)`, then the level shift
//!   `+ 2^(P−1)` (A.3.1), rounded to the nearest integer and clamped to `[0, 2^P − 1]`. T.81
//!   leaves the IDCT's arithmetic to the decoder within an accuracy bound (ITU-T T.83), so
//!   decoders differ by ±1 on some samples; this exact one is within that of every other.
//! * One component; an image of X×Y samples is ⌈X/8⌉×⌈Y/8⌉ blocks in raster order (a
//!   one-component scan is non-interleaved, A.2.2), cropped to X×Y.

/// Zig-zag index `k` → natural (row-major) position in the 8×8 block (T.81 figure A.6).
const ZIGZAG: [usize; 64] = [
    0, 1, 8, 16, 9, 2, 3, 10, 17, 24, 32, 25, 18, 11, 4, 5, 12, 19, 26, 33, 40, 48, 41, 34, 27, 20,
    13, 6, 7, 14, 21, 28, 35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51, 58, 59,
    52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63,
];

/// A Huffman table in the form of T.81 F.2.2.3: per code length, the largest code, and the
/// index of its first value.
#[derive(Clone, Default)]
struct Huffman {
    maxcode: [i32; 17],
    valptr: [i32; 17],
    mincode: [i32; 17],
    values: Vec<u8>,
}

impl Huffman {
    /// From the 16 code counts and the values (C.2: codes assigned in order of length).
    fn new(counts: &[u8; 16], values: Vec<u8>) -> Result<Huffman, String> {
        let mut h = Huffman {
            values,
            ..Huffman::default()
        };
        let mut code = 0i32;
        let mut k = 0i32;
        for len in 1..=16 {
            let n = counts[len - 1] as i32;
            if n == 0 {
                h.maxcode[len] = -1;
            } else {
                h.valptr[len] = k;
                h.mincode[len] = code;
                code += n;
                k += n;
                h.maxcode[len] = code - 1;
                if code > 1 << len {
                    return Err("a Huffman table has more codes than its lengths allow".into());
                }
            }
            code <<= 1;
        }
        if k as usize > h.values.len() {
            return Err("a Huffman table has fewer values than codes".into());
        }
        Ok(h)
    }
}

/// Reads the entropy-coded bits of a scan (F.2.2.5), stopping at a marker.
struct Bits<'a> {
    data: &'a [u8],
    pos: usize,
    acc: u32,
    n: u32,
    /// A marker was reached: further bits are zeros (F.2.2.5 NEXTBYTE).
    marker: bool,
}

impl<'a> Bits<'a> {
    fn new(data: &'a [u8], pos: usize) -> Bits<'a> {
        Bits {
            data,
            pos,
            acc: 0,
            n: 0,
            marker: false,
        }
    }

    fn bit(&mut self) -> Result<u32, String> {
        if self.n == 0 {
            let b = match (self.data.get(self.pos), self.data.get(self.pos + 1)) {
                _ if self.marker => 0,
                (None, _) => return Err("the entropy-coded data ends early".into()),
                (Some(0xFF), Some(0)) => {
                    self.pos += 2;
                    0xFF
                }
                // A marker: the bits after it are zeros (F.2.2.5), as libjpeg reads them.
                (Some(0xFF), _) => {
                    self.marker = true;
                    0
                }
                (Some(&b), _) => {
                    self.pos += 1;
                    b
                }
            };
            self.acc = b as u32;
            self.n = 8;
        }
        self.n -= 1;
        Ok((self.acc >> self.n) & 1)
    }

    /// `RECEIVE(s)` then `EXTEND` (F.2.2.1): the signed value of `s` magnitude bits.
    fn value(&mut self, s: u32) -> Result<i32, String> {
        if s == 0 {
            return Ok(0);
        }
        if s > 16 {
            return Err(format!("a coefficient of {s} bits"));
        }
        let mut v = 0i32;
        for _ in 0..s {
            v = (v << 1) | self.bit()? as i32;
        }
        Ok(if v < 1 << (s - 1) {
            v - (1 << s) + 1
        } else {
            v
        })
    }

    /// `DECODE` (F.2.2.3).
    fn decode(&mut self, h: &Huffman) -> Result<u8, String> {
        let mut code = self.bit()? as i32;
        for len in 1..=16 {
            if h.maxcode[len] >= 0 && code <= h.maxcode[len] {
                let j = h.valptr[len] + code - h.mincode[len];
                return h
                    .values
                    .get(j as usize)
                    .copied()
                    .ok_or_else(|| "a Huffman code without a value".to_string());
            }
            if len < 16 {
                code = (code << 1) | self.bit()? as i32;
            }
        }
        Err("an invalid Huffman code".into())
    }

    /// Skips to the restart marker after the current position (F.2.1.3.1), resetting the bits.
    fn restart(&mut self) -> Result<(), String> {
        self.n = 0;
        self.marker = false;
        while self.pos + 1 < self.data.len() {
            if self.data[self.pos] == 0xFF && (0xD0..=0xD7).contains(&self.data[self.pos + 1]) {
                self.pos += 2;
                return Ok(());
            }
            self.pos += 1;
        }
        Err("a restart marker is missing".into())
    }
}

fn u16_at(d: &[u8], i: usize) -> Result<usize, String> {
    match d.get(i..i + 2) {
        Some(b) => Ok(u16::from_be_bytes([b[0], b[1]]) as usize),
        None => Err("the stream ends inside a marker segment".into()),
    }
}

/// The inverse DCT's basis `C(u)/2 · cos((2x+1)uπ/16)`, indexed `[x][u]` (A.3.3).
fn basis() -> [[f64; 8]; 8] {
    let mut b = [[0.0; 8]; 8];
    for (x, row) in b.iter_mut().enumerate() {
        for (u, c) in row.iter_mut().enumerate() {
            let cu = if u == 0 {
                std::f64::consts::FRAC_1_SQRT_2
            } else {
                1.0
            };
            *c = 0.5 * cu * (((2 * x + 1) * u) as f64 * std::f64::consts::PI / 16.0).cos();
        }
    }
    b
}

/// A decoded image: `width × height` samples, row-major, and the sample precision in bits.
#[derive(Debug)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub precision: u8,
    pub samples: Vec<u16>,
}

/// Decodes one JPEG stream (module doc) of at most `max_samples` samples (the frame size the
/// DICOM header declares, checked before anything is allocated); errors say what in the
/// stream is wrong or unsupported.
pub fn decode(d: &[u8], max_samples: usize) -> Result<Image, String> {
    if d.get(..2) != Some(&[0xFF, 0xD8]) {
        return Err("the stream does not start with a JPEG SOI marker".into());
    }
    let mut pos = 2;
    let mut quant = [[0u16; 64]; 4];
    let mut dc: [Option<Huffman>; 4] = Default::default();
    let mut ac: [Option<Huffman>; 4] = Default::default();
    let mut restart = 0usize;
    // (precision, height, width, component id, quantisation table)
    let mut frame: Option<(u8, usize, usize, u8, usize)> = None;
    loop {
        // Markers may be preceded by fill bytes 0xFF (B.1.1.2).
        while d.get(pos) == Some(&0xFF) && d.get(pos + 1) == Some(&0xFF) {
            pos += 1;
        }
        let (Some(&0xFF), Some(&m)) = (d.get(pos), d.get(pos + 1)) else {
            return Err(format!("no marker at byte {pos}"));
        };
        pos += 2;
        if m == 0xD9 {
            return Err("EOI before any scan".into());
        }
        let len = u16_at(d, pos)?;
        let seg = d
            .get(pos + 2..pos + len)
            .ok_or("the stream ends inside a marker segment")?;
        match m {
            0xDB => {
                let mut i = 0;
                while i < seg.len() {
                    let (pq, tq) = (seg[i] >> 4, (seg[i] & 15) as usize);
                    if tq > 3 || pq > 1 {
                        return Err("a DQT segment with an invalid table".into());
                    }
                    let size = if pq == 1 { 2 } else { 1 };
                    let t = seg
                        .get(i + 1..i + 1 + 64 * size)
                        .ok_or("a DQT segment ends early")?;
                    for k in 0..64 {
                        quant[tq][ZIGZAG[k]] = if pq == 1 {
                            u16::from_be_bytes([t[2 * k], t[2 * k + 1]])
                        } else {
                            t[k] as u16
                        };
                    }
                    i += 1 + 64 * size;
                }
            }
            0xC4 => {
                let mut i = 0;
                while i < seg.len() {
                    let (tc, th) = (seg[i] >> 4, (seg[i] & 15) as usize);
                    let counts: [u8; 16] = seg
                        .get(i + 1..i + 17)
                        .ok_or("a DHT segment ends early")?
                        .try_into()
                        .map_err(|_| "a DHT segment ends early")?;
                    let n: usize = counts.iter().map(|&c| c as usize).sum();
                    let values = seg
                        .get(i + 17..i + 17 + n)
                        .ok_or("a DHT segment ends early")?
                        .to_vec();
                    if th > 3 || tc > 1 {
                        return Err("a DHT segment with an invalid table".into());
                    }
                    let h = Huffman::new(&counts, values)?;
                    if tc == 0 {
                        dc[th] = Some(h);
                    } else {
                        ac[th] = Some(h);
                    }
                    i += 17 + n;
                }
            }
            0xDD => restart = u16_at(seg, 0)?,
            0xC0 | 0xC1 => {
                if seg.len() < 6 {
                    return Err("a frame header ends early".into());
                }
                let p = seg[0];
                let (y, x, nf) = (u16_at(seg, 1)?, u16_at(seg, 3)?, seg[5]);
                if nf != 1 {
                    return Err(format!(
                        "{nf} components; this decoder reads one (greyscale)"
                    ));
                }
                if p != 8 && p != 12 {
                    return Err(format!("sample precision {p}"));
                }
                if x == 0 || y == 0 {
                    return Err("a frame of 0 lines or columns (DNL is not supported)".into());
                }
                if x * y > max_samples {
                    return Err(format!(
                        "a frame of {x}x{y} samples, more than the {max_samples} expected"
                    ));
                }
                let c = seg.get(6..9).ok_or("a frame header ends early")?;
                frame = Some((p, y, x, c[0], (c[2] & 3) as usize));
            }
            0xC2 | 0xC3 | 0xC5..=0xC7 | 0xC9..=0xCB | 0xCD..=0xCF => {
                return Err(format!(
                    "a JPEG process this decoder does not read (SOF{})",
                    m - 0xC0
                ));
            }
            0xDA => {
                let (p, y, x, id, tq) = frame.ok_or("a scan before the frame header")?;
                if seg.first() != Some(&1) || seg.len() < 6 || seg[1] != id {
                    return Err("a scan that is not of the frame's one component".into());
                }
                let (td, ta) = ((seg[2] >> 4) as usize, (seg[2] & 15) as usize);
                let dct = dc
                    .get(td)
                    .and_then(Option::as_ref)
                    .ok_or("a scan uses a DC table that is not defined")?;
                let act = ac
                    .get(ta)
                    .and_then(Option::as_ref)
                    .ok_or("a scan uses an AC table that is not defined")?;
                return scan(d, pos + len, (p, y, x), &quant[tq], dct, act, restart);
            }
            _ => {} // APPn, COM, and other segments carry nothing for the samples
        }
        pos += len;
    }
}

/// Decodes the scan's blocks starting at `pos` (module doc).
fn scan(
    d: &[u8],
    pos: usize,
    (p, y, x): (u8, usize, usize),
    q: &[u16; 64],
    dct: &Huffman,
    act: &Huffman,
    restart: usize,
) -> Result<Image, String> {
    let (bx, by) = (x.div_ceil(8), y.div_ceil(8));
    let mut out = vec![0u16; x * y];
    let mut bits = Bits::new(d, pos);
    let mut pred = 0i32;
    let base = basis();
    let shift = (1i32 << (p - 1)) as f64;
    let top = ((1u32 << p) - 1) as f64;
    for b in 0..bx * by {
        if restart > 0 && b > 0 && b % restart == 0 {
            bits.restart()?;
            pred = 0;
        }
        let mut coef = [0i32; 64];
        let s = bits.decode(dct)? as u32;
        pred += bits.value(s)?;
        coef[0] = pred;
        let mut k = 1;
        while k < 64 {
            let rs = bits.decode(act)?;
            let (r, s) = ((rs >> 4) as usize, (rs & 15) as u32);
            if s == 0 {
                if r == 15 {
                    k += 16;
                    continue;
                }
                break;
            }
            k += r;
            if k > 63 {
                return Err("an AC run past the end of a block".into());
            }
            coef[ZIGZAG[k]] = bits.value(s)?;
            k += 1;
        }
        // Dequantise, then the separable inverse DCT: rows of S(v,u) over u, then over v.
        let f: Vec<f64> = (0..64).map(|i| coef[i] as f64 * q[i] as f64).collect();
        let mut tmp = [0.0f64; 64];
        for v in 0..8 {
            for xx in 0..8 {
                tmp[v * 8 + xx] = (0..8).map(|u| base[xx][u] * f[v * 8 + u]).sum();
            }
        }
        let (ox, oy) = ((b % bx) * 8, (b / bx) * 8);
        for (yy, row) in base.iter().enumerate() {
            for xx in 0..8 {
                let (px, py) = (ox + xx, oy + yy);
                if px >= x || py >= y {
                    continue;
                }
                let v: f64 = (0..8).map(|v| row[v] * tmp[v * 8 + xx]).sum();
                out[py * x + px] = (v + shift).round().clamp(0.0, top) as u16;
            }
        }
    }
    Ok(Image {
        width: x,
        height: y,
        precision: p,
        samples: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_is_orthonormal() {
        let b = basis();
        for u in 0..8 {
            for v in 0..8 {
                let dot: f64 = (0..8).map(|x| b[x][u] * b[x][v]).sum();
                let want = if u == v { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-12, "{u} {v}: {dot}");
            }
        }
    }

    #[test]
    fn bad_streams_are_errors() {
        assert!(decode(&[], 64).is_err());
        assert!(decode(&[0xFF, 0xD8, 0xFF, 0xD9], 64).is_err());
        assert!(decode(&[0xFF, 0xD8, 0xFF, 0xC0, 0x00], 64).is_err());
        // A frame of three components is refused.
        let sof = [
            0xFF, 0xD8, 0xFF, 0xC1, 0, 17, 12, 0, 8, 0, 8, 3, 1, 0x11, 0, 2, 0x11, 0, 3, 0x11, 0,
        ];
        assert!(decode(&sof, 64).unwrap_err().contains("3 components"));
    }

    #[test]
    fn huffman_codes_follow_their_lengths() {
        // Two codes of length 2 (00, 01) and one of length 3 (100).
        let mut counts = [0u8; 16];
        counts[1] = 2;
        counts[2] = 1;
        let h = Huffman::new(&counts, vec![5, 6, 7]).unwrap();
        let data = [0b0001_1000u8, 0];
        let mut b = Bits::new(&data, 0);
        assert_eq!(b.decode(&h).unwrap(), 5);
        assert_eq!(b.decode(&h).unwrap(), 6);
        assert_eq!(b.decode(&h).unwrap(), 7);
    }
}
