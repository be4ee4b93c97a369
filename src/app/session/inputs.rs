//! A front end's inputs checked and turned into the library's types: points, start regions,
//! seeds and the import options.

use serde_json::Value;

use crate::method::map::{Grid, Starts};

/// Flat x, y numbers as points on a map of `grid`; `name` is the input's name in messages.
pub fn points(grid: Grid, name: &str, xy: &[f32]) -> Result<Vec<[f32; 2]>, String> {
    if !xy.len().is_multiple_of(2) {
        return Err(format!("{name}: expected x, y pairs, got {} numbers", xy.len()));
    }
    xy.chunks_exact(2)
        .enumerate()
        .map(|(i, c)| {
            if !c[0].is_finite() || !c[1].is_finite() {
                return Err(format!("{name}[{i}]: non-finite number"));
            }
            if grid.cell_of([c[0], c[1]]).is_none() {
                return Err(format!("{name}[{i}]: ({}, {}) is outside the map ({grid})", c[0], c[1]));
            }
            Ok([c[0], c[1]])
        })
        .collect()
}

/// A start region from its kind ("anywhere", "rect" = [x, y, w, h], "points" = x0 y0 ...) and
/// numbers.
pub fn starts_from(grid: Grid, kind: &str, v: &[f32]) -> Result<Starts, String> {
    match (kind, v.len()) {
        ("anywhere", _) => Ok(Starts::Anywhere),
        ("points", 0) => Err("starts: expected x, y pairs of points, got 0 numbers".into()),
        ("points", _) => Ok(Starts::Points(points(grid, "starts", v)?)),
        ("rect", 4) => {
            let r = [v[0], v[1], v[2], v[3]];
            if r.iter().any(|x| !x.is_finite()) {
                return Err("starts: non-finite number".into());
            }
            if !(r[2] > 0.0 && r[3] > 0.0) {
                return Err(format!("starts: w and h must be positive, got {} x {}", r[2], r[3]));
            }
            if r[0] < 0.0 || r[1] < 0.0 || r[0] + r[2] > grid.width as f32 || r[1] + r[3] > grid.height as f32 {
                return Err(format!("starts: the rect must lie on the map ({grid})"));
            }
            Ok(Starts::Rect(r))
        }
        ("rect", n) => Err(format!("starts: a rect needs 4 numbers (x, y, w, h), got {n}")),
        (other, _) => Err(format!("starts: unknown kind '{other}' (expected 'anywhere', 'rect' or 'points')")),
    }
}

/// A seed from its decimal digits (the exact u64; JS numbers lose digits beyond 2^53).
pub fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim().parse().map_err(|_| format!("seed: expected an integer 0..={}, got '{s}'", u64::MAX))
}

/// The import options of a front end, a JSON object (every field optional; `null` is absent):
/// `size` (N, the longer side, or [W, H]), `cellM`, `pool` ("any" | "majority" | "nearest"),
/// `unknown` ("obstacle" | "free"), `threshold`, `negate`, `radius`, `crop` ([x, y, w, h]),
/// `seed` (decimal string or safe integer), and also `format` ("auto" | "ros" | "movingai" |
/// "image"), `goals` ([[x, y], ...] in output cells), `particles` and `name`. An unknown or
/// ill-typed field is an error naming it (`options.size: ...`).
pub fn import_options(json: &str) -> Result<crate::io::import::ScenarioOptions, String> {
    use crate::io::import::Target;
    let obj = options_object(json)?;
    let get = |k: &str| obj.get(k).filter(|v| !v.is_null());
    let mut o = crate::io::import::ScenarioOptions::default();
    let size = get("size").map(size_option).transpose()?;
    let cell_m = get("cellM").map(|v| number("cellM", v)).transpose()?;
    o.size = match (size, cell_m) {
        (Some(_), Some(_)) => return Err("options.cellM: give size or cellM, not both".into()),
        (Some(t), None) => Some(t),
        (None, Some(m)) => Some(Target::CellM(m)),
        (None, None) => None,
    };
    if let Some(v) = get("pool") {
        o.pool = text("pool", v)?.parse().map_err(|m| format!("options.pool: {m}"))?;
    }
    if let Some(v) = get("unknown") {
        o.unknown = Some(text("unknown", v)?.parse().map_err(|m| format!("options.unknown: {m}"))?);
    }
    if let Some(v) = get("format") {
        o.format = text("format", v)?.parse().map_err(|m| format!("options.format: {m}"))?;
    }
    o.threshold = get("threshold").map(|v| number("threshold", v)).transpose()?;
    o.negate = get("negate").map(|v| v.as_bool().ok_or_else(|| bad("negate", "true or false", v))).transpose()?;
    if let Some(v) = get("radius") {
        o.radius = whole("radius", v)?;
    }
    if let Some(v) = get("particles") {
        o.particles = whole("particles", v)?;
    }
    o.crop = get("crop").map(crop_option).transpose()?;
    if let Some(v) = get("goals") {
        o.goals = goals_option(v)?;
    }
    o.seed = get("seed").map(seed_option).transpose()?.unwrap_or(0);
    o.name = get("name").map(|v| text("name", v)).transpose()?;
    Ok(o)
}

