//! Why a scenario's sensor models cannot run on the bus: the DBC's plan, or the field at fault.
//! Apart from the checks.

use crate::can::protocol::PlanError;

/// A sensor model the bus cannot carry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensingError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("`{field}` {reason}")]
    Invalid { field: &'static str, reason: String },
}
