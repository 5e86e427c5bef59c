//! Decoding postcard bytes with a postcard-schema schema, without the Rust type.
//!
//! [`decode_dynamic`] walks an [`OwnedNamedType`] (the schema embedded in every recorded
//! channel) over the postcard bytes of a message and builds the [`serde_json::Value`] that
//! `serde_json::to_value` gives for the original value: structs become objects, arrays and
//! tuples arrays, enums the externally tagged form (`"Unit"`, `{"Newtype": v}`), `Option::None`
//! and units `null`, non-finite floats `null` (as serde_json writes them).
//!
//! It follows `postcard-dyn` 0.2 (`from_slice_dyn`, used as the test oracle) but never panics
//! on input: `char` is supported, a nested `Schema` type is an error instead of a `todo!()`,
//! NaN and ±∞ decode to `null` instead of failing the whole message, one-element tuples stay
//! arrays (as in serde_json), nesting is bounded by [`MAX_DEPTH`], and bytes left over after
//! the schema are reported ([`DecodeError::TrailingBytes`]): schema and message disagree.
//!
//! # Example
//! ```
//! use postcard_schema::{Schema, schema::owned::OwnedNamedType};
//! use serde::Serialize;
//!
//! #[derive(Serialize, Schema)]
//! struct Sample { cycle: u64, position_m: [f64; 3], valid: bool }
//!
//! let sample = Sample { cycle: 7, position_m: [1.0, -2.0, 0.5], valid: true };
//! let bytes = postcard::to_allocvec(&sample).unwrap();
//! let schema = OwnedNamedType::from(Sample::SCHEMA);
//! let value = brswarm_record::decode_dynamic(&schema, &bytes).unwrap();
//! assert_eq!(value, serde_json::to_value(&sample).unwrap());
//! assert_eq!(value["position_m"][1], -2.0);
//! ```

use postcard_schema::schema::owned::{OwnedDataModelType, OwnedDataModelVariant, OwnedNamedType, OwnedNamedValue};
use serde_json::{Map, Number, Value};

use crate::DecodeError;

/// Deepest schema nesting [`decode_dynamic`] follows (our payloads nest about 5 levels).
pub const MAX_DEPTH: usize = 128;

