//! Deserialisation helpers for scene files: vectors of exactly three numbers, and a
//! colour by name or by value, with messages in the user's terms (no type names).

use crate::math::Vec3;
use serde::Deserialize;
use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use std::fmt;

struct Exact3;

impl<'de> Visitor<'de> for Exact3 {
    type Value = [f32; 3];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a vector of exactly three numbers [x, y, z]")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = [0.0f32; 3];
        for (k, slot) in v.iter_mut().enumerate() {
            *slot = seq
                .next_element::<f32>()?
                .ok_or_else(|| de::Error::invalid_length(k, &self))?;
        }
        let mut n = 3;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            n += 1;
        }
        if n != 3 {
            return Err(de::Error::invalid_length(n, &self));
        }
        Ok(v)
    }
}

/// `[x, y, z]`, refusing two or four numbers.
pub fn exact3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    d.deserialize_seq(Exact3)
}

/// `[x, y, z]` as a value of its own, so that `Option` can wrap it (`null` in JSON).
struct V3([f32; 3]);

impl<'de> serde::Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        exact3(d).map(V3)
    }
}

/// An optional `[x, y, z]`.
pub fn exact3_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    Ok(Option::<V3>::deserialize(d)?.map(|v| v.0))
}

/// An optional `[x, y, z]` as a vector.
pub fn vec3_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec3>, D::Error> {
    Ok(exact3_opt(d)?.map(Vec3::from))
}

/// A colour: `"red-wine"`, `"water"` or `[r, g, b]`.
#[derive(Clone, Debug, PartialEq)]
pub enum RawColour {
    /// A name.
    Named(String),
    /// Linear RGB, each in 0..1.
    Rgb([f32; 3]),
}

impl<'de> serde::Deserialize<'de> for RawColour {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Colour;
        impl<'de> Visitor<'de> for Colour {
            type Value = RawColour;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour: \"red-wine\", \"water\" or [r, g, b] (linear, 0 to 1)")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<RawColour, E> {
                Ok(RawColour::Named(s.to_owned()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RawColour, A::Error> {
                Exact3.visit_seq(seq).map(RawColour::Rgb)
            }
        }
        d.deserialize_any(Colour)
    }
}

/// Turns serde's type words into the user's: `usize` → "a whole number", and so on.
pub fn humanise(message: &str) -> String {
    let mut m = message.to_owned();
    for (from, to) in [
        ("expected usize", "expected a whole number"),
        ("expected u64", "expected a whole number"),
        ("expected u32", "expected a whole number"),
        ("expected i64", "expected a whole number"),
        ("expected i128", "expected a whole number"),
        ("expected u128", "expected a whole number"),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
        ("invalid type: floating point", "invalid type: the number"),
        ("invalid type: integer", "invalid type: the whole number"),
        ("as i128", ""),
        ("as u128", ""),
    ] {
        m = m.replace(from, to);
    }
    m
}
