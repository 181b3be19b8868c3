//! Safety checks after a step: non-finite or runaway values are detected, reported and rolled back.

use super::report::{Fallback, FallbackReason, StepReport};
use crate::world::{ArticulationState, Model, State};

/// Every articulation whose free motion failed, or whose new state fails a check, goes back to
/// its state before the step, at rest, and is reported.
pub(crate) fn stage(model: &Model, state: &mut State, report: &mut StepReport) {
    for (i, art) in model.articulations.iter().enumerate() {
        let failure = state.work.failures[i].take().or_else(|| check(&state.articulations[i], model.options.max_speed));
        if let Some(reason) = failure {
            restore(&mut state.articulations[i], &state.last_good[i]);
            report.fallbacks.push(Fallback { articulation: art.name.clone(), reason });
        }
    }
}

/// A reason to reject the step, if any.
fn check(st: &ArticulationState, max_speed: f64) -> Option<FallbackReason> {
    if let Some(joint) = st.q.iter().position(|x| !x.is_finite()) {
        return Some(FallbackReason::NonFiniteJoint { joint });
    }
    if let Some(component) = st.v.iter().position(|x| !x.is_finite()) {
        return Some(FallbackReason::NonFiniteVelocity { component });
    }
    if !st.base_pose.to_matrix().iter().all(|x| x.is_finite()) {
        return Some(FallbackReason::NonFiniteRootPose);
    }
    if let Some((component, v)) = st.v.iter().enumerate().find(|(_, v)| v.abs() > max_speed) {
        return Some(FallbackReason::Runaway { component, speed: *v, limit: max_speed });
    }
    None
}

/// Rolls back to the last good state, at rest.
fn restore(st: &mut ArticulationState, last_good: &ArticulationState) {
    st.clone_from(last_good);
    st.v.fill(0.0);
}