/// Decodes one postcard message with its schema into the JSON value `serde_json::to_value`
/// gives for the original Rust value. The whole message must be consumed.
pub fn decode_dynamic(schema: &OwnedNamedType, data: &[u8]) -> Result<Value, DecodeError> {
    let mut cursor = Cursor { data, pos: 0 };
    let value = cursor.value(schema, 0)?;
    if cursor.pos != data.len() {
        return Err(DecodeError::TrailingBytes { offset: cursor.pos, remaining: data.len() - cursor.pos });
    }
    Ok(value)
}

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn take(&mut self, n: usize, ty: &OwnedNamedType) -> Result<&'a [u8], DecodeError> {
        if self.remaining() < n {
            return Err(DecodeError::UnexpectedEnd {
                offset: self.data.len(),
                needed: n - self.remaining(),
                type_name: ty.name.clone(),
            });
        }
        let bytes = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(bytes)
    }

    fn byte(&mut self, ty: &OwnedNamedType) -> Result<u8, DecodeError> {
        Ok(self.take(1, ty)?[0])
    }

    /// An unsigned LEB128 varint of at most `bits` bits (postcard's integer encoding).
    fn varint(&mut self, bits: u32, ty: &OwnedNamedType) -> Result<u128, DecodeError> {
        let start = self.pos;
        let max_bytes = bits.div_ceil(7);
        let mut value: u128 = 0;
        for i in 0..max_bytes {
            let b = self.byte(ty)?;
            let shift = 7 * i;
            let chunk = u128::from(b & 0x7f);
            // The last byte may only carry the bits the type has left.
            if i == max_bytes - 1 && bits - shift < 7 && chunk >> (bits - shift) != 0 {
                return Err(DecodeError::VarintOverflow { offset: start, type_name: ty.name.clone() });
            }
            value |= chunk << shift;
            if b & 0x80 == 0 {
                return Ok(value);
            }
        }
        Err(DecodeError::VarintOverflow { offset: start, type_name: ty.name.clone() })
    }

    fn length(&mut self, ty: &OwnedNamedType) -> Result<usize, DecodeError> {
        let start = self.pos;
        let len = self.varint(usize::BITS, ty)?;
        usize::try_from(len).map_err(|_| DecodeError::VarintOverflow { offset: start, type_name: ty.name.clone() })
    }

    fn str(&mut self, ty: &OwnedNamedType) -> Result<&'a str, DecodeError> {
        let len = self.length(ty)?;
        let start = self.pos;
        let bytes = self.take(len, ty)?;
        core::str::from_utf8(bytes).map_err(|_| DecodeError::InvalidUtf8 { offset: start, type_name: ty.name.clone() })
    }

    /// The elements of a tuple (or tuple struct, tuple variant) at `depth`, as an array.
    fn elements(&mut self, elements: &[OwnedNamedType], depth: usize) -> Result<Value, DecodeError> {
        let mut items = Vec::with_capacity(elements.len());
        for element in elements {
            items.push(self.value(element, depth + 1)?);
        }
        Ok(Value::Array(items))
    }

    /// The named fields of a struct (or struct variant) at `depth`, as an object in
    /// field order.
    fn fields(&mut self, fields: &[OwnedNamedValue], depth: usize) -> Result<Value, DecodeError> {
        let mut map = Map::new();
        for field in fields {
            let v = self.value(&field.ty, depth + 1)?;
            map.insert(field.name.clone(), v);
        }
        Ok(Value::Object(map))
    }

    fn value(&mut self, ty: &OwnedNamedType, depth: usize) -> Result<Value, DecodeError> {
        if depth > MAX_DEPTH {
            return Err(DecodeError::TooDeep { offset: self.pos, max_depth: MAX_DEPTH });
        }
        let start = self.pos;
        let out_of_range = || DecodeError::NumberOutOfRange { offset: start };
        Ok(match &ty.ty {
            OwnedDataModelType::Bool => match self.byte(ty)? {
                0 => Value::Bool(false),
                1 => Value::Bool(true),
                byte => return Err(DecodeError::InvalidBool { offset: start, byte }),
            },
            OwnedDataModelType::U8 => Value::from(self.byte(ty)?),
            OwnedDataModelType::I8 => Value::from(self.byte(ty)? as i8),
            OwnedDataModelType::U16 => Value::from(self.varint(16, ty)? as u64),
            OwnedDataModelType::U32 => Value::from(self.varint(32, ty)? as u64),
            OwnedDataModelType::U64 => Value::from(self.varint(64, ty)? as u64),
            OwnedDataModelType::Usize => Value::from(self.varint(usize::BITS, ty)? as u64),
            OwnedDataModelType::U128 => Value::from(u64::try_from(self.varint(128, ty)?).map_err(|_| out_of_range())?),
            OwnedDataModelType::I16 => Value::from(zigzag(self.varint(16, ty)?) as i64),
            OwnedDataModelType::I32 => Value::from(zigzag(self.varint(32, ty)?) as i64),
            OwnedDataModelType::I64 => Value::from(zigzag(self.varint(64, ty)?) as i64),
            OwnedDataModelType::Isize => Value::from(zigzag(self.varint(usize::BITS, ty)?) as i64),
            OwnedDataModelType::I128 => {
                Value::from(i64::try_from(zigzag(self.varint(128, ty)?)).map_err(|_| out_of_range())?)
            }
            OwnedDataModelType::F32 => {
                let b = self.take(4, ty)?;
                let f = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                Number::from_f64(f64::from(f)).map_or(Value::Null, Value::Number)
            }
            OwnedDataModelType::F64 => {
                let b = self.take(8, ty)?;
                let f = f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]);
                Number::from_f64(f).map_or(Value::Null, Value::Number)
            }
            OwnedDataModelType::Char => {
                let s = self.str(ty)?;
                let mut chars = s.chars();
                match (chars.next(), chars.next()) {
                    (Some(c), None) => Value::String(c.to_string()),
                    _ => return Err(DecodeError::InvalidUtf8 { offset: start, type_name: ty.name.clone() }),
                }
            }
            OwnedDataModelType::String => Value::String(self.str(ty)?.to_owned()),
            OwnedDataModelType::ByteArray => {
                let len = self.length(ty)?;
                Value::Array(self.take(len, ty)?.iter().map(|b| Value::from(*b)).collect())
            }
            OwnedDataModelType::Option(inner) => match self.byte(ty)? {
                0 => Value::Null,
                1 => self.value(inner, depth + 1)?,
                byte => return Err(DecodeError::InvalidOptionTag { offset: start, byte }),
            },
            OwnedDataModelType::Unit | OwnedDataModelType::UnitStruct => Value::Null,
            OwnedDataModelType::NewtypeStruct(inner) => self.value(inner, depth + 1)?,
            OwnedDataModelType::Seq(element) => {
                let len = self.length(ty)?;
                self.check_count(len, ty)?;
                let mut items = Vec::with_capacity(len.min(self.remaining()));
                for _ in 0..len {
                    items.push(self.value(element, depth + 1)?);
                }
                Value::Array(items)
            }
            OwnedDataModelType::Tuple(elements) | OwnedDataModelType::TupleStruct(elements) => {
                self.elements(elements, depth)?
            }
            OwnedDataModelType::Map { key, val } => {
                let len = self.length(ty)?;
                self.check_count(len, ty)?;
                let mut map = Map::new();
                for _ in 0..len {
                    let k = match self.value(key, depth + 1)? {
                        Value::String(s) => s,
                        Value::Number(n) => n.to_string(),
                        Value::Bool(b) => b.to_string(),
                        _ => {
                            return Err(DecodeError::UnsupportedMapKey {
                                type_name: ty.name.clone(),
                                key_type: key.name.clone(),
                            });
                        }
                    };
                    let v = self.value(val, depth + 1)?;
                    map.insert(k, v);
                }
                Value::Object(map)
            }
            OwnedDataModelType::Struct(fields) => self.fields(fields, depth)?,
            OwnedDataModelType::Enum(variants) => {
                let index_at = self.pos;
                let index = self.varint(32, ty)? as usize;
                let Some(variant) = variants.get(index) else {
                    return Err(DecodeError::UnknownVariant {
                        offset: index_at,
                        index,
                        variants: variants.len(),
                        type_name: ty.name.clone(),
                    });
                };
                let inner = match &variant.ty {
                    OwnedDataModelVariant::UnitVariant => return Ok(Value::String(variant.name.clone())),
                    OwnedDataModelVariant::NewtypeVariant(inner) => self.value(inner, depth + 1)?,
                    OwnedDataModelVariant::TupleVariant(elements) => self.elements(elements, depth)?,
                    OwnedDataModelVariant::StructVariant(fields) => self.fields(fields, depth)?,
                };
                let mut map = Map::new();
                map.insert(variant.name.clone(), inner);
                Value::Object(map)
            }
            OwnedDataModelType::Schema => return Err(DecodeError::UnsupportedType { type_name: ty.name.clone() }),
        })
    }

    /// A sequence of `len` elements needs at least one byte per element except for elements
    /// that encode to nothing (units); refuse lengths no valid message could have, before
    /// looping (a corrupt length would otherwise allocate or spin for a long time).
    fn check_count(&self, len: usize, ty: &OwnedNamedType) -> Result<(), DecodeError> {
        const MAX_EMPTY_ELEMENTS: usize = 1 << 16;
        if len > self.remaining() && len > MAX_EMPTY_ELEMENTS {
            return Err(DecodeError::UnexpectedEnd {
                offset: self.data.len(),
                needed: len - self.remaining(),
                type_name: ty.name.clone(),
            });
        }
        Ok(())
    }
}

/// Postcard's zig-zag decoding of signed integers.
fn zigzag(n: u128) -> i128 {
    ((n >> 1) as i128) ^ -((n & 1) as i128)
}

#[cfg(test)]
mod tests;
