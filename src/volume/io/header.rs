//! The toolkit of the text-header readers (NRRD, MetaImage, Voreen/Inviwo `.dat`).
//!
//! Each reader keeps its own syntax (`field: value`, `Key = Value`, `Key: value`) and its own
//! field names; what they share is here:
//!
//! * [`Field`]: one header line, and the errors that point at it ([`Field::bad`]) or at its
//!   numbers ([`Field::numbers`]).
//! * [`HeaderLines`]: header lines read one by one, under a limit on the header's size (so a
//!   data file opened by mistake is refused quickly) and optionally on one line's length.
//! * [`DataFiles`]: the data files a header names as a list (`LIST [subdim]`, one name per
//!   following line) or as a numbered series (`name%03d.raw min max step [subdim]`, expanded
//!   with [`printf_name`]); each file holds `sizes[0]·…·sizes[subdim−1]` samples and the files
//!   together the whole array.

use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

use super::IoError;
use super::decode::{excerpt, malformed, printf_name, unsupported};

/// Most data files one header may name in the numbered form.
pub(crate) const MAX_FILES: u64 = 1 << 20;

/// One header field.
pub(crate) struct Field {
    /// The line it is on (1-based).
    pub line: usize,
    /// The key it is looked up by (the reader's normalised spelling of the name).
    pub key: String,
    /// The name as written, for messages.
    pub name: String,
    pub value: String,
}

impl Field {
    /// A [`IoError::Malformed`] of header `file` at this field's line: `'name' reason`.
    pub fn bad(&self, file: &str, reason: impl Into<String>) -> IoError {
        malformed(
            file,
            format!("line {}", self.line),
            format!("'{}' {}", self.name, reason.into()),
        )
    }

    /// `value` (this field's value, or the part of it after a row name) as exactly `n` finite
    /// numbers.
    pub fn numbers(&self, file: &str, value: &str, n: usize) -> Result<Vec<f64>, IoError> {
        let toks: Vec<&str> = value.split_whitespace().collect();
        if toks.len() != n {
            return Err(self.bad(file, format!("has {} values, expected {n}", toks.len())));
        }
        toks.iter()
            .enumerate()
            .map(|(i, t)| {
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        self.bad(
                            file,
                            format!("value {} ({}) is not a finite number", i + 1, excerpt(t)),
                        )
                    })
            })
            .collect()
    }
}

/// Header lines of `file`, without their `\n` or `\r\n` (invalid UTF-8 replaced).
pub(crate) struct HeaderLines<'a, R> {
    r: R,
    file: &'a str,
    /// Most header bytes read, and the reason given when a header needs more.
    max_bytes: u64,
    too_long: &'a str,
    /// Longest line, and what the file is not when a line is longer (`a MetaImage header`).
    max_line: Option<(u64, &'a str)>,
    consumed: u64,
    line_no: usize,
    raw: Vec<u8>,
}

impl<'a, R: BufRead> HeaderLines<'a, R> {
    /// Lines of `r`: at most `max_bytes` in all (`too_long` says why a longer header is refused),
    /// and, with `max_line = Some((n, not_what))`, at most `n` bytes each.
    pub fn new(
        r: R,
        file: &'a str,
        max_bytes: u64,
        too_long: &'a str,
        max_line: Option<(u64, &'a str)>,
    ) -> Self {
        HeaderLines {
            r,
            file,
            max_bytes,
            too_long,
            max_line,
            consumed: 0,
            line_no: 0,
            raw: Vec::new(),
        }
    }

    /// Bytes read so far (the offset just after the last line).
    pub fn consumed(&self) -> u64 {
        self.consumed
    }

    /// The number of the last line read (1-based; 0 before the first).
    pub fn line_no(&self) -> usize {
        self.line_no
    }

    /// The next line, `None` at the end of the file.
    pub fn next_line(&mut self) -> Result<Option<String>, IoError> {
        self.raw.clear();
        let mut left = self.max_bytes.saturating_sub(self.consumed);
        if let Some((n, _)) = self.max_line {
            left = left.min(n + 1);
        }
        let n = self
            .r
            .by_ref()
            .take(left)
            .read_until(b'\n', &mut self.raw)
            .map_err(|source| IoError::Read {
                file: self.file.to_string(),
                source,
            })?;
        if n == 0 {
            if left == 0 {
                return Err(malformed(self.file, "header", self.too_long));
            }
            return Ok(None);
        }
        self.consumed += n as u64;
        self.line_no += 1;
        if let Some((max, not_what)) = self.max_line
            && self.raw.last() != Some(&b'\n')
            && n as u64 == left
            && left == max + 1
        {
            return Err(malformed(
                self.file,
                format!("line {}", self.line_no),
                format!("is longer than {max} bytes; this is not {not_what}"),
            ));
        }
        let mut s = &self.raw[..];
        if s.last() == Some(&b'\n') {
            s = &s[..s.len() - 1];
        }
        if s.last() == Some(&b'\r') {
            s = &s[..s.len() - 1];
        }
        Ok(Some(String::from_utf8_lossy(s).into_owned()))
    }
}

/// The data files named by the header field `field` of header `file`, for an array of `sizes`
/// whose files lie in or below `dir`.
pub(crate) struct DataFiles<'a> {
    pub file: &'a str,
    pub field: &'a Field,
    pub dir: &'a Path,
    pub sizes: &'a [u64],
    /// What the format calls the dimension of one file's data (`subdim`, `file dimension`).
    pub subdim_word: &'a str,
    /// Who needs the files, in messages (`the sizes need`, `DimSize needs`).
    pub sizes_need: &'a str,
    /// Whether files of the full dimension may split the data into equal slabs along its
    /// slowest axis (NRRD, as Teem reads it: with `subdim` equal to the dimension, `N` files
    /// each hold `sizes[dim−1]/N` slabs, and `N` must divide `sizes[dim−1]`).
    pub split_slowest: bool,
}

