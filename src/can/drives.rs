//! Every drive profile, registered once: its name, the gateway's side ([`DriveProfile`],
//! `can::profile`) and the robot node's emulated drives ([`DriveEmulator`],
//! `can::robot::drives`). From the one list the macro makes [`ProfileKind`] (what a config
//! names), [`Drives`] (the gateway's drives of the configured kind) and [`EmulatedDrives`]
//! (the robot node's), each dispatching statically to its profile, without allocation.
//!
//! A fourth profile: its master in `can/profile/<name>/` (a [`DriveProfile`]), its emulated
//! drives in `can/robot/drives/<name>.rs` (a [`DriveEmulator`]), one line below.

use crate::can::profile::cia402::master::Cia402Drives;
use crate::can::profile::odrive::OdriveDrives;
use crate::can::profile::wmr::WmrDrives;
use crate::can::profile::{
    Command, DriveProfile, DriveRx, DriveSetup, DriveStatus, Health, PositionLsb, ProfileError,
    ProfileSetup, Wheel, WheelState, Wheels,
};
use crate::can::protocol::{BusLoad, CodecError, Plan, PlanError};
use crate::can::robot::drives::cia402::Cia402Emulator;
use crate::can::robot::drives::odrive::OdriveEmulator;
use crate::can::robot::drives::wmr::WmrEmulator;
use crate::can::robot::drives::{
    Applied, CommandCounts, DriveEmulator, EmulatorSetup, FeedbackFaults,
};
use crate::can::supervision::RejectCounts;
use crate::can::{CanId, Frame, TxFrames};
use crate::model::Measurement;

