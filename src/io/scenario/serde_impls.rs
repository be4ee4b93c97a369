//! serde for the fields that take more than one form: starts (a rect or points), size (a side or
//! `[W, H]`) and mask (rows or `{"png": ...}`).

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

use super::{MaskSpec, Shape, SizeSpec, StartsSpec};

impl Serialize for StartsSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            StartsSpec::Rect(r) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("rect", r)?;
                m.end()
            }
            StartsSpec::Points(p) => p.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for StartsSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StartsVisitor)
    }
}

struct StartsVisitor;

impl<'de> Visitor<'de> for StartsVisitor {
    type Value = StartsSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("{\"rect\": [x, y, w, h]} or a list of [x, y] points")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<StartsSpec, A::Error> {
        let mut points = Vec::new();
        while let Some(p) = seq.next_element::<[f32; 2]>()? {
            points.push(p);
        }
        Ok(StartsSpec::Points(points))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<StartsSpec, A::Error> {
        let mut rect = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "rect" {
                return Err(de::Error::unknown_field(&key, &["rect"]));
            }
            if rect.is_some() {
                return Err(de::Error::duplicate_field("rect"));
            }
            rect = Some(map.next_value::<[f32; 4]>()?);
        }
        rect.map(StartsSpec::Rect).ok_or_else(|| de::Error::missing_field("rect"))
    }
}

// ---------------------------------------------------------------------------------------------
// serde for SizeSpec (a number or [W, H]) and MaskSpec (rows or {"png": ...})
// ---------------------------------------------------------------------------------------------

impl Serialize for SizeSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SizeSpec::Side(n) => n.serialize(s),
            SizeSpec::Dims(d) => d.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for SizeSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SizeVisitor)
    }
}

struct SizeVisitor;

impl<'de> Visitor<'de> for SizeVisitor {
    type Value = SizeSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a side in cells (64) or [width, height]")
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<SizeSpec, E> {
        Ok(SizeSpec::Side(usize::try_from(v).unwrap_or(usize::MAX)))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<SizeSpec, A::Error> {
        let w = seq.next_element::<usize>()?.ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let h = seq.next_element::<usize>()?.ok_or_else(|| de::Error::invalid_length(1, &self))?;
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(de::Error::invalid_length(3, &self));
        }
        Ok(SizeSpec::Dims([w, h]))
    }
}

impl Serialize for MaskSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            MaskSpec::Rows(rows) => rows.serialize(s),
            MaskSpec::Png(data) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("png", data)?;
                m.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for MaskSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(MaskVisitor)
    }
}

struct MaskVisitor;

impl<'de> Visitor<'de> for MaskVisitor {
    type Value = MaskSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of rows (\"#\" = obstacle) or {\"png\": \"<base64>\"}")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<MaskSpec, A::Error> {
        let mut rows = Vec::new();
        while let Some(r) = seq.next_element::<String>()? {
            rows.push(r);
        }
        Ok(MaskSpec::Rows(rows))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<MaskSpec, A::Error> {
        let mut png = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "png" {
                return Err(de::Error::unknown_field(&key, &["png"]));
            }
            if png.is_some() {
                return Err(de::Error::duplicate_field("png"));
            }
            png = Some(map.next_value::<String>()?);
        }
        png.map(MaskSpec::Png).ok_or_else(|| de::Error::missing_field("png"))
    }
}

// ---------------------------------------------------------------------------------------------
// serde for Shape: an object of exactly one key, rect or disc; any other key is named
// ---------------------------------------------------------------------------------------------

impl<'de> Deserialize<'de> for Shape {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(ShapeVisitor)
    }
}

struct ShapeVisitor;

impl<'de> Visitor<'de> for ShapeVisitor {
    type Value = Shape;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("{\"rect\": [x, y, w, h]} or {\"disc\": [cx, cy, r]}")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Shape, A::Error> {
        const KEYS: &[&str] = &["rect", "disc"];
        let mut shape = None;
        while let Some(key) = map.next_key::<String>()? {
            let next = match key.as_str() {
                "rect" => Shape::Rect(map.next_value()?),
                "disc" => Shape::Disc(map.next_value()?),
                _ => return Err(de::Error::unknown_field(&key, KEYS)),
            };
            if shape.is_some() {
                return Err(de::Error::custom(format!("a shape has one key, rect or disc; \"{key}\" is a second one")));
            }
            shape = Some(next);
        }
        shape.ok_or_else(|| de::Error::custom("a shape needs a key, rect or disc"))
    }
}
