//! The back gauge's controller: its X and R axes move to each bend's targets at their speed,
//! slowing to the slow speed over the slow-down zone before the target (DGUV Information
//! 209-008: back gauges slow down clearly 50 mm before their target position).

use crate::axis::{step_toward, AxisState, SpeedZone};
use crate::machine::{BackGauge, GaugeAxis};

/// The gauge axes' states and targets (X: depth behind the die axis, R: height above the die's
/// shoulders; m).
#[derive(Clone, Debug, PartialEq)]
pub struct GaugeController {
    pub x: AxisState,
    pub r: AxisState,
    pub target: (f64, f64),
}

/// A target outside an axis's travel.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("back gauge {axis} target {target_mm} mm outside its travel [{min_mm}, {max_mm}] mm")]
pub struct GaugeRangeError {
    pub axis: &'static str,
    pub target_mm: f64,
    pub min_mm: f64,
    pub max_mm: f64,
}

fn step_axis(state: AxisState, target: f64, axis: &GaugeAxis, h: f64) -> (AxisState, bool) {
    let zone = [SpeedZone { remaining: axis.slow_down_zone, speed: axis.slow_speed }];
    step_toward(state, target, axis.motion.speed, axis.motion.acceleration, &zone, h)
}

impl GaugeController {
    /// Both axes at rest at `(x, r)`.
    pub fn at(x: f64, r: f64) -> Self {
        Self { x: AxisState { position: x, velocity: 0.0 }, r: AxisState { position: r, velocity: 0.0 }, target: (x, r) }
    }

    /// Sets the next targets, checked against the travel.
    pub fn set_target(&mut self, gauge: &BackGauge, x: f64, r: f64) -> Result<(), GaugeRangeError> {
        for (axis, target, limits) in [("X", x, gauge.x.range), ("R", r, gauge.r.range)] {
            if !(target >= limits.0 && target <= limits.1) {
                return Err(GaugeRangeError { axis, target_mm: target * 1e3, min_mm: limits.0 * 1e3, max_mm: limits.1 * 1e3 });
            }
        }
        self.target = (x, r);
        Ok(())
    }

    /// One step; true when both axes are at their targets.
    pub fn step(&mut self, gauge: &BackGauge, h: f64) -> bool {
        let (x, x_done) = step_axis(self.x, self.target.0, &gauge.x, h);
        let (r, r_done) = step_axis(self.r, self.target.1, &gauge.r, h);
        self.x = x;
        self.r = r;
        x_done && r_done
    }

    /// Whether both axes stand at their targets.
    pub fn in_position(&self) -> bool {
        self.x.position == self.target.0 && self.r.position == self.target.1 && self.x.velocity == 0.0 && self.r.velocity == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine_file::default_machine;

    #[test]
    fn gauges_reach_their_targets_slowing_in_the_zone() {
        let m = default_machine();
        let g = &m.back_gauge;
        let mut gauge = GaugeController::at(0.5, 0.0);
        gauge.set_target(g, 0.12, 0.03).unwrap();
        let h = 1e-3;
        let mut fastest_in_zone: f64 = 0.0;
        let mut fastest: f64 = 0.0;
        let mut steps = 0;
        while !gauge.step(g, h) {
            steps += 1;
            assert!(steps < 10_000);
            fastest = fastest.max(gauge.x.velocity.abs());
            if (gauge.x.position - 0.12).abs() < g.x.slow_down_zone - 1e-12 {
                fastest_in_zone = fastest_in_zone.max(gauge.x.velocity.abs());
            }
        }
        assert!(gauge.in_position());
        assert!((fastest - g.x.motion.speed).abs() < 1e-12, "cruises at its speed: {fastest}");
        assert!(fastest_in_zone <= g.x.slow_speed + 1e-12 && fastest_in_zone > 0.5 * g.x.slow_speed, "{fastest_in_zone}");
        // The travel time: 0.38 m, of which 50 mm at 50 mm/s (≥ 1 s of it in the zone).
        assert!(steps as f64 * h > 1.0);
        assert!(gauge.set_target(g, 0.9, 0.0).is_err());
    }
}
