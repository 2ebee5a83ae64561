//! The TOML shapes of problem files, with spans (deserialized by serde, checked later).

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

pub(crate) use super::solver::RawSolver;

/// A value that is a number or a formula string.
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    Number(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for Formula {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Formula;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a formula string")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Formula, E> {
                Ok(Formula::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Formula, E> {
                Ok(Formula::Number(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Formula, E> {
                Ok(Formula::Number(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Formula, E> {
                Ok(Formula::Text(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<Formula, E> {
                Ok(Formula::Text(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A TOML table read in file order, with spanned keys.
#[derive(Debug, Clone)]
pub struct OrderedMap<V>(pub Vec<(Spanned<String>, V)>);

impl<V> Default for OrderedMap<V> {
    fn default() -> Self {
        OrderedMap(Vec::new())
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for OrderedMap<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Vis<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Vis<V> {
            type Value = OrderedMap<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = map.next_key::<Spanned<String>>()? {
                    let v = map.next_value::<V>()?;
                    out.push((k, v));
                }
                Ok(OrderedMap(out))
            }
        }
        d.deserialize_map(Vis(PhantomData))
    }
}

/// `tf = 2.0` (fixed) or `tf = { guess = 1.0, lower = 0.1, upper = 5.0 }` (free).
#[derive(Debug, Clone)]
pub enum RawFinalTime {
    Fixed(Formula),
    Free(RawFreeTime),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFreeTime {
    pub guess: Spanned<Formula>,
    pub lower: Option<Spanned<Formula>>,
    pub upper: Option<Spanned<Formula>>,
}

impl<'de> Deserialize<'de> for RawFinalTime {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawFinalTime;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (fixed final time) or a table { guess = ..., lower = ..., upper = ... } (free final time)")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawFinalTime, E> {
                Ok(RawFinalTime::Fixed(Formula::Number(v as f64)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawFinalTime, E> {
                Ok(RawFinalTime::Fixed(Formula::Number(v as f64)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawFinalTime, E> {
                Ok(RawFinalTime::Fixed(Formula::Number(v)))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawFinalTime, E> {
                Ok(RawFinalTime::Fixed(Formula::Text(v.to_string())))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawFinalTime, A::Error> {
                RawFreeTime::deserialize(de::value::MapAccessDeserializer::new(map)).map(RawFinalTime::Free)
            }
        }
        d.deserialize_any(V)
    }
}

/// The `[ocp]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOcpHeader {
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    pub t0: Option<Spanned<Formula>>,
    pub tf: Spanned<RawFinalTime>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawState {
    pub initial: Option<Spanned<Formula>>,
    #[serde(rename = "final")]
    pub terminal: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBounded {
    pub lower: Option<Spanned<Formula>>,
    pub upper: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawParameter {
    pub guess: Option<Spanned<Formula>>,
    pub lower: Option<Spanned<Formula>>,
    pub upper: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCost {
    pub running: Option<Spanned<Formula>>,
    pub terminal: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMixed {
    pub name: Option<Spanned<String>>,
    pub constraint: Spanned<Formula>,
    pub softness: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStateConstraint {
    pub name: Option<Spanned<String>>,
    pub constraint: Spanned<Formula>,
    pub method: Option<Spanned<String>>,
    pub dt: Option<Spanned<Formula>>,
    pub order: Option<Spanned<i64>>,
    pub kappa: Option<Spanned<Formula>>,
    pub softness: Option<Spanned<Formula>>,
    pub eps: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawIntegral {
    pub name: Option<Spanned<String>>,
    pub integrand: Spanned<Formula>,
    /// `int k dt = value`.
    pub value: Option<Spanned<Formula>>,
    /// `int k dt >= lower`.
    pub lower: Option<Spanned<Formula>>,
    /// `int k dt <= upper`.
    pub upper: Option<Spanned<Formula>>,
}

/// `[tables]` entry: `x`, `y` (1-D: `y(x)`), and `z` for a 2-D table `z(x, y)` (rows per `x`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTable {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBoundary {
    pub name: Option<Spanned<String>>,
    /// `lhs = rhs`, `lhs <= rhs`, `lhs >= rhs` or two-sided `lo <= e <= hi`.
    pub equation: Option<Spanned<Formula>>,
    /// The same as `equation` (the key reads better for an inequality).
    pub constraint: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPowers {
    pub system: Option<Spanned<f64>>,
    pub cost: Option<Spanned<f64>>,
    pub boundary: Option<Spanned<f64>>,
    pub parameters: Option<Spanned<f64>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAux {
    #[serde(default)]
    pub dynamics: OrderedMap<Spanned<Formula>>,
    pub running_cost: Option<Spanned<Formula>>,
    pub terminal_cost: Option<Spanned<Formula>>,
    #[serde(default)]
    pub initial: OrderedMap<Spanned<Formula>>,
    #[serde(default, rename = "final")]
    pub terminal: OrderedMap<Spanned<Formula>>,
    #[serde(default)]
    pub boundary_condition: OrderedMap<Spanned<Formula>>,
    #[serde(default)]
    pub parameters: OrderedMap<Spanned<f64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStage {
    pub parameter: Spanned<String>,
    pub from: Option<Spanned<f64>>,
    pub to: Option<Spanned<f64>>,
    pub scale: Option<Spanned<String>>,
    pub values: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHomotopy {
    pub multiplier_scale: Option<Spanned<Formula>>,
    pub powers: Option<Spanned<RawPowers>>,
    #[serde(default)]
    pub aux: RawAux,
    #[serde(default)]
    pub schedules: OrderedMap<Spanned<Vec<Spanned<RawStage>>>>,
}

/// A whole OCP file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOcpFile {
    pub ocp: Spanned<RawOcpHeader>,
    #[serde(default)]
    pub constants: OrderedMap<Spanned<Formula>>,
    /// Named subexpressions, in order.
    #[serde(default)]
    pub definitions: OrderedMap<Spanned<Formula>>,
    pub states: Spanned<OrderedMap<Spanned<RawState>>>,
    #[serde(default)]
    pub controls: OrderedMap<Spanned<RawBounded>>,
    #[serde(default)]
    pub parameters: OrderedMap<Spanned<RawParameter>>,
    pub dynamics: Spanned<OrderedMap<Spanned<Formula>>>,
    #[serde(default)]
    pub cost: RawCost,
    #[serde(default)]
    pub mixed_constraint: Vec<Spanned<RawMixed>>,
    #[serde(default)]
    pub state_constraint: Vec<Spanned<RawStateConstraint>>,
    #[serde(default)]
    pub integral_constraint: Vec<Spanned<RawIntegral>>,
    #[serde(default)]
    pub boundary_condition: Vec<Spanned<RawBoundary>>,
    pub homotopy: Option<RawHomotopy>,
    /// Per-problem solver settings (`solver::SettingsOverlay`).
    pub solver: Option<Spanned<RawSolver>>,
    /// Tabulated functions by name: `{ x = [...], y = [...] }` (1-D) or with `z` (2-D).
    pub tables: Option<OrderedMap<Spanned<RawTable>>>,
    /// An initial guess: `file = "guess.csv"`, or formulas of `t` per state / costate.
    pub guess: Option<Spanned<OrderedMap<Spanned<Formula>>>>,
}

