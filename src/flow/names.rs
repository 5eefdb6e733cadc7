//! The names of the flow enums, as the command line and Python take them: `FromStr`,
//! `Display` and a `NAMES` list for each, in one place.

use super::{Boundary, DegenerateMode, FlowKind, Weights};
use crate::error::{Error, Result};
use std::fmt;
use std::str::FromStr;

/// Match `s` against `names` (in the order of `values`), or an error naming the argument.
pub(crate) fn pick<T: Copy>(arg: &str, s: &str, names: &[&str], values: &[T]) -> Result<T> {
    match names.iter().position(|n| *n == s) {
        Some(i) => Ok(values[i]),
        None => Err(Error::arg(
            arg,
            format!("unknown value {s:?} (expected {})", names.join(", ")),
        )),
    }
}

/// `NAMES`, `name()`, `FromStr` and `Display` for a fieldless enum, from its variants with
/// their names.
macro_rules! named {
    ($t:ident, $arg:literal, $($v:ident => $n:literal),+) => {
        impl $t {
            #[doc = concat!("The names [`FromStr`](std::str::FromStr) takes: ", $("`", $n, "` "),+)]
            pub const NAMES: &'static [&'static str] = &[$($n),+];

            /// The name [`FromStr`](std::str::FromStr) takes.
            pub fn name(&self) -> &'static str {
                match self {
                    $($t::$v => $n),+
                }
            }
        }

        impl ::std::str::FromStr for $t {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> $crate::error::Result<Self> {
                $crate::flow::names::pick($arg, s, $t::NAMES, &[$($t::$v),+])
            }
        }

        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use named;

named!(Weights, "weights", Cotan => "cotan", Uniform => "uniform");
named!(Boundary, "boundary", Fixed => "fixed", Free => "free");
named!(DegenerateMode, "degenerate", Stop => "stop", Clamp => "clamp", Drop => "drop");

impl FlowKind {
    /// The names [`FromStr`] takes: `mcf`, `cmcf`, `laplacian` (implicit, cotan weights),
    /// `laplacian-explicit` (cotan), `taubin` (λ = 0.33, μ = −0.34, uniform weights).
    pub const NAMES: &'static [&'static str] =
        &["mcf", "cmcf", "laplacian", "laplacian-explicit", "taubin"];
}

/// A flow by name with its default parameters (see [`FlowKind::NAMES`]);
/// `laplacian-implicit` is taken too.
impl FromStr for FlowKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "mcf" => Ok(FlowKind::Mcf),
            "cmcf" => Ok(FlowKind::Cmcf),
            "laplacian" | "laplacian-implicit" => Ok(FlowKind::LaplacianImplicit(Weights::Cotan)),
            "laplacian-explicit" => Ok(FlowKind::LaplacianExplicit(Weights::Cotan)),
            "taubin" => Ok(FlowKind::Taubin {
                lambda: 0.33,
                mu: -0.34,
                weights: Weights::Uniform,
            }),
            _ => Err(Error::arg(
                "flow",
                format!(
                    "unknown flow {s:?} (expected {})",
                    FlowKind::NAMES.join(", ")
                ),
            )),
        }
    }
}

/// [`FlowKind::name`].
impl fmt::Display for FlowKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
