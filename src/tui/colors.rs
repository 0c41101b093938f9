//! How many colours the terminal shows: 24-bit or the xterm 256-colour palette (`--colors`).
//!
//! `COLORTERM=truecolor` is the usual sign, but SSH does not forward it by default and tmux 3.3
//! does not set it, so `auto` decides in this order (the first rule that answers wins):
//!
//! 1. `COLORTERM` is `truecolor` or `24bit`: 24-bit.
//! 2. Inside tmux (`TMUX` set): 24-bit. tmux keeps RGB cells and, for an outer terminal without
//!    the `RGB`/`Tc` capability, maps them to the 256-colour palette itself (its `tty_check_fg`),
//!    so 24-bit is never worse there.
//! 3. `TERM` names a direct-colour terminfo entry (`*-direct`, `*truecolor*`, `*24bit*`) or a
//!    terminal that always has 24-bit colour (`xterm-kitty`, `alacritty`, `wezterm`, `foot*`,
//!    `contour`, `xterm-ghostty`), or `TERM_PROGRAM` is one (`iTerm.app`, `WezTerm`, `vscode`,
//!    `ghostty`): 24-bit.
//! 4. Ask the terminal (both ends of an SSH connection see the same bytes): XTGETTCAP for the
//!    terminfo capabilities `RGB` and `Tc` (`DCS + q 524742 ST`, `DCS + q 5463 ST`; a terminal
//!    that has one answers `DCS 1 + r …`), followed by primary device attributes (`CSI c`),
//!    which every terminal answers, so the wait ends as soon as the answers are in, and after
//!    at most [`QUERY_TIMEOUT_MS`] on a terminal that answers nothing.
//! 5. Otherwise 256 colours.

use std::time::Duration;

use super::halfblock::Palette;

/// Longest wait for the terminal's answer to the colour query.
pub const QUERY_TIMEOUT_MS: u64 = 300;

/// What `--colors` asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ColorChoice {
    /// Decide from the environment and the terminal (module documentation).
    #[default]
    Auto,
    /// 24-bit colour, whatever the terminal says.
    TrueColor,
    /// The xterm 256-colour palette.
    Indexed256,
}

impl std::str::FromStr for ColorChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "auto" => Ok(ColorChoice::Auto),
            "truecolor" | "24bit" | "24-bit" => Ok(ColorChoice::TrueColor),
            "256" => Ok(ColorChoice::Indexed256),
            _ => Err(format!(
                "unknown colour mode '{s}'; use auto, truecolor or 256"
            )),
        }
    }
}

/// The palette for `choice` in this process's environment and terminal; with `Auto` this may
/// ask the terminal (so it runs before the viewer reads any event).
pub fn detect(choice: ColorChoice) -> Palette {
    match choice {
        ColorChoice::TrueColor => Palette::TrueColor,
        ColorChoice::Indexed256 => Palette::Indexed256,
        ColorChoice::Auto => from_env(&|k| std::env::var(k).ok())
            .or_else(ask_terminal)
            .unwrap_or(Palette::Indexed256),
    }
}

/// Rules 1–3 of the module documentation on the variables `var` returns; `None` when they do
/// not decide.
pub fn from_env(var: &dyn Fn(&str) -> Option<String>) -> Option<Palette> {
    if matches!(var("COLORTERM").as_deref(), Some("truecolor" | "24bit")) {
        return Some(Palette::TrueColor);
    }
    if var("TMUX").is_some_and(|t| !t.is_empty()) {
        return Some(Palette::TrueColor);
    }
    let term = var("TERM").unwrap_or_default().to_ascii_lowercase();
    let direct = term.ends_with("-direct") || term.contains("truecolor") || term.contains("24bit");
    let known = matches!(
        term.as_str(),
        "xterm-kitty" | "alacritty" | "wezterm" | "contour" | "xterm-ghostty"
    ) || term.starts_with("foot");
    let program = matches!(
        var("TERM_PROGRAM").as_deref(),
        Some("iTerm.app" | "WezTerm" | "vscode" | "ghostty")
    );
    (direct || known || program).then_some(Palette::TrueColor)
}

/// The query of rule 4: XTGETTCAP `RGB` and `Tc`, then DA1.
pub const QUERY: &[u8] = b"\x1bP+q524742\x1b\\\x1bP+q5463\x1b\\\x1b[c";

/// What the terminal's answer `reply` to [`QUERY`] says: `Some(true)` when it has `RGB` or `Tc`,
/// `Some(false)` when the DA1 answer came without, `None` when the answer is not complete.
pub fn parse_reply(reply: &[u8]) -> Option<bool> {
    let has = |needle: &[u8]| reply.windows(needle.len()).any(|w| w == needle);
    if has(b"\x1bP1+r524742") || has(b"\x1bP1+r5463") {
        return Some(true);
    }
    // DA1: CSI ? … c
    let da1 = reply
        .windows(3)
        .position(|w| w == b"\x1b[?")
        .is_some_and(|i| reply[i..].contains(&b'c'));
    da1.then_some(false)
}

