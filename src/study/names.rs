//! How the study's text names things: sample counts (`1.25 M`, `250 k`) and signals
//! (`Marschner–Lobb`), the same in the report, the charts and the image grid.

/// `1.25 M`, `250 k`.
pub fn count_label(n: f64) -> String {
    if n >= 1e6 {
        let m = n / 1e6;
        if (m - m.round()).abs() < 0.05 {
            format!("{:.0} M", m)
        } else {
            format!("{m:.2} M")
        }
    } else {
        format!("{:.0} k", n / 1e3)
    }
}

/// The title of a signal by its name (`ml`, `sphere`; anything else is the ramp).
pub fn signal_title(s: &str) -> &'static str {
    match s {
        "ml" => "Marschner–Lobb",
        "sphere" => "sphere",
        _ => "ramp",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_labels() {
        assert_eq!(count_label(250_000.0), "250 k");
        assert_eq!(count_label(2_000_000.0), "2 M");
        assert_eq!(count_label(2_560_000.0), "2.56 M");
    }

    #[test]
    fn signal_titles() {
        assert_eq!(signal_title("ml"), "Marschner–Lobb");
        assert_eq!(signal_title("sphere"), "sphere");
    }
}
