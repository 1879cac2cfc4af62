//! Model names and GUIDs / instantiation tokens, derived from the variable tables so a
//! modelDescription.xml of an older interface is refused at instantiation.

use super::variables::{CONTROLLER, ROBOT, Var};
use crate::nets::{FNV_OFFSET, fnv1a_from};

/// Which of the two models an instance is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// `WmrController`: the laws.
    Controller = 1,
    /// `WmrRobot`: the plant with slip.
    Robot = 2,
}

impl ModelKind {
    /// Both models.
    pub const ALL: [ModelKind; 2] = [ModelKind::Controller, ModelKind::Robot];

    /// The model's name and identifier.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Controller => "WmrController",
            ModelKind::Robot => "WmrRobot",
        }
    }
}

/// The FMI version a description or an instantiation is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

impl FmiVersion {
    /// The version as the XML writes it (`2.0`).
    pub fn name(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }
}

/// What an instance was instantiated for: both interfaces of `WmrRobot` live in one FMU
/// (one model identifier, one binary, one token), the controller is co-simulation only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Co-simulation: the FMU steps itself.
    CoSimulation,
    /// Model exchange: the importer integrates the states.
    ModelExchange,
}

impl Interface {
    /// The interface's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "co-simulation",
            Interface::ModelExchange => "model exchange",
        }
    }
}

fn table_text<C>(table: &[Var<C>]) -> String {
    table
        .iter()
        .map(|v| {
            format!(
                "{}:{}:{}:{}:{:?};",
                v.name,
                v.vr,
                v.causality.name(),
                v.variability.name(),
                v.ty()
            )
        })
        .collect()
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`, a function of the crate version, the FMI version,
/// the model and its variable table.
pub fn token(kind: ModelKind, version: FmiVersion) -> String {
    let table = match kind {
        ModelKind::Controller => table_text(CONTROLLER),
        ModelKind::Robot => table_text(ROBOT),
    };
    let text = format!(
        "wmr {} FMI {} {} {table}",
        env!("CARGO_PKG_VERSION"),
        version.name(),
        kind.name()
    );
    let a = fnv1a_from(FNV_OFFSET, text.as_bytes());
    let b = fnv1a_from(a ^ 0x9e37_79b9_7f4a_7c15, text.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The model a GUID / instantiation token names, if any.
pub fn model_of(token_str: &str, version: FmiVersion) -> Option<ModelKind> {
    ModelKind::ALL
        .into_iter()
        .find(|k| token(*k, version) == token_str)
}
