//! Scenario text to a [`Scenario`]: size and UTF-8 checks, nesting depth, and serde_json's
//! errors turned into messages that name the field (`goals[1]`, `obstacles[0].rect`).

use super::{Scenario, ScenarioError, MAX_DEPTH, MAX_SCENARIO_BYTES};

///
/// - At most [`MAX_SCENARIO_BYTES`] bytes; a leading UTF-8 byte-order mark is skipped.
/// - Bytes that are not UTF-8: [`ScenarioError::InvalidUtf8`] with the byte offset.
/// - Text that is not JSON: [`ScenarioError::NotJson`] with line and column.
/// - JSON of the wrong shape (an array, a string where a number belongs, a missing or unknown
///   key): [`ScenarioError::Field`] or [`ScenarioError::UnknownField`], naming the path
///   (`goals[1]`, `starts.rect`).
/// - More than [`MAX_GOALS`] goals, [`MAX_OBSTACLES`] shapes, [`MAX_PARTICLES`] particles:
///   an error naming the field.
pub fn parse_bytes(bytes: &[u8]) -> Result<Scenario, ScenarioError> {
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge { bytes: bytes.len() });
    }
    const BOM: &[u8] = b"\xEF\xBB\xBF";
    let (skipped, body) = match bytes.strip_prefix(BOM) {
        Some(rest) => (BOM.len(), rest),
        None => (0, bytes),
    };
    let text = std::str::from_utf8(body).map_err(|e| {
        let at = e.valid_up_to();
        let line = 1 + body[..at].iter().filter(|&&b| b == b'\n').count();
        ScenarioError::InvalidUtf8 { offset: skipped + at, byte: body[at], line }
    })?;
    parse_text(text)
}

/// [`parse_bytes`] of a string.
pub fn parse(json: &str) -> Result<Scenario, ScenarioError> {
    parse_bytes(json.as_bytes())
}

/// JSON text to a scenario with checked fields. The text is first read as any JSON value, so
/// that "not JSON" is told apart from "JSON of the wrong shape".
fn parse_text(json: &str) -> Result<Scenario, ScenarioError> {
    if let Some(offset) = too_deep(json) {
        let path = path_at(json, offset, true);
        return Err(ScenarioError::field(or_top(&path), format!("nested deeper than {MAX_DEPTH} levels (a scenario nests 4)")));
    }
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| json_error(json, &e, false))?;
    if !value.is_object() {
        // serde would accept a struct written as an array; the format is an object.
        let got = match value {
            serde_json::Value::Array(_) => "an array",
            serde_json::Value::String(_) => "a string",
            serde_json::Value::Number(_) => "a number",
            serde_json::Value::Bool(_) => "a boolean",
            _ => "null",
        };
        return Err(ScenarioError::field("scenario", format!("expected a JSON object {{\"name\": ..., \"size\": 64, ...}}, got {got}")));
    }
    let scenario: Scenario = serde_json::from_str(json).map_err(|e| json_error(json, &e, true))?;
    scenario.check_fields()?;
    Ok(scenario)
}

/// The byte offset where brackets outside strings first nest deeper than [`MAX_DEPTH`].
fn too_deep(json: &str) -> Option<usize> {
    let bytes = json.as_bytes();
    let (mut depth, mut i) = (0usize, 0usize);
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'{' | b'[' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(i);
                }
            }
            b'}' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// Turn a serde_json error into a [`ScenarioError`] naming the field at the error's position.
