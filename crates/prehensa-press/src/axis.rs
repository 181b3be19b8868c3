//! One prescribed axis (the ram, a back-gauge axis): a step of motion towards a target under a
//! speed limit that may depend on the position, an acceleration bound, and an exact arrival.
//!
//! The speed allowed at each position is the smallest of the limit there and the speeds from
//! which every lower limit ahead can still be met braking at `acceleration` (`v² = v_ahead² +
//! 2·a·distance`, checked at the ends of each speed zone and at the target); the axis then
//! accelerates towards it by at most `a·h` per step. Positions integrate the trapezoid of the
//! step's two speeds, so the motion is exact for piecewise-constant acceleration, and the axis
//! lands on its target instead of oscillating around it.

/// Position and velocity along an axis (m, m/s; positive towards larger positions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisState {
    pub position: f64,
    pub velocity: f64,
}

/// A speed zone ahead of the axis: from `start` (distance to go, m) on, at most `speed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedZone {
    /// Remaining distance to the target at which the zone begins, m.
    pub remaining: f64,
    /// Speed limit inside the zone, m/s.
    pub speed: f64,
}

/// The speed allowed with `remaining` (m) to go, cruise `speed`, braking `acceleration` and
/// the zones closer to the target (each zone holds until the next one or the target).
pub fn allowed_speed(remaining: f64, speed: f64, acceleration: f64, zones: &[SpeedZone]) -> f64 {
    let mut allowed = speed.min((2.0 * acceleration * remaining.max(0.0)).sqrt());
    for z in zones {
        if remaining <= z.remaining {
            allowed = allowed.min(z.speed);
        } else {
            allowed = allowed.min((z.speed * z.speed + 2.0 * acceleration * (remaining - z.remaining)).sqrt());
        }
    }
    allowed
}

/// One step of `h` seconds towards `target`: returns the new state and whether it arrived.
pub fn step_toward(state: AxisState, target: f64, speed: f64, acceleration: f64, zones: &[SpeedZone], h: f64) -> (AxisState, bool) {
    let to_go = target - state.position;
    if to_go.abs() < 1e-12 && state.velocity.abs() < 1e-12 {
        return (AxisState { position: target, velocity: 0.0 }, true);
    }
    let direction = if to_go >= 0.0 { 1.0 } else { -1.0 };
    // Speed along the way to the target (a velocity the other way is braked first).
    let along = state.velocity * direction;
    // Within a step's travel of the target: land on it.
    if along >= 0.0 && to_go.abs() <= along.max(acceleration * h) * h {
        return (AxisState { position: target, velocity: 0.0 }, true);
    }
    // The limit where this step may end at the most (its largest travel ahead), so a zone or
    // the braking curve is met on entry rather than one step late.
    let ahead = to_go.abs() - (along.max(0.0) + acceleration * h) * h;
    let allowed = allowed_speed(ahead.max(0.0), speed, acceleration, zones);
    let next = if along < 0.0 { (along + acceleration * h).min(0.0) } else { allowed.min(along + acceleration * h) };
    let travelled = 0.5 * (along + next) * h;
    if travelled >= to_go.abs() {
        return (AxisState { position: target, velocity: 0.0 }, true);
    }
    (AxisState { position: state.position + direction * travelled, velocity: direction * next }, false)
}

/// One step of braking at `deceleration` to a standstill; returns the state and whether it
/// has stopped.
pub fn step_brake(state: AxisState, deceleration: f64, h: f64) -> (AxisState, bool) {
    let v = state.velocity;
    let dv = deceleration * h;
    if v.abs() <= dv {
        // Stops within the step: travel the rest of the braking distance.
        let t = v.abs() / deceleration;
        return (AxisState { position: state.position + 0.5 * v * t, velocity: 0.0 }, true);
    }
    let next = v - v.signum() * dv;
    (AxisState { position: state.position + 0.5 * (v + next) * h, velocity: next }, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_arrives_exactly_in_the_analytic_time() {
        // 0.3 m at 0.5 m/s, 3 m/s²: accelerate 1/6 s over 1/24 m each way, cruise 0.21667 m.
        let (h, mut s, mut k) = (1e-3, AxisState::default(), 0);
        loop {
            let (next, arrived) = step_toward(s, 0.3, 0.5, 3.0, &[], h);
            // The speed limit holds; the acceleration bound too, but for braking onto the
            // discretised curve (within 2 a·h) and the landing step.
            assert!(next.velocity <= 0.5 + 1e-12);
            assert!(arrived || (next.velocity - s.velocity).abs() <= 2.0 * 3.0 * h + 1e-12, "{s:?} → {next:?}");
            s = next;
            k += 1;
            if arrived {
                break;
            }
        }
        let analytic = 2.0 / 6.0 + (0.3 - 2.0 / 24.0) / 0.5;
        assert_eq!(s.position, 0.3);
        // Braking one step early (the look-ahead) costs a few steps over the whole move.
        assert!((k as f64 * h - analytic).abs() <= 4.0 * h, "{} vs {analytic}", k as f64 * h);
    }

    #[test]
    fn slow_zone_is_respected_and_target_reached() {
        let zone = [SpeedZone { remaining: 0.05, speed: 0.05 }];
        let (h, mut s) = (1e-3, AxisState { position: 0.4, velocity: 0.0 });
        for _ in 0..100_000 {
            let (next, arrived) = step_toward(s, 0.1, 0.5, 3.0, &zone, h);
            if (next.position - 0.1).abs() < 0.05 - 1e-12 {
                assert!(next.velocity.abs() <= 0.05 + 1e-12, "{next:?}");
            }
            s = next;
            if arrived {
                break;
            }
        }
        assert_eq!(s, AxisState { position: 0.1, velocity: 0.0 });
    }

    #[test]
    fn braking_distance_is_v2_over_2a() {
        let (mut s, h) = (AxisState { position: 0.0, velocity: 0.2 }, 1e-3);
        loop {
            let (next, stopped) = step_brake(s, 3.0, h);
            s = next;
            if stopped {
                break;
            }
        }
        assert!((s.position - 0.04 / 6.0).abs() < 1e-12, "{}", s.position);
    }
}