/// The shape of the data in each of `files` files of `subdim`-dimensional data of an array of
/// `sizes`: `sizes[..subdim]`, or with `subdim` equal to the dimension (the files split the
/// slowest axis into equal slabs, [`DataFiles::split_slowest`]) the slowest size divided by
/// `files`.
pub(crate) fn file_shape(sizes: &[u64], subdim: usize, files: usize) -> Vec<u64> {
    let mut shape = sizes[..subdim].to_vec();
    if subdim == sizes.len()
        && files > 1
        && let Some(last) = shape.last_mut()
    {
        *last /= files as u64;
    }
    shape
}

impl DataFiles<'_> {
    /// The dimension of one file's data: the token `t`, or one slice per file when it is absent.
    pub fn subdim(&self, t: Option<&&str>) -> Result<usize, IoError> {
        let dim = self.sizes.len();
        match t {
            None => Ok(dim - 1),
            Some(t) => t
                .parse::<usize>()
                .ok()
                .filter(|s| (1..=dim).contains(s))
                .ok_or_else(|| {
                    self.bad(format!(
                        "has {} '{t}'; it must be an integer from 1 to {dim}",
                        self.subdim_word
                    ))
                }),
        }
    }

    /// Files of `subdim`-dimensional data the sizes call for.
    fn count_for(&self, subdim: usize) -> u64 {
        self.sizes[subdim..].iter().product()
    }

    /// Checks that `count` files of `subdim`-dimensional data hold the array: exactly
    /// [`DataFiles::count_for`] of them, or, with [`DataFiles::split_slowest`] and `subdim`
    /// equal to the dimension, any count that divides the slowest size. `what` is the verb of
    /// the message (`lists`, `names`).
    fn check_count(&self, subdim: usize, count: u64, what: &str) -> Result<(), IoError> {
        let dim = self.sizes.len();
        if self.split_slowest && subdim == dim {
            let slowest = self.sizes[dim - 1];
            if count == 0 || !slowest.is_multiple_of(count) {
                return Err(self.bad(format!(
                    "{what} {count} files of {dim}D data, but they must split the slowest axis \
                     ({slowest} slices) into equal slabs: give a number of files that divides {slowest}"
                )));
            }
            return Ok(());
        }
        let want = self.count_for(subdim);
        if count != want {
            return Err(self.bad(format!(
                "{what} {count} file{}, but {} {want} files of {subdim}D data",
                if what == "lists" { " names" } else { "s" },
                self.sizes_need
            )));
        }
        Ok(())
    }

    fn bad(&self, reason: impl Into<String>) -> IoError {
        self.field.bad(self.file, reason)
    }

    /// The `LIST` form: the field's tokens are `LIST [subdim]`, `names` the file names listed.
    pub fn listed(
        &self,
        toks: &[&str],
        names: &[String],
    ) -> Result<(Vec<PathBuf>, usize), IoError> {
        if toks.len() > 2 {
            return Err(self.bad(format!("must be 'LIST' or 'LIST <{}>'", self.subdim_word)));
        }
        let subdim = self.subdim(toks.get(1))?;
        self.check_count(subdim, names.len() as u64, "lists")?;
        Ok((names.iter().map(|n| self.dir.join(n)).collect(), subdim))
    }

    /// The numbered form `format min max step [subdim]`: the files `format` names for
    /// `min, min + step, …, max` (`subdim`: the token after `step`).
    pub fn numbered(
        &self,
        format: &str,
        (min, max, step): (i64, i64, i64),
        subdim: Option<&&str>,
    ) -> Result<(Vec<PathBuf>, usize), IoError> {
        let subdim = self.subdim(subdim)?;
        if step == 0 {
            return Err(self.bad("has step 0"));
        }
        let span = max as i128 - min as i128;
        if span != 0 && (span < 0) != (step < 0) {
            return Err(self.bad(format!(
                "gives no file: counting from {min} to {max} in steps of {step}"
            )));
        }
        let count = span / step as i128 + 1;
        self.check_count(subdim, u64::try_from(count).unwrap_or(u64::MAX), "names")?;
        if count > MAX_FILES as i128 {
            return Err(unsupported(
                self.file,
                format!("{count} data files (bravais reads at most {MAX_FILES})"),
                "join the files into fewer, larger ones",
            ));
        }
        let mut paths = Vec::with_capacity(usize::try_from(count).unwrap_or(0));
        for i in 0..count {
            let n = min as i128 + i * step as i128;
            let name = printf_name(format, n as i64).map_err(|e| self.bad(e))?;
            paths.push(self.dir.join(name));
        }
        Ok((paths, subdim))
    }
}
