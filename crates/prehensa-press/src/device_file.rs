//! The `[[devices]]` tables of a scenario: each protective device read and checked against the
//! machine, every problem named with its field (format in docs/scenarios.md).

use prehensa_sim::config::Reader;
use toml::Table;

use nalgebra::Vector3;

use crate::devices::{default_beam_depth, Device, DeviceKind, DeviceState, GuardPosition, LaserAopd, LaserBeam, LightCurtain, TwoHandControl};
use crate::machine::Machine;
use crate::machine_file::mm;
use crate::standards::Approach;
use crate::workstation::shoulder_height;

const COMMON_KEYS: [&str; 4] = ["type", "name", "state", "misalignment_mm"];
const LASER_KEYS: [&str; 5] = ["response_ms", "beams_mm", "beam_diameter_mm", "mute_above_sheet_mm", "back_gauge_mode"];
const CURTAIN_KEYS: [&str; 9] =
    ["response_ms", "resolution_mm", "beam_diameter_mm", "distance_mm", "bottom_mm", "height_mm", "width_mm", "approach", "mute_above_sheet_mm"];
const GUARD_KEYS: [&str; 2] = ["position", "open"];
const TWO_HAND_KEYS: [&str; 3] = ["response_ms", "buttons_mm", "reach_mm"];
/// How close a hand must come to an actuator to hold it when not given, mm.
const TWO_HAND_REACH: f64 = 15.0;

/// The default laser beams: (name, y from the punch plane towards the operator, mm).
const LASER_BEAMS: [(&str, f64); 3] = [("front", 10.0), ("middle", 0.0), ("rear", -10.0)];
/// A light curtain's beam diameter when not given, mm.
const CURTAIN_BEAM_DIAMETER: f64 = 4.0;
/// A laser beam's diameter when not given, mm.
const LASER_BEAM_DIAMETER: f64 = 2.0;

fn response(r: &mut Reader, t: &Table, p: &str) -> Option<f64> {
    r.number_in(t, p, "response_ms", 0.0, 1000.0, "a response time in ms").map(|x| x * 1e-3)
}

/// A length in mm within `(min, max, what it is)`, or `default` (m) when absent; m.
fn optional_mm(r: &mut Reader, t: &Table, p: &str, key: &str, (min, max, what): (f64, f64, &str), default: f64) -> Option<f64> {
    if t.contains_key(key) {
        r.number_in(t, p, key, min, max, what).map(|x| x * 1e-3)
    } else {
        Some(default)
    }
}

