//! Decompression bombs in Zarr chunks: a chunk file whose compressed stream decodes to more
//! than its chunk's shape holds. zarrs decodes a chunk whole into memory before it compares the
//! size (a 1 MB gzip chunk of 1 GiB took 2.1 GB of memory, zstd 1.06 GB, under
//! `--max-memory 64M`), so the reader checks the chunk files first ([`check_chunks`]):
//!
//! * a chunk whose file, expanded by its codec's largest ratio, could not exceed the memory
//!   limit is safe as it is and is not read (deflate — gzip, zlib — expands at most 1032:1, RFC
//!   1951's longest match of 258 bytes for about two bits; zstd at most 32768:1, an RLE block;
//!   so no chunk of an ordinary store under the default limit);
//! * otherwise its stream is decoded here into a small buffer, counting, and stopped as soon as
//!   it passes the chunk's size: [`IoError::Malformed`] naming the chunk, before zarrs sees it;
//! * blosc chunks declare their decoded size in their 16-byte header (`nbytes`, bytes 4..8), so
//!   that is read instead.
//!
//! Sharded arrays (chunks inside shard files, each with its own index) are not checked here;
//! their shards are bounded only by the limit on the array's size.

use std::io::Read;
use std::path::Path;

use super::IoError;
use super::decode::malformed;

/// The largest ratio deflate reaches (RFC 1951: a 258-byte match in about two bits).
const DEFLATE_RATIO: u64 = 1032;

/// The largest ratio zstd reaches: an RLE block of 128 KiB from a 3-byte block header and one
/// byte (RFC 8878 3.1.1.2).
const ZSTD_RATIO: u64 = 32768;

/// The metadata files of a store, which are not chunks.
const METADATA: [&str; 5] = ["zarr.json", ".zarray", ".zattrs", ".zgroup", ".zmetadata"];

/// What a chunk file holds, from the level's codec description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stream {
    Gzip,
    Zlib,
    Zstd,
    Blosc,
    /// Uncompressed, or sharded (not checked).
    Other,
}

fn stream_of(codecs: &str) -> Stream {
    if codecs.contains("sharding") {
        Stream::Other
    } else if codecs.contains("blosc") {
        Stream::Blosc
    } else if codecs.contains("gzip") {
        Stream::Gzip
    } else if codecs.contains("zlib") {
        Stream::Zlib
    } else if codecs.contains("zstd") {
        Stream::Zstd
    } else {
        Stream::Other
    }
}

/// Bytes `r` decodes to, counted up to `cap + 1` (then it stops); a decoding error ends the
/// count (zarrs reports it when it decodes the chunk).
fn decoded_up_to(mut r: impl Read, cap: u64) -> u64 {
    let mut buf = vec![0u8; 1 << 16];
    let mut n = 0u64;
    while n <= cap {
        match r.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(k) => n += k as u64,
        }
    }
    n
}

/// What a zstd chunk decodes to, counted up to `cap + 1`: the frame's declared content size
/// when it gives one (RFC 8878 3.1.1.1.4; a frame of 1 GiB declares it, and needs a window
/// that large, which the streaming decoder would refuse rather than count), else the stream
/// decoded and counted.
fn zstd_decoded(mut f: impl std::io::BufRead, cap: u64) -> u64 {
    let declared = f
        .fill_buf()
        .ok()
        .and_then(|head| zstd::zstd_safe::get_frame_content_size(head).ok().flatten());
    if let Some(n) = declared
        && n > cap
    {
        return n;
    }
    let Ok(mut z) = zstd::stream::read::Decoder::with_buffer(f) else {
        return 0;
    };
    // zstd's own default bound on the window (2^27) unless the chunk is larger: a frame that
    // needs more fails here as it fails in zarrs' decoder, neither allocating it
    let log = (64 - cap.max(1 << 10).leading_zeros()).clamp(27, 31);
    let _ = z.window_log_max(log);
    decoded_up_to(z, cap)
}

