//! Deserialisation helpers for scene files: vectors of exactly three numbers, and a
//! colour by name or by value, with messages in the user's terms (no type names).

use crate::math::Vec3;
use serde::Deserialize;
use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use std::fmt;

/// A sequence of exactly `N` values, described as `expecting` in messages.
struct Exact<T, const N: usize> {
    expecting: &'static str,
    item: std::marker::PhantomData<T>,
}

impl<T, const N: usize> Exact<T, N> {
    const fn new(expecting: &'static str) -> Self {
        Self {
            expecting,
            item: std::marker::PhantomData,
        }
    }
}

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de> for Exact<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.expecting)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = [T::default(); N];
        for (k, slot) in v.iter_mut().enumerate() {
            *slot = seq
                .next_element::<T>()?
                .ok_or_else(|| de::Error::invalid_length(k, &self))?;
        }
        // Counted to the end, so that the message says how many there were.
        let mut n = N;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            n += 1;
        }
        if n != N {
            return Err(de::Error::invalid_length(n, &self));
        }
        Ok(v)
    }
}

const THREE: &str = "a vector of exactly three numbers [x, y, z]";
const AXIS_ANGLE: &str = "exactly four numbers [x, y, z, degrees]";
const TIME_ANGLE: &str = "a pair of exactly two numbers [time_s, angle_deg]";

/// `[x, y, z]`, refusing two or four numbers.
pub fn exact3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    d.deserialize_seq(Exact::<f32, 3>::new(THREE))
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

/// `[x, y, z, degrees]` as a value of its own.
struct AxisAngle([f32; 4]);

impl<'de> serde::Deserialize<'de> for AxisAngle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(Exact::<f32, 4>::new(AXIS_ANGLE))
            .map(AxisAngle)
    }
}

/// An optional axis and angle `[x, y, z, degrees]`, refusing three or five numbers.
pub fn axis_angle_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 4]>, D::Error> {
    Ok(Option::<AxisAngle>::deserialize(d)?.map(|v| v.0))
}

/// `[time_s, angle_deg]` as a value of its own.
struct TimeAngle([f64; 2]);

impl<'de> serde::Deserialize<'de> for TimeAngle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(Exact::<f64, 2>::new(TIME_ANGLE))
            .map(TimeAngle)
    }
}

/// An optional list of `[time_s, angle_deg]` pairs, each of exactly two numbers.
pub fn time_angles_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
    Ok(Option::<Vec<TimeAngle>>::deserialize(d)?.map(|v| v.into_iter().map(|p| p.0).collect()))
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
                Exact::<f32, 3>::new(THREE)
                    .visit_seq(seq)
                    .map(RawColour::Rgb)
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
