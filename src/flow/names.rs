//! The names of the flow enums, as the command line and Python take them: `FromStr`,
//! `Display` and a `NAMES` list for each, in one place.

use super::{Boundary, DegenerateMode, FlowKind, Weights};
use crate::error::{Error, Result};
use std::fmt;
use std::str::FromStr;

/// Match `s` against `names` (in the order of `values`), or an error naming the argument.
fn pick<T: Copy>(arg: &str, s: &str, names: &[&str], values: &[T]) -> Result<T> {
    match names.iter().position(|n| *n == s) {
        Some(i) => Ok(values[i]),
        None => Err(Error::arg(
            arg,
            format!("unknown value {s:?} (expected {})", names.join(", ")),
        )),
    }
}

impl Weights {
    /// `cotan`, `uniform`.
    pub const NAMES: &'static [&'static str] = &["cotan", "uniform"];

    /// The name [`FromStr`] takes.
    pub fn name(&self) -> &'static str {
        match self {
            Weights::Cotan => "cotan",
            Weights::Uniform => "uniform",
        }
    }
}

impl FromStr for Weights {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        pick(
            "weights",
            s,
            Weights::NAMES,
            &[Weights::Cotan, Weights::Uniform],
        )
    }
}

impl fmt::Display for Weights {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Boundary {
    /// `fixed`, `free`.
    pub const NAMES: &'static [&'static str] = &["fixed", "free"];

    /// The name [`FromStr`] takes.
    pub fn name(&self) -> &'static str {
        match self {
            Boundary::Fixed => "fixed",
            Boundary::Free => "free",
        }
    }
}

impl FromStr for Boundary {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        pick(
            "boundary",
            s,
            Boundary::NAMES,
            &[Boundary::Fixed, Boundary::Free],
        )
    }
}

impl fmt::Display for Boundary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl DegenerateMode {
    /// `stop`, `clamp`.
    pub const NAMES: &'static [&'static str] = &["stop", "clamp"];

    /// The name [`FromStr`] takes.
    pub fn name(&self) -> &'static str {
        match self {
            DegenerateMode::Stop => "stop",
            DegenerateMode::Clamp => "clamp",
        }
    }
}

impl FromStr for DegenerateMode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        pick(
            "degenerate",
            s,
            DegenerateMode::NAMES,
            &[DegenerateMode::Stop, DegenerateMode::Clamp],
        )
    }
}

impl fmt::Display for DegenerateMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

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
