//! Moving AI benchmark `.map` files (Sturtevant 2012).

use super::{line_err, ImportError, Occupancy, MAX_SIDE};

/// Parse a Moving AI benchmark `.map` (`name` is used in the messages only).
pub fn parse_movingai(name: &str, bytes: &[u8]) -> Result<Occupancy, ImportError> {
    // A final line end ends the last line; it does not start an empty one.
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut lines = body.split(|&b| b == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).enumerate().map(|(i, l)| (i + 1, l));
    let (mut height, mut width, mut typ) = (None, None, None);
    let mut last = 0;
    loop {
        let Some((n, raw)) = lines.next() else {
            return Err(line_err(name, last + 1, "the file ends before the header's \"map\" line (type octile, height H, width W, map)"));
        };
        last = n;
        let text = String::from_utf8_lossy(raw);
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            [] => continue,
            ["type", t] => typ = Some(t.to_string()),
            ["height", h] => height = Some(side(name, n, "height", h)?),
            ["width", w] => width = Some(side(name, n, "width", w)?),
            ["map"] => break,
            _ => {
                let shown: String = text.chars().take(40).collect();
                return Err(line_err(
                    name,
                    n,
                    format!("expected a header line (type octile, height H, width W, then map), got \"{shown}\""),
                ));
            }
        }
    }
    for (what, missing) in [("type", typ.is_none()), ("height", height.is_none()), ("width", width.is_none())] {
        if missing {
            return Err(line_err(name, last, format!("the header has no \"{what}\" line before \"map\"")));
        }
    }
    let (width, height) = (width.unwrap_or(0), height.unwrap_or(0));
    let mut obstacle = Vec::with_capacity(width * height);
    for row in 0..height {
        let Some((n, raw)) = lines.next() else {
            return Err(line_err(name, last + 1, format!("the file ends after {row} rows, the header says height {height}")));
        };
        last = n;
        if raw.len() != width {
            return Err(line_err(name, n, format!("row has {} characters, the header says width {width}", raw.len())));
        }
        for (col, &c) in raw.iter().enumerate() {
            obstacle.push(match c {
                b'.' | b'G' | b'S' => false,
                b'@' | b'O' | b'T' | b'W' => true,
                _ => {
                    return Err(line_err(
                        name,
                        n,
                        format!("column {}: unknown character {:?} (passable: . G S; blocked: @ O T W)", col + 1, char::from(c)),
                    ))
                }
            });
        }
    }
    if let Some((n, _)) = lines.find(|(_, l)| !l.iter().all(u8::is_ascii_whitespace)) {
        return Err(line_err(name, n, format!("more rows than the header's height {height}")));
    }
    Ok(Occupancy { width, height, obstacle, cell_m: None })
}

/// A `.map` header side: a whole number in 1..=MAX_SIDE.
fn side(name: &str, line: usize, what: &str, text: &str) -> Result<usize, ImportError> {
    match text.parse::<u64>() {
        Ok(v) if v > MAX_SIDE as u64 => Err(line_err(name, line, format!("{what} {v} is larger than {MAX_SIDE}"))),
        Ok(v) if v >= 1 => Ok(v as usize),
        _ => Err(line_err(name, line, format!("{what} must be a whole number in 1..={MAX_SIDE}, got \"{text}\""))),
    }
}