/// The scenario's devices on `machine` (none when there is no `[[devices]]`).
pub fn read_devices(r: &mut Reader, root: &Table, machine: Option<&Machine>) -> Vec<Device> {
    let mut devices = Vec::new();
    for (i, (p, t)) in r.array_of_tables(root, "devices").into_iter().enumerate() {
        let kind_name = r.choice(
            t,
            &p,
            "type",
            None,
            |s| ["laser-aopd", "light-curtain", "guard", "two-hand"].contains(&s).then(|| s.to_string()),
            "\"laser-aopd\", \"light-curtain\", \"guard\" or \"two-hand\"",
        );
        let name = if t.contains_key("name") { r.string(t, &p, "name") } else { Some(format!("{} {}", kind_name.as_deref().unwrap_or("device"), i + 1)) };
        let state_name = r.choice(
            t,
            &p,
            "state",
            Some("active"),
            |s| ["active", "bypassed", "muted", "misaligned"].contains(&s).then(|| s.to_string()),
            "\"active\", \"bypassed\", \"muted\" or \"misaligned\"",
        );
        let state = match state_name.as_deref() {
            Some("misaligned") => r.numbers::<2>(t, &p, "misalignment_mm").map(|[dy, dz]| DeviceState::Misaligned { dy: dy * 1e-3, dz: dz * 1e-3 }),
            Some(s) => {
                if t.contains_key("misalignment_mm") {
                    r.problem(&Reader::path(&p, "misalignment_mm"), format!("only for state = \"misaligned\", the device is \"{s}\""));
                }
                Some(match s {
                    "bypassed" => DeviceState::Bypassed,
                    "muted" => DeviceState::Muted,
                    _ => DeviceState::Active,
                })
            }
            None => None,
        };
        let kind = match kind_name.as_deref() {
            Some("laser-aopd") => {
                r.unknown_keys(t, &p, &[&COMMON_KEYS[..], &LASER_KEYS[..]].concat());
                read_laser(r, t, &p, machine).map(DeviceKind::LaserAopd)
            }
            Some("light-curtain") => {
                r.unknown_keys(t, &p, &[&COMMON_KEYS[..], &CURTAIN_KEYS[..]].concat());
                read_curtain(r, t, &p, machine).map(DeviceKind::LightCurtain)
            }
            Some("guard") => {
                r.unknown_keys(t, &p, &[&COMMON_KEYS[..], &GUARD_KEYS[..]].concat());
                let position = r.choice(
                    t,
                    &p,
                    "position",
                    None,
                    |s| match s {
                        "side" => Some(GuardPosition::Side),
                        "rear" => Some(GuardPosition::Rear),
                        _ => None,
                    },
                    "\"side\" or \"rear\"",
                );
                let open = r.boolean_or(t, &p, "open", false);
                position.zip(open).map(|(position, open)| DeviceKind::Guard { position, open })
            }
            Some("two-hand") => {
                r.unknown_keys(t, &p, &[&COMMON_KEYS[..], &TWO_HAND_KEYS[..]].concat());
                read_two_hand(r, t, &p, machine).map(DeviceKind::TwoHand)
            }
            _ => None,
        };
        if let (Some(name), Some(kind), Some(state)) = (name, kind, state) {
            if devices.iter().any(|d: &Device| d.name == name) {
                r.problem(&Reader::path(&p, "name"), format!("expected a name no other device has, got \"{name}\" again"));
            }
            devices.push(Device { name, kind, state });
        }
    }
    devices
}

fn read_laser(r: &mut Reader, t: &Table, p: &str, machine: Option<&Machine>) -> Option<LaserAopd> {
    let response_time = response(r, t, p);
    let diameter = optional_mm(r, t, p, "beam_diameter_mm", (0.1, 20.0, "a beam diameter in mm"), LASER_BEAM_DIAMETER * 1e-3);
    let back_gauge_mode = r.boolean_or(t, p, "back_gauge_mode", false);
    let (machine, response_time) = (machine?, response_time?);
    let depth = default_beam_depth(machine, response_time);
    let beams: Option<Vec<LaserBeam>> = if t.contains_key("beams_mm") {
        r.rows::<2>(t, p, "beams_mm").and_then(|rows| {
            if rows.len() > LASER_BEAMS.len() {
                r.problem(&Reader::path(p, "beams_mm"), format!("expected at most {} beams (front, middle, rear), got {}", LASER_BEAMS.len(), rows.len()));
                return None;
            }
            let mut ok = true;
            for (k, [_, below]) in rows.iter().enumerate() {
                if !(*below > 0.0 && *below < 100.0) {
                    r.problem(&format!("{p}.beams_mm[{k}]"), format!("expected a depth below the punch tip in (0, 100) mm, got {below}"));
                    ok = false;
                }
            }
            ok.then(|| {
                rows.iter().zip(LASER_BEAMS).map(|([y, below], (name, _))| LaserBeam { name: name.into(), y: y * 1e-3, below_tip: below * 1e-3 }).collect()
            })
        })
    } else {
        Some(LASER_BEAMS.iter().map(|(name, y)| LaserBeam { name: (*name).into(), y: y * 1e-3, below_tip: depth }).collect())
    };
    let beams = beams?;
    let deepest = beams.iter().map(|b| b.below_tip).fold(0.0, f64::max);
    // Muted no higher than the sheet would break the deepest beam.
    let default_mute = deepest.max(machine.ram.speed_change_above_sheet);
    let mute = optional_mm(r, t, p, "mute_above_sheet_mm", (0.0, 200.0, "a height in mm"), default_mute)?;
    if mute < deepest {
        r.problem(
            &Reader::path(p, "mute_above_sheet_mm"),
            format!(
                "expected at least the deepest beam's {:.1} mm below the tip (lower, the sheet itself breaks the beam), got {:.1} mm",
                deepest * 1e3,
                mute * 1e3
            ),
        );
        return None;
    }
    Some(LaserAopd { beams, beam_diameter: diameter?, mute_above_sheet: mute, response_time, back_gauge_mode: back_gauge_mode? })
}