/// Checks every file below `dir`: none is a FIFO, socket or device (zarrs would block opening
/// it; the walk is bounded in depth and does not follow links to folders), and no chunk decodes
/// past its shape (module documentation): `chunk_bytes` is what one chunk
/// of the level decodes to, `codecs` the level's codec description, `limit` the memory limit.
pub fn check_chunks(dir: &Path, codecs: &str, chunk_bytes: u64, limit: u64) -> Result<(), IoError> {
    let stream = stream_of(codecs);
    let mut stack = vec![(dir.to_path_buf(), 0usize)];
    while let Some((d, depth)) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let Ok(t) = e.file_type() else { continue };
            if t.is_dir() {
                if depth < 40 {
                    stack.push((p, depth + 1));
                }
                continue;
            }
            // zarrs would block opening a FIFO
            super::decode::regular(&p, &p.display().to_string())?;
            let name = e.file_name();
            if stream == Stream::Other || METADATA.iter().any(|m| name == *m) {
                continue;
            }
            let len = e.metadata().map_or(0, |m| m.len());
            let decoded = match stream {
                Stream::Blosc => {
                    let mut head = [0u8; 16];
                    let ok = std::fs::File::open(&p).and_then(|mut f| f.read_exact(&mut head));
                    if ok.is_err() {
                        continue;
                    }
                    u32::from_le_bytes([head[4], head[5], head[6], head[7]]) as u64
                }
                // A file that cannot expand past the limit needs no look.
                Stream::Gzip | Stream::Zlib if len.saturating_mul(DEFLATE_RATIO) <= limit => {
                    continue;
                }
                Stream::Zstd if len.saturating_mul(ZSTD_RATIO) <= limit => continue,
                _ => {
                    let Ok(f) = std::fs::File::open(&p) else {
                        continue;
                    };
                    let f = std::io::BufReader::new(f);
                    match stream {
                        Stream::Gzip => decoded_up_to(flate2::read::GzDecoder::new(f), chunk_bytes),
                        Stream::Zlib => {
                            decoded_up_to(flate2::read::ZlibDecoder::new(f), chunk_bytes)
                        }
                        _ => zstd_decoded(f, chunk_bytes),
                    }
                }
            };
            if decoded > chunk_bytes {
                return Err(malformed(
                    &p.display().to_string(),
                    "chunk",
                    format!(
                        "decodes to more than the {chunk_bytes} bytes its chunk shape holds{} (a decompression bomb, or a corrupt chunk); rewrite the array",
                        if stream == Stream::Blosc {
                            format!(" (its blosc header says {decoded})")
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    #[test]
    fn a_chunk_that_decodes_past_its_shape_is_refused_before_zarrs() {
        let d = tempfile::tempdir().unwrap();
        let mut z = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        z.write_all(&vec![0u8; 4 << 20]).unwrap();
        let bomb = z.finish().unwrap();
        std::fs::create_dir_all(d.path().join("c/0")).unwrap();
        std::fs::write(d.path().join("c/0/0"), &bomb).unwrap();
        std::fs::write(d.path().join("zarr.json"), b"{}").unwrap();
        // a limit the file could expand past: decoded and refused
        let e = check_chunks(d.path(), "bytes, gzip", 4096, 1 << 20).unwrap_err();
        assert!(
            e.to_string()
                .contains("decodes to more than the 4096 bytes"),
            "{e}"
        );
        // the right size passes
        assert!(check_chunks(d.path(), "bytes, gzip", 4 << 20, 1 << 20).is_ok());
        // a limit it cannot reach: not read at all
        assert!(check_chunks(d.path(), "bytes, gzip", 4096, u64::MAX / 2048).is_ok());
        // zstd, streamed the same way
        let z = zstd::stream::encode_all(&vec![0u8; 4 << 20][..], 19).unwrap();
        std::fs::write(d.path().join("c/0/0"), &z).unwrap();
        assert!(check_chunks(d.path(), "zstd", 4096, 1 << 20).is_err());
        assert!(check_chunks(d.path(), "sharding(bytes, zstd)", 4096, 1 << 20).is_ok());
    }
}
