//! Text taken from files (scenario names, messages that quote a file) made safe to print: a
//! terminal obeys control characters (an escape sequence can move the cursor, retitle the
//! window or hide what follows), so they are shown as escapes instead.

use std::fmt::Write as _;

/// `text` with every control character (C0, DEL and C1, including line breaks and tabs)
/// written as its Rust escape (`\n`, `\t`, `\u{1b}`); everything else is kept as it is.
pub fn escape_controls(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if c.is_control() {
            let _ = write!(out, "{}", c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::escape_controls;

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(escape_controls("maze \u{e9}t\u{e9}"), "maze \u{e9}t\u{e9}");
        assert_eq!(escape_controls("a\u{1b}[2Jb"), "a\\u{1b}[2Jb");
        assert_eq!(escape_controls("x\ny\tz\r"), "x\\ny\\tz\\r");
        assert_eq!(escape_controls("\u{7f}\u{9b}"), "\\u{7f}\\u{9b}");
    }
}