/// `is_json`: the text is known to be JSON, so the error is about its shape.
fn json_error(json: &str, e: &serde_json::Error, is_json: bool) -> ScenarioError {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    let offset = byte_offset(json, e.line(), e.column());
    let path = path_at(json, offset, true);
    if msg.starts_with("number out of range") {
        return ScenarioError::field(or_top(&path), format!("non-finite number ({msg}{suffix})"));
    }
    if !is_json && (e.is_syntax() || e.is_eof() || e.is_io()) {
        // The offending character itself is not part of the path.
        let path = path_at(json, offset.saturating_sub(1), true);
        let within = if path.is_empty() { String::new() } else { format!(" (in {path})") };
        return ScenarioError::NotJson(format!("{full}{within}"));
    }
    if msg == "trailing characters" {
        // serde_json's word for a fixed-size array with more elements than it takes.
        return ScenarioError::field(or_top(&path), format!("too many values in this array ({msg}{suffix})"));
    }
    if let Some(name) = quoted_name(&msg, "unknown field `") {
        // The object's own path: its last key is the unknown one (which may contain `.` or
        // `[`, so it is not cut off the joined path).
        let parent = path_at(json, offset, false);
        let field = if parent.is_empty() { name } else { format!("{parent}.{name}") };
        return ScenarioError::UnknownField { field, line: e.line(), column: e.column() };
    }
    if let Some(name) = quoted_name(&msg, "missing field `") {
        // The error is at the end of the object that lacks the field: its path, not its last
        // key. Once its closing brace is read, the object's path is the parent's last key.
        let closed = json.as_bytes()[..offset.min(json.len())].trim_ascii_end().ends_with(b"}");
        let object = path_at(json, offset, closed);
        let field = if object.is_empty() { name } else { format!("{object}.{name}") };
        return ScenarioError::field(field, "missing (this field is required)");
    }
    ScenarioError::field(or_top(&path), format!("{msg}{suffix}"))
}

/// The path, or `scenario` for the top level (`scenario[0]` if the top level is an array).
fn or_top(path: &str) -> String {
    if path.is_empty() || path.starts_with('[') {
        format!("scenario{path}")
    } else {
        path.to_string()
    }
}

/// The name between `prefix` and the next backquote of a serde message.
fn quoted_name(msg: &str, prefix: &str) -> Option<String> {
    let rest = msg.strip_prefix(prefix)?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Byte offset of serde_json's (1-based line, byte column) position.
fn byte_offset(json: &str, line: usize, column: usize) -> usize {
    let line_start: usize = json.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    (line_start + column).min(json.len())
}

/// One open container while scanning JSON text.
enum Frame {
    Object { key: Option<String>, expect_key: bool },
    Array { index: usize },
}

/// The path (`goals[1]`, `obstacles[0].rect`) of the value being read at byte `offset`. With
/// `last_key` false, the key of the innermost open object is left out (the object's own path).
pub fn path_at(json: &str, offset: usize, last_key: bool) -> String {
    let bytes = json.as_bytes();
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < offset.min(bytes.len()) {
        match bytes[i] {
            b'"' => {
                let (s, end) = read_string(bytes, i);
                if let Some(Frame::Object { key, expect_key: expect @ true }) = stack.last_mut() {
                    *key = Some(s);
                    *expect = false;
                }
                i = end;
                continue;
            }
            b'{' => stack.push(Frame::Object { key: None, expect_key: true }),
            b'[' => stack.push(Frame::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Array { index }) => *index += 1,
                Some(Frame::Object { expect_key, .. }) => *expect_key = true,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    if !last_key {
        if let Some(Frame::Object { key, .. }) = stack.last_mut() {
            *key = None;
        }
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object { key: Some(k), .. } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None, .. } => {}
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

/// Read the JSON string starting at the quote at `start`; returns its text (escapes decoded
/// where the string is complete) and the index after the closing quote (or the end of input).
fn read_string(bytes: &[u8], start: usize) -> (String, usize) {
    let mut i = start + 1;
    while i < bytes.len() && bytes[i] != b'"' {
        i += if bytes[i] == b'\\' { 2 } else { 1 };
    }
    let end = i.min(bytes.len());
    let decoded = (end < bytes.len())
        .then(|| std::str::from_utf8(&bytes[start..=end]).ok().and_then(|s| serde_json::from_str::<String>(s).ok()))
        .flatten();
    let text = decoded.unwrap_or_else(|| String::from_utf8_lossy(&bytes[start + 1..end]).into_owned());
    (text, end + 1)
}