/// Rule 4: asks the terminal on standard input and output; `None` without a terminal, on an
/// error, or when nothing answers in time.
#[cfg(target_os = "linux")]
fn ask_terminal() -> Option<Palette> {
    use std::io::{IsTerminal, Write};
    if !(std::io::stdin().is_terminal() && std::io::stdout().is_terminal()) {
        return None;
    }
    let raw_before = ratatui::crossterm::terminal::is_raw_mode_enabled().unwrap_or(false);
    if !raw_before {
        ratatui::crossterm::terminal::enable_raw_mode().ok()?;
    }
    let answer = (|| {
        let mut out = std::io::stdout();
        out.write_all(QUERY).ok()?;
        out.flush().ok()?;
        let deadline = std::time::Instant::now() + Duration::from_millis(QUERY_TIMEOUT_MS);
        let mut reply = Vec::new();
        loop {
            if let Some(yes) = parse_reply(&reply) {
                return Some(yes);
            }
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return None;
            }
            let mut fd = libc::pollfd {
                fd: 0,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd for the duration of the call.
            let n = unsafe { libc::poll(&mut fd, 1, left.as_millis() as libc::c_int) };
            if n <= 0 {
                return None;
            }
            let mut buf = [0u8; 256];
            // SAFETY: reads at most `buf.len()` bytes into `buf` from standard input.
            let got = unsafe { libc::read(0, buf.as_mut_ptr().cast(), buf.len()) };
            if got <= 0 {
                return None;
            }
            reply.extend_from_slice(&buf[..got as usize]);
        }
    })();
    if !raw_before {
        let _ = ratatui::crossterm::terminal::disable_raw_mode();
    }
    answer.map(|yes| {
        if yes {
            Palette::TrueColor
        } else {
            Palette::Indexed256
        }
    })
}

#[cfg(not(target_os = "linux"))]
fn ask_terminal() -> Option<Palette> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let v: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k: &str| v.iter().find(|(n, _)| n == k).map(|(_, x)| x.clone())
    }

    #[test]
    fn environment_rules() {
        let tc = Some(Palette::TrueColor);
        assert_eq!(from_env(&env(&[("COLORTERM", "truecolor")])), tc);
        assert_eq!(from_env(&env(&[("COLORTERM", "24bit")])), tc);
        // tmux without COLORTERM (tmux 3.3 sets none): tmux downsamples by itself
        assert_eq!(
            from_env(&env(&[
                ("TMUX", "/tmp/tmux-0/default,1,0"),
                ("TERM", "tmux-256color")
            ])),
            tc
        );
        assert_eq!(from_env(&env(&[("TERM", "xterm-direct")])), tc);
        assert_eq!(from_env(&env(&[("TERM", "xterm-kitty")])), tc);
        assert_eq!(from_env(&env(&[("TERM", "foot-extra")])), tc);
        assert_eq!(from_env(&env(&[("TERM_PROGRAM", "iTerm.app")])), tc);
        // these do not decide: the terminal is asked
        assert_eq!(from_env(&env(&[("TERM", "xterm-256color")])), None);
        assert_eq!(from_env(&env(&[("COLORTERM", "yes"), ("TMUX", "")])), None);
        assert_eq!(from_env(&env(&[])), None);
    }

    #[test]
    fn terminal_replies() {
        // xterm with RGB: DCS 1 + r 524742 = … ST, then DA1
        assert_eq!(
            parse_reply(b"\x1bP1+r524742=382F382F38\x1b\\\x1bP0+r5463\x1b\\\x1b[?64;1;2c"),
            Some(true)
        );
        assert_eq!(parse_reply(b"\x1bP1+r5463\x1b\\"), Some(true));
        // no capability, only the DA1 answer
        assert_eq!(parse_reply(b"\x1bP0+r524742\x1b\\\x1b[?1;2c"), Some(false));
        assert_eq!(parse_reply(b"\x1b[?62;22c"), Some(false));
        // incomplete: keep reading
        assert_eq!(parse_reply(b"\x1bP0+r5247"), None);
        assert_eq!(parse_reply(b"\x1b[?62;2"), None);
        assert_eq!(parse_reply(b""), None);
    }

    #[test]
    fn choices_parse() {
        assert_eq!("auto".parse(), Ok(ColorChoice::Auto));
        assert_eq!("truecolor".parse(), Ok(ColorChoice::TrueColor));
        assert_eq!("256".parse(), Ok(ColorChoice::Indexed256));
        assert!(
            "16".parse::<ColorChoice>()
                .unwrap_err()
                .contains("auto, truecolor or 256")
        );
        assert_eq!(detect(ColorChoice::Indexed256), Palette::Indexed256);
        assert_eq!(detect(ColorChoice::TrueColor), Palette::TrueColor);
    }
}