macro_rules! register_profiles {
    ($($kind:ident = $name:literal: $master:ty, $emulator:ty;)+) => {
        /// Which drives the robot has.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
        pub enum ProfileKind {
            $(
                #[doc = concat!("`", $name, "`.")]
                #[serde(rename = $name)] $kind,
            )+
        }

        impl ProfileKind {
            /// Every profile, in registration order.
            pub const ALL: &[ProfileKind] = &[$(ProfileKind::$kind,)+];

            /// The profile's name, as a gateway config writes it.
            pub fn name(self) -> &'static str {
                match self {
                    $(ProfileKind::$kind => $name,)+
                }
            }

            /// The bus load with this profile's drives (see [`ProfileSetup::bus_load`]).
            pub fn bus_load(self, plan: &Plan, wheels: &Wheels) -> Result<BusLoad, ProfileError> {
                match self {
                    $(ProfileKind::$kind => <$master>::bus_load(plan, wheels),)+
                }
            }

            /// Each wheel's position resolution (see [`ProfileSetup::position_lsb`]).
            pub fn position_lsb(
                self,
                plan: &Plan,
                wheels: &Wheels,
            ) -> Result<[Option<PositionLsb>; 2], PlanError> {
                match self {
                    $(ProfileKind::$kind => <$master>::position_lsb(plan, wheels),)+
                }
            }
        }

        /// The gateway's side of the drives, of any registered profile.
        #[derive(Debug, Clone)]
        // One value per gateway, built once; boxing the larger variants would add a pointer
        // chase to every frame.
        #[allow(clippy::large_enum_variant)]
        pub enum Drives {
            $(
                #[doc = concat!("The `", $name, "` profile's.")]
                $kind($master),
            )+
        }

        impl Drives {
            /// The drives of `kind`, the wheels' configs validated first.
            pub fn new(kind: ProfileKind, setup: &DriveSetup<'_>) -> Result<Drives, ProfileError> {
                validate(setup.wheels)?;
                match kind {
                    $(ProfileKind::$kind => Ok(Drives::$kind(<$master>::build(setup)?)),)+
                }
            }

            /// Which profile they are.
            pub fn kind(&self) -> ProfileKind {
                match self {
                    $(Drives::$kind(_) => ProfileKind::$kind,)+
                }
            }
        }

        impl DriveProfile for Drives {
            fn name(&self) -> &'static str {
                self.kind().name()
            }

            fn rx_ids(&self, out: &mut Vec<CanId>) {
                match self {
                    $(Drives::$kind(d) => d.rx_ids(out),)+
                }
            }

            fn on_frame(
                &mut self,
                plan: &Plan,
                t_us: u64,
                f: &Frame,
                counts: &mut RejectCounts,
                out: &mut TxFrames,
            ) -> DriveRx {
                match self {
                    $(Drives::$kind(d) => d.on_frame(plan, t_us, f, counts, out),)+
                }
            }

            fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
                match self {
                    $(Drives::$kind(d) => d.on_tick(now_us, out),)+
                }
            }

            fn status(&self) -> [DriveStatus; 2] {
                match self {
                    $(Drives::$kind(d) => d.status(),)+
                }
            }

            fn health(&self, now_us: u64) -> Health {
                match self {
                    $(Drives::$kind(d) => d.health(now_us),)+
                }
            }

            fn take_cycle(&mut self) -> Option<u64> {
                match self {
                    $(Drives::$kind(d) => d.take_cycle(),)+
                }
            }

            fn wheels(&mut self) -> [WheelState; 2] {
                match self {
                    $(Drives::$kind(d) => d.wheels(),)+
                }
            }

            fn command(
                &mut self,
                plan: &Plan,
                cmd: Command,
                now_us: u64,
                out: &mut TxFrames,
            ) -> Result<(), CodecError> {
                match self {
                    $(Drives::$kind(d) => d.command(plan, cmd, now_us, out),)+
                }
            }

            fn run_torques(&self, plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
                match self {
                    $(Drives::$kind(d) => d.run_torques(plan, frames),)+
                }
            }

            fn problems(&self) -> Vec<String> {
                match self {
                    $(Drives::$kind(d) => d.problems(),)+
                }
            }

            fn resync(&mut self) {
                match self {
                    $(Drives::$kind(d) => d.resync(),)+
                }
            }
        }

        /// The robot node's emulated drives, of any registered profile.
        #[derive(Debug, Clone)]
        // One value per node, built once (as `Drives`).
        #[allow(clippy::large_enum_variant)]
        pub enum EmulatedDrives {
            $(
                #[doc = concat!("The `", $name, "` profile's.")]
                $kind($emulator),
            )+
        }

        impl EmulatedDrives {
            /// The emulated drives of `kind`.
            pub fn new(
                kind: ProfileKind,
                setup: &DriveSetup<'_>,
            ) -> Result<EmulatedDrives, ProfileError> {
                match kind {
                    $(ProfileKind::$kind => Ok(EmulatedDrives::$kind(<$emulator>::build(setup)?)),)+
                }
            }
        }

        impl DriveEmulator for EmulatedDrives {
            fn on_frame(&mut self, plan: &Plan, t_us: u64, f: &Frame, out: &mut TxFrames) {
                match self {
                    $(EmulatedDrives::$kind(d) => d.on_frame(plan, t_us, f, out),)+
                }
            }

            fn applied(&mut self, now_us: u64) -> Applied {
                match self {
                    $(EmulatedDrives::$kind(d) => d.applied(now_us),)+
                }
            }

            fn enabled(&self) -> bool {
                match self {
                    $(EmulatedDrives::$kind(d) => d.enabled(),)+
                }
            }

            fn answered(&self) -> bool {
                match self {
                    $(EmulatedDrives::$kind(d) => d.answered(),)+
                }
            }

            fn feedback(
                &mut self,
                plan: &Plan,
                m: &Measurement,
                faults: FeedbackFaults,
                out: &mut TxFrames,
            ) -> Result<(), CodecError> {
                match self {
                    $(EmulatedDrives::$kind(d) => d.feedback(plan, m, faults, out),)+
                }
            }

            fn drive_fault(&mut self, on: bool) {
                match self {
                    $(EmulatedDrives::$kind(d) => d.drive_fault(on),)+
                }
            }

            fn counts(&self) -> CommandCounts {
                match self {
                    $(EmulatedDrives::$kind(d) => d.counts(),)+
                }
            }

            fn paced(&self) -> bool {
                match self {
                    $(EmulatedDrives::$kind(d) => d.paced(),)+
                }
            }

            fn is_feedback(&self, f: &Frame) -> bool {
                match self {
                    $(EmulatedDrives::$kind(d) => d.is_feedback(f),)+
                }
            }
        }
    };
}

register_profiles! {
    Wmr = "wmr": WmrDrives, WmrEmulator;
    Odrive = "odrive": OdriveDrives, OdriveEmulator;
    Cia402 = "cia402": Cia402Drives, Cia402Emulator;
}

impl Default for ProfileKind {
    /// The project's own protocol.
    fn default() -> ProfileKind {
        ProfileKind::Wmr
    }
}

/// A profile name that is not registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown profile `{0}` ({names})", names = known_names())]
pub struct UnknownProfile(pub String);

fn known_names() -> String {
    let names: Vec<&str> = ProfileKind::ALL.iter().map(|k| k.name()).collect();
    names.join(", ")
}

impl std::str::FromStr for ProfileKind {
    type Err = UnknownProfile;
    fn from_str(s: &str) -> Result<Self, UnknownProfile> {
        ProfileKind::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownProfile(s.to_string()))
    }
}

/// Each wheel's config, checked before any profile uses it.
fn validate(wheels: &Wheels) -> Result<(), ProfileError> {
    for w in Wheel::BOTH {
        wheels
            .get(w)
            .validate()
            .map_err(|(field, reason)| ProfileError::Wheel {
                wheel: w.name(),
                field,
                reason,
            })?;
    }
    Ok(())
}
