//! Log categories and the message escaping the FMI logger needs.

/// The log categories every FMU of this layer declares (standard FMI 2.0 names).
pub const CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Informational messages: initialization, resets, state changes",
    ),
    ("logStatusWarning", "Messages accompanying fmi2Warning"),
    ("logStatusDiscard", "Messages accompanying fmi2Discard"),
    ("logStatusError", "Messages accompanying fmi2Error"),
    ("logStatusFatal", "Messages accompanying fmi2Fatal"),
    ("logAll", "All messages"),
];

/// Index of a category in [`CATEGORIES`].
pub fn category_index(name: &str) -> Option<usize> {
    CATEGORIES.iter().position(|(n, _)| *n == name)
}

/// Escape text for the FMI logger: the message is a printf format string (`%` -> `%%`) in which
/// `#<type><vr>#` names a variable (`#` -> `##`). NUL bytes cannot cross a C string and are
/// replaced by U+FFFD.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '%' => out.push_str("%%"),
            '#' => out.push_str("##"),
            '\0' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_percent_hash_and_nul() {
        assert_eq!(escape("50% of #r1#"), "50%% of ##r1##");
        assert_eq!(escape("a\0b"), "a\u{FFFD}b");
        assert_eq!(escape("plain"), "plain");
    }

    #[test]
    fn standard_categories_are_declared() {
        for name in [
            "logEvents",
            "logStatusWarning",
            "logStatusDiscard",
            "logStatusError",
            "logStatusFatal",
            "logAll",
        ] {
            assert!(category_index(name).is_some(), "{name}");
        }
        assert_eq!(category_index("logNonsense"), None);
    }
}
