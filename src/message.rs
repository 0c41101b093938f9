//! What bravais prints about its input (errors, warnings, notes): one sanitiser for every such
//! line, so that bytes from files, scenes and paths cannot act on the terminal and one line
//! stays one readable line.
//!
//! * **Control characters** — C0 (U+0000–U+001F: ESC, BEL, CR, LF, …), DEL (U+007F) and C1
//!   (U+0080–U+009F, which some terminals take as CSI and OSC) — are written as Rust escapes
//!   (`\u{1b}`), so a scene holding `ESC]0;title BEL` or `ESC[2J` shows those bytes instead of
//!   retitling or clearing the terminal. Other characters, non-ASCII letters of file names
//!   included, are kept.
//! * **Length**: a line longer than [`MAX_CHARS`] characters (a folder of a thousand series, a
//!   fuzzed 40 kB TOML line quoted back) keeps its first [`MAX_CHARS`] and says how many more
//!   there were.

/// The longest line printed whole, in characters.
pub const MAX_CHARS: usize = 2000;

/// `s` with every control character escaped (module documentation).
pub fn escaped(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// `s` as one printable line: control characters escaped (line breaks too), at most
/// [`MAX_CHARS`] characters and then a count of the rest.
pub fn line(s: &str) -> String {
    let e = escaped(s);
    let n = e.chars().count();
    if n <= MAX_CHARS {
        return e;
    }
    let head: String = e.chars().take(MAX_CHARS).collect();
    format!("{head}… ({} more characters)", n - MAX_CHARS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminal_controls_are_shown_not_obeyed() {
        let hostile = "scene.toml: unknown mode '\u{1b}]0;pwned\u{7}\u{1b}[2J\u{9b}31m\u{7f}'";
        let l = line(hostile);
        assert!(!l.chars().any(|c| c.is_control()), "{l:?}");
        assert!(l.contains(r"\u{1b}]0;pwned\u{7}\u{1b}[2J"), "{l}");
        assert!(l.contains(r"\u{9b}31m\u{7f}"), "{l}");
        assert_eq!(line("a\nb\tc"), r"a\nb\tc");
        // letters of other scripts stay
        assert_eq!(line("/données/tête.nrrd: ok"), "/données/tête.nrrd: ok");
    }

    #[test]
    fn long_lines_are_summarised() {
        let l = line(&"x".repeat(MAX_CHARS + 41));
        assert!(
            l.ends_with("… (41 more characters)"),
            "{}",
            &l[l.len() - 40..]
        );
        assert_eq!(
            l.chars().count(),
            MAX_CHARS + "… (41 more characters)".chars().count()
        );
        assert_eq!(line(&"y".repeat(MAX_CHARS)), "y".repeat(MAX_CHARS));
    }
}