fn read_two_hand(r: &mut Reader, t: &Table, p: &str, machine: Option<&Machine>) -> Option<TwoHandControl> {
    let response_time = response(r, t, p);
    let reach = optional_mm(r, t, p, "reach_mm", (1.0, 100.0, "a reach in mm"), TWO_HAND_REACH * 1e-3);
    let rows = r.rows::<3>(t, p, "buttons_mm");
    let buttons = rows.and_then(|rows| {
        if rows.len() != 2 {
            r.problem(
                &Reader::path(p, "buttons_mm"),
                format!("expected two actuators [[x, y, z], [x, y, z]] (the right hand's, the left's), got {}", rows.len()),
            );
            None
        } else {
            Some(rows)
        }
    });
    let zs = shoulder_height(machine?);
    // Given in mm from the bed's centre, the die axis and the die's shoulder plane.
    let buttons = buttons?.iter().map(|[x, y, z]| Vector3::new(x * 1e-3, y * 1e-3, zs + z * 1e-3)).collect::<Vec<_>>();
    Some(TwoHandControl { buttons: [buttons[0], buttons[1]], reach: reach?, response_time: response_time? })
}

fn read_curtain(r: &mut Reader, t: &Table, p: &str, machine: Option<&Machine>) -> Option<LightCurtain> {
    let response_time = response(r, t, p);
    let resolution = mm(r.number_in(t, p, "resolution_mm", 10.0, 200.0, "a detection capability in mm"));
    let diameter = optional_mm(r, t, p, "beam_diameter_mm", (0.5, 50.0, "a beam diameter in mm"), CURTAIN_BEAM_DIAMETER * 1e-3);
    let distance = mm(r.number_in(t, p, "distance_mm", 0.0, 3000.0, "a distance from the die axis in mm"));
    let approach = r.choice(
        t,
        p,
        "approach",
        Some("normal"),
        |s| match s {
            "normal" => Some(Approach::Normal),
            "parallel" => Some(Approach::Parallel),
            _ => None,
        },
        "\"normal\" or \"parallel\"",
    );
    let bottom = optional_mm(r, t, p, "bottom_mm", (-500.0, 2000.0, "a height above the die's shoulders in mm"), 0.01);
    let height = if approach == Some(Approach::Normal) { mm(r.number_in(t, p, "height_mm", 10.0, 3000.0, "a protective height in mm")) } else { Some(0.0) };
    let machine = machine?;
    let width = optional_mm(r, t, p, "width_mm", (10.0, 10_000.0, "a width in mm"), machine.frame.working_length)?;
    let mute = optional_mm(r, t, p, "mute_above_sheet_mm", (0.0, 200.0, "a height in mm"), machine.ram.speed_change_above_sheet)?;
    let (resolution, diameter) = (resolution?, diameter?);
    if diameter >= resolution {
        r.problem(
            &Reader::path(p, "beam_diameter_mm"),
            format!("expected less than the detection capability {:.0} mm, got {:.1} mm", resolution * 1e3, diameter * 1e3),
        );
        return None;
    }
    Some(LightCurtain {
        resolution,
        beam_diameter: diameter,
        distance: distance?,
        bottom: bottom?,
        height: height?,
        width,
        approach: approach?,
        response_time: response_time?,
        mute_above_sheet: mute,
    })
}
