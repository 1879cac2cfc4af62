//! The protocol, defined once in `can-dbc/wmr.dbc`: parsed at start by can-dbc into a
//! precompiled [`Plan`] (no bit position is written by hand anywhere in Rust), its codec, the
//! E2E protection, the bus load the DBC implies and single-turn angles.

mod angle;
mod busload;
mod codec;
mod e2e;
mod plan;

pub use angle::{AngleUnwrap, single_turn, wrap_two_pi};
pub use busload::{BusLoad, BusLoadRow, frame_bits_nominal, frame_bits_worst};
pub use codec::{CodecError, Values};
pub use e2e::{CounterCheck, CounterState, crc8_h2f, e2e_crc};
pub(crate) use plan::lookup;
pub use plan::{E2e, MAX_SIGNALS, MessagePlan, Plan, PlanError, RawKind, SignalPlan};

/// The project's DBC, built in (a config file may name another one).
pub const WMR_DBC: &str = include_str!("../../../can-dbc/wmr.dbc");
