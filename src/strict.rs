//! Strict deserialisation of fixed-length number arrays.
//!
//! serde's `[f64; N]` reads the first N elements of a sequence and the `toml` crate does
//! not check that nothing follows, so `position_mm = [1, 2, "junk", {a = 1}]` loaded as
//! `[1, 2]`. Every fixed-length key of the scene and asset files goes through
//! [`array`] (or [`option_array`], [`vec_of_arrays`]), which counts the elements and
//! refuses any other number of them.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};

/// `N` numbers exactly; see the module doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact<const N: usize>(pub [f64; N]);

struct ExactVisitor<const N: usize>(PhantomData<[f64; N]>);

impl<'de, const N: usize> Visitor<'de> for ExactVisitor<N> {
    type Value = Exact<N>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of exactly {N} numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = [0.0; N];
        for (i, slot) in out.iter_mut().enumerate() {
            match seq.next_element::<f64>()? {
                Some(v) => *slot = v,
                None => {
                    return Err(de::Error::custom(format!(
                        "expected an array of exactly {N} numbers, found {i}"
                    )));
                }
            }
        }
        let mut extra = 0usize;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::custom(format!(
                "expected an array of exactly {N} numbers, found {}",
                N + extra
            )));
        }
        Ok(Exact(out))
    }
}

impl<'de, const N: usize> serde::Deserialize<'de> for Exact<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(ExactVisitor::<N>(PhantomData))
    }
}

/// `#[serde(deserialize_with = "crate::strict::array")]` for a `[f64; N]` field.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    <Exact<N> as serde::Deserialize>::deserialize(d).map(|e| e.0)
}

/// The same for an `Option<[f64; N]>` field (use with `#[serde(default)]`).
pub fn option_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    <Option<Exact<N>> as serde::Deserialize>::deserialize(d).map(|o| o.map(|e| e.0))
}

/// The same for a `Vec<[f64; N]>` field.
pub fn vec_of_arrays<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Vec<[f64; N]>, D::Error> {
    <Vec<Exact<N>> as serde::Deserialize>::deserialize(d)
        .map(|v| v.into_iter().map(|e| e.0).collect())
}

/// The same for an `Option<Vec<[f64; N]>>` field (use with `#[serde(default)]`).
pub fn option_vec_of_arrays<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    <Option<Vec<Exact<N>>> as serde::Deserialize>::deserialize(d)
        .map(|o| o.map(|v| v.into_iter().map(|e| e.0).collect()))
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, Debug)]
    struct T {
        #[serde(deserialize_with = "super::array")]
        p: [f64; 2],
    }

    #[test]
    fn extra_and_missing_elements_are_refused() {
        assert_eq!(toml::from_str::<T>("p = [1, 2.5]").unwrap().p, [1.0, 2.5]);
        let e = toml::from_str::<T>("p = [1, 2, \"junk\", {a = 1}]").unwrap_err();
        assert!(e.message().contains("exactly 2 numbers, found 4"), "{e}");
        let e = toml::from_str::<T>("p = [1]").unwrap_err();
        assert!(e.message().contains("found 1"), "{e}");
        assert!(toml::from_str::<T>("p = [1, \"x\"]").is_err());
    }
}
