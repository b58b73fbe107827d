//! Serialising nalgebra points and vectors as `[x, y]` (nalgebra's serde
//! feature is not enabled in this crate).

use nalgebra::{Point2, Vector2};
use serde::Serializer;
use serde::ser::SerializeTuple;

pub(crate) fn ser_point<S: Serializer>(p: &Point2<f64>, s: S) -> Result<S::Ok, S::Error> {
    let mut t = s.serialize_tuple(2)?;
    t.serialize_element(&p.x)?;
    t.serialize_element(&p.y)?;
    t.end()
}

pub(crate) fn ser_vector<S: Serializer>(v: &Vector2<f64>, s: S) -> Result<S::Ok, S::Error> {
    let mut t = s.serialize_tuple(2)?;
    t.serialize_element(&v.x)?;
    t.serialize_element(&v.y)?;
    t.end()
}

pub(crate) fn ser_vectors3<S: Serializer>(v: &[Vector2<f64>; 3], s: S) -> Result<S::Ok, S::Error> {
    let mut t = s.serialize_tuple(3)?;
    for x in v {
        t.serialize_element(&[x.x, x.y])?;
    }
    t.end()
}