/// The options' JSON object (empty text and `null` are no options); an unknown key is named.
fn options_object(json: &str) -> Result<serde_json::Map<String, Value>, String> {
    let text = if json.trim().is_empty() { "{}" } else { json };
    let value: Value = serde_json::from_str(text).map_err(|e| format!("options: not JSON: {e}"))?;
    let obj = match value {
        Value::Object(o) => o,
        Value::Null => Default::default(),
        other => return Err(format!("options: expected an object {{size, pool, radius, ...}}, got {other}")),
    };
    const KNOWN: [&str; 13] =
        ["size", "cellM", "pool", "unknown", "threshold", "negate", "radius", "crop", "seed", "format", "goals", "particles", "name"];
    if let Some(k) = obj.keys().find(|k| !KNOWN.contains(&k.as_str())) {
        return Err(format!("options.{k}: unknown option (expected one of {})", KNOWN.join(", ")));
    }
    Ok(obj)
}

fn bad(k: &str, what: &str, v: &Value) -> String {
    format!("options.{k}: expected {what}, got {v}")
}

fn whole(k: &str, v: &Value) -> Result<usize, String> {
    v.as_u64().map(|n| n as usize).ok_or_else(|| bad(k, "a whole number", v))
}

fn number(k: &str, v: &Value) -> Result<f32, String> {
    v.as_f64().map(|n| n as f32).ok_or_else(|| bad(k, "a number", v))
}

fn text(k: &str, v: &Value) -> Result<String, String> {
    v.as_str().map(str::to_string).ok_or_else(|| bad(k, "a string", v))
}

/// `size`: N (the longer side) or [W, H].
fn size_option(v: &Value) -> Result<crate::io::import::Target, String> {
    use crate::io::import::Target;
    match v {
        v if v.is_u64() => Ok(Target::Longest(whole("size", v)?)),
        Value::Array(a) if a.len() == 2 => Ok(Target::Cells(whole("size", &a[0])?, whole("size", &a[1])?)),
        v => Err(bad("size", "a number of cells or [width, height]", v)),
    }
}

/// `crop`: [x, y, w, h].
fn crop_option(v: &Value) -> Result<[usize; 4], String> {
    match v {
        Value::Array(a) if a.len() == 4 => {
            let c: Vec<usize> = a.iter().map(|x| whole("crop", x)).collect::<Result<_, _>>()?;
            Ok([c[0], c[1], c[2], c[3]])
        }
        v => Err(bad("crop", "[x, y, w, h]", v)),
    }
}

/// `goals`: [[x, y], ...].
fn goals_option(v: &Value) -> Result<Vec<[f32; 2]>, String> {
    let list = v.as_array().ok_or_else(|| bad("goals", "a list of [x, y]", v))?;
    list.iter()
        .map(|g| match g.as_array().map(Vec::as_slice) {
            Some([x, y]) => Ok([number("goals", x)?, number("goals", y)?]),
            _ => Err(bad("goals", "[x, y]", g)),
        })
        .collect()
}

/// `seed`: a decimal string or a safe integer.
fn seed_option(v: &Value) -> Result<u64, String> {
    match v {
        Value::String(s) => parse_seed(s).map_err(|m| format!("options.{m}")),
        v => v.as_u64().filter(|&n| n <= 9_007_199_254_740_991).ok_or_else(|| bad("seed", "a decimal string or a safe integer", v)),
    }
}
