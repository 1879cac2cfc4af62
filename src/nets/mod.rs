//! Fixed-capacity neural approximators for the slip-compensating controller.
//!
//! * [`mlp::Mlp`]: three-layer sigmoid network, eqs (2.20)–(2.25).
//! * [`gwn::Gwn`]: Gaussian wavelet network, eqs (3.1)–(3.2).
//! * [`rbf::Rbf`]: Gaussian RBF network, eq (4.4).
//!
//! All storage is fixed-size arrays; the active sizes are chosen at
//! construction and checked against the caps. `forward` and `update` never
//! touch the heap. Usage per control step: call `forward(x)`, then
//! `update(err, dt_s)`; the update is one explicit Euler step of length
//! `dt_s` (seconds) using the activations cached by that `forward`.

mod gwn;
mod hash;
mod mlp;
mod rbf;
mod rng;

pub use gwn::{GWN_MAX_NODES, Gwn, GwnConfig};
pub use mlp::{MLP_MAX_HIDDEN, MLP_MAX_INPUTS, Mlp, MlpConfig};
pub use rbf::{RBF_MAX_NODES, Rbf, RbfConfig};
pub use rng::SplitMix64;

pub(crate) use hash::fnv1a;
#[cfg(feature = "fmi-models")]
pub(crate) use hash::{FNV_OFFSET, fnv1a_from};

use crate::rule::{BadValue, Rule};

/// Invalid network configuration; the error names the offending parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// A size is outside `min..=max` (e.g. zero hidden units, too many nodes); `value` is the
    /// size given, or the node count it implies (`usize::MAX` on overflow).
    #[error("`{field}` = {value} is outside {min}..={max}")]
    Size {
        /// The parameter's name.
        field: &'static str,
        /// The size given (or implied).
        value: usize,
        /// The least size allowed.
        min: usize,
        /// The largest size allowed.
        max: usize,
    },
    /// A real parameter is non-finite or outside its allowed range.
    #[error(transparent)]
    Value(#[from] BadValue),
    /// A real parameter breaks a bound that depends on other parameters.
    #[error("`{field}` = {value} is invalid: must be {requirement}")]
    Bound {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The bound it must keep, in words.
        requirement: &'static str,
    },
}

impl NetError {
    /// Name of the offending field.
    pub fn field(&self) -> &str {
        match self {
            NetError::Size { field, .. } | NetError::Bound { field, .. } => field,
            NetError::Value(bad) => &bad.field,
        }
    }
}

fn check_size(field: &'static str, value: usize, min: usize, max: usize) -> Result<(), NetError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(NetError::Size {
            field,
            value,
            min,
            max,
        })
    }
}

/// Validates the per-input half-ranges shared by the GWN and RBF grids.
fn check_spans(span: &[f64]) -> Result<(), NetError> {
    check_size("N (number of inputs)", span.len(), 1, usize::MAX)?;
    span.iter()
        .try_for_each(|&s| Ok(Rule::Positive.check("input_span", s)?))
}

/// Number of grid nodes `m^n`, checked against `max`. Errors name
/// `nodes_per_input` (m = 0 or m > max) or `nodes_per_input^N` (too many nodes).
fn grid_node_count(m: usize, n: usize, max: usize) -> Result<usize, NetError> {
    check_size("nodes_per_input", m, 1, max)?;
    let count = u32::try_from(n)
        .ok()
        .and_then(|n| m.checked_pow(n))
        .unwrap_or(usize::MAX);
    check_size("nodes_per_input^N", count, 1, max)?;
    Ok(count)
}

/// Coordinate `l` of `m` evenly spaced points spanning [−span, +span]
/// (end points included); a single point sits at 0.
fn grid_coord(l: usize, m: usize, span: f64) -> f64 {
    if m == 1 {
        0.0
    } else {
        -span + 2.0 * span * l as f64 / (m - 1) as f64
    }
}

/// Centre of grid node `j` (input 0 varies fastest).
fn grid_centre<const N: usize>(j: usize, m: usize, span: &[f64; N]) -> [f64; N] {
    let mut c = [0.0; N];
    let mut rest = j;
    for (ci, &si) in c.iter_mut().zip(span) {
        *ci = grid_coord(rest % m, m, si);
        rest /= m;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_layout() {
        assert_eq!(grid_coord(0, 1, 3.0), 0.0);
        assert_eq!(grid_coord(0, 3, 2.0), -2.0);
        assert_eq!(grid_coord(1, 3, 2.0), 0.0);
        assert_eq!(grid_coord(2, 3, 2.0), 2.0);
        // Node 5 of a 3×3 grid = (l0, l1) = (2, 1).
        assert_eq!(grid_centre(5, 3, &[1.0, 4.0]), [1.0, 0.0]);
    }

    #[test]
    fn node_count_overflow_is_an_error() {
        assert_eq!(grid_node_count(3, 4, 81), Ok(81));
        let e = grid_node_count(1 << 40, 4, 81).unwrap_err();
        assert_eq!(e.field(), "nodes_per_input");
        let e = grid_node_count(0, 4, 81).unwrap_err();
        assert_eq!(e.field(), "nodes_per_input");
        let e = grid_node_count(3, 4, 64).unwrap_err();
        assert_eq!(e.field(), "nodes_per_input^N");
        let e = grid_node_count(2, 1000, 81).unwrap_err();
        assert!(matches!(
            e,
            NetError::Size {
                value: usize::MAX,
                ..
            }
        ));
    }

    #[test]
    fn error_display_names_field() {
        let e = NetError::from(Rule::NonNegative.check("gain_w", -1.0).unwrap_err());
        assert!(e.to_string().contains("gain_w"));
        let e = check_size("hidden", 0, 1, 32).unwrap_err();
        assert_eq!(e.to_string(), "`hidden` = 0 is outside 1..=32");
        assert!(check_spans(&[1.0, f64::INFINITY]).is_err());
    }
}
