//! A scenario's target against its wheels' declared limits (`[wheel_limits]`): a file target
//! (a planner's path, whose timing is ours to adapt) asking more than the wheels give is slowed
//! just enough, its path kept; an analytic target (the user's exact declaration) is refused
//! with the factor that would fit. The demand is that of exact tracking on the nominal robot
//! ([`crate::model::wheel_demand`]), sampled every control period over the run.

use std::path::Path;

use super::scenario::{Retiming, Scenario, ScenarioError};
use crate::model::{TrackingGeometry, Trajectory, WheelDemand, wheel_demand};

/// A file's timing is stretched only when its demand exceeds a limit by more than this
/// fraction: a scenario written back with its stretched timing (an FMU state) loads unchanged.
const RETIME_TOLERANCE: f64 = 1e-9;

impl Scenario {
    /// The geometry the wheel demand is computed on: the nominal robot, D at C ahead of M.
    pub fn tracking_geometry(&self) -> TrackingGeometry {
        let nominal = self.nominal_robot();
        TrackingGeometry {
            wheel_radius_m: nominal.wheel_radius_m,
            half_track_m: nominal.half_track_m,
            distance_m: self.laws.common.desired_distance_m,
        }
    }

    /// The largest wheel speed and acceleration the target asks for over the run.
    pub fn wheel_demand(&self) -> WheelDemand {
        wheel_demand(
            &self.target,
            &self.tracking_geometry(),
            self.duration_s,
            self.control_period_s,
        )
    }

    /// The scenario with its target within `wheel_limits` (unchanged without them).
    pub(super) fn fit_target_to_wheels(mut self, path: &Path) -> Result<Scenario, ScenarioError> {
        let Some(limits) = self.wheel_limits else {
            return Ok(self);
        };
        let demand = self.wheel_demand();
        let factor = demand.time_factor(&limits);
        if factor <= 1.0 + RETIME_TOLERANCE {
            return Ok(self);
        }
        let file = match &self.target {
            Trajectory::File(file) => file,
            analytic => {
                let shape = analytic.shape();
                return Err(ScenarioError::Invalid {
                    path: path.to_path_buf(),
                    field: "wheel_limits",
                    reason: format!(
                        "are exceeded by the {shape} target: it asks {:.4} rad/s (t = {:.3} s) \
                         and {:.4} rad/s² (t = {:.3} s) of a wheel, against {} and {}; only a \
                         file target is re-timed: slow this one by ×{factor:.4} (divide its \
                         rates by that) or raise the limits",
                        demand.max_speed_rad_s,
                        demand.speed_at_s,
                        demand.max_accel_rad_s2,
                        demand.accel_at_s,
                        limits.max_speed_rad_s,
                        limits.max_accel_rad_s2,
                    ),
                });
            }
        };
        let declared_scale = file.time_scale();
        let scale = declared_scale * factor;
        self.target = Trajectory::File(file.retimed(scale));
        self.retimed = Some(Retiming {
            declared_scale,
            scale,
            declared_demand: demand,
        });
        Ok(self)
    }
}
