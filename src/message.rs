//! What bravais prints about its input (errors, warnings, notes): one sanitiser for every such
//! line, so that bytes from files, scenes and paths cannot act on the terminal and one line
//! stays one readable line.
//!
//! * **Control characters** — C0 (U+0000–U+001F: ESC, BEL, CR, LF, …), DEL (U+007F) and C1
//!   (U+0080–U+009F, which some terminals take as CSI and OSC) — are written as Rust escapes
//!   (`\u{1b}`), so a scene holding `ESC]0;title BEL` or `ESC[2J` shows those bytes instead of
//!   retitling or clearing the terminal. Other characters, non-ASCII letters of file names
//!   included, are kept.
//! * **Length**: a line longer than [`MAX_CHARS`] characters (a fuzzed 40 kB TOML line quoted
//!   back) keeps its first [`MAX_CHARS`] and says how many more there were; an error that lists
//!   things one per line ([`text`]: the series of a study folder) keeps its line breaks, at
//!   most [`MAX_LINES`] lines and then a count of the rest.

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

/// The most lines a message prints ([`text`]); the rest are counted.
pub const MAX_LINES: usize = 40;

/// `s` as printable lines: each line as [`line`] makes it, the line breaks kept (an error that
/// lists what to open, one per line), at most [`MAX_LINES`] and then a count of the rest (a
/// study folder of a thousand series).
pub fn text(s: &str) -> String {
    let lines: Vec<&str> = s.split('\n').collect();
    let mut out: Vec<String> = lines.iter().take(MAX_LINES).map(|l| line(l)).collect();
    if lines.len() > MAX_LINES {
        out.push(format!("  … ({} more lines)", lines.len() - MAX_LINES));
    }
    out.join("\n")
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
    fn lists_keep_their_lines_up_to_a_count() {
        assert_eq!(text("a:\n  b\u{1b}\n  c"), "a:\n  b\\u{1b}\n  c");
        let long: Vec<String> = (0..MAX_LINES + 5).map(|i| format!("  {i}")).collect();
        let t = text(&long.join("\n"));
        assert_eq!(t.lines().count(), MAX_LINES + 1);
        assert!(t.ends_with("  … (5 more lines)"), "{t}");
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
