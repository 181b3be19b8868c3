//! The trial's report: one self-contained HTML file (no scripts, no external resources) with
//! the scenario, the bends, the operator's closest approach to the tools, and timeline plots.

use prehensa_press::crush::EventKind;
use std::fmt::Write as _;

use prehensa_press::scenario::Scenario;
use prehensa_press::trial::{TrialResult, FINGERS};

use crate::plot::{svg, Panel, Series};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The report of `result` on `scenario`; `summary` is the JSON written beside it.
/// The devices' checks and trips, and the hazardous events and injuries.
fn safety_sections(h: &mut String, result: &TrialResult) {
    if !result.device_checks.is_empty() {
        let _ = write!(h, "<h2>Protective devices</h2><table><tr><th>device</th><th>check</th><th>needed mm</th><th>installed mm</th><th>result</th></tr>");
        for c in &result.device_checks {
            let mm = |x: f64| if x.is_finite() { format!("{:.1}", x * 1e3) } else { "—".into() };
            let _ = write!(
                h,
                "<tr><td>{}</td><td style=\"text-align:left\">{}: {}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
                escape(&c.device),
                escape(&c.quantity),
                escape(&c.detail),
                mm(c.needed),
                mm(c.installed),
                if c.passed { "ok" } else { "bad" },
                if c.passed { "pass" } else { "fail" }
            );
        }
        let _ = write!(h, "</table>");
    }
    if !result.trips.is_empty() {
        let _ = write!(h, "<h3>Trips</h3><table><tr><th>device</th><th>seen s</th><th>beam</th><th>broken by</th><th>ram mm/s</th><th>stop commanded s</th><th>overrun mm</th><th>at rest s</th></tr>");
        for t in &result.trips {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{:.0}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
                escape(&t.device),
                t.detected_at,
                escape(&t.beam),
                escape(&t.by),
                t.ram_speed * 1e3,
                t.commanded_at,
                t.stopped_travel.map_or("—".into(), |x| format!("{:.1}", (x - t.ram_travel) * 1e3)),
                t.stopped_at.map_or("—".into(), |x| format!("{x:.3}"))
            );
        }
        let _ = write!(h, "</table>");
    }
    let _ = write!(h, "<h2>Hazardous events and injuries</h2>");
    if result.events.is_empty() {
        let _ =
            write!(h, "<p class=\"ok\">None: no hand part was inside a closing gap narrower than EN ISO 13854 allows while it closed faster than 10 mm/s.</p>");
        return;
    }
    let _ = write!(
        h,
        "<table><tr><th>kind</th><th>part</th><th>gap</th><th>from s</th><th>to s</th><th>gap mm</th><th>narrowest mm</th><th>closing mm/s</th><th>pinch N</th><th>devices</th></tr>"
    );
    for e in &result.events {
        let _ = write!(
            h,
            "<tr><td class=\"{}\">{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.0}</td><td>{:.0}</td><td>{}</td></tr>",
            if e.kind == EventKind::Injury { "bad" } else { "" },
            e.kind.name(),
            escape(&e.part.to_string()),
            escape(e.gap.name()),
            e.started_at,
            e.ended_at.map_or("end".into(), |x| format!("{x:.3}")),
            e.gap_at_onset * 1e3,
            e.narrowest_gap * 1e3,
            e.fastest_closing * 1e3,
            e.pinch_force,
            escape(&e.devices.join(", "))
        );
    }
    let _ = write!(h, "</table>");
}

pub fn html(scenario: &Scenario, result: &TrialResult, summary: &serde_json::Value) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Prehensa trial — {name}</title><style>\
         body{{font-family:system-ui,sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#1e293b}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #cbd5e1;padding:4px 10px;text-align:right}}\
         th{{background:#f1f5f9}}td:first-child,th:first-child{{text-align:left}}.bad{{color:#b91c1c;font-weight:600}}.ok{{color:#15803d}}\
         pre{{background:#f8fafc;padding:1em;overflow:auto;font-size:12px}}</style></head><body>",
        name = escape(&scenario.name)
    );
    let _ = write!(h, "<h1>Press-brake trial: {}</h1><p>{}</p>", escape(&scenario.name), escape(scenario.description.trim()));
    let injured = result.events.iter().any(|e| e.kind == EventKind::Injury);
    let _ = write!(h, "<p class=\"{}\"><strong>{}</strong></p>", if injured { "bad" } else { "ok" }, escape(&prehensa_press::trial::verdict(result)));
    let devices = if scenario.devices.is_empty() {
        "none".to_string()
    } else {
        scenario.devices.iter().map(|d| format!("{} ({}, {})", escape(&d.name), d.type_name(), d.state.name())).collect::<Vec<_>>().join("; ")
    };
    let _ = write!(
        h,
        "<h2>Work situation</h2><table><tr><th>item</th><th>value</th></tr>\
         <tr><td>machine</td><td>{} ({})</td></tr><tr><td>part</td><td>{:.0} × {:.0} × {:.1} mm, {:.0} MPa</td></tr>\
         <tr><td>operator</td><td>carefulness {:.2}, speed {:.2}, reaction {:.2} s, hands {:?} {:.0} % / {:?} {:.0} %</td></tr>\
         <tr><td>protective devices</td><td>{}</td></tr><tr><td>seed</td><td>{}</td></tr></table>",
        escape(&scenario.machine.name),
        escape(&scenario.machine_source),
        scenario.part.width * 1e3,
        scenario.part.depth * 1e3,
        scenario.part.thickness * 1e3,
        scenario.part.uts * 1e-6,
        scenario.operator.params.carefulness,
        scenario.operator.params.speed,
        scenario.operator.params.reaction_time,
        scenario.operator.right.sex,
        scenario.operator.right.percentile,
        scenario.operator.left.sex,
        scenario.operator.left.percentile,
        devices,
        scenario.seed
    );
    safety_sections(&mut h, result);
    let _ = write!(
        h,
        "<h2>Bends</h2><table><tr><th>bend</th><th>programmed °</th><th>reached °</th><th>error °</th><th>bend line to punch mm</th><th>cycle s</th></tr>"
    );
    for (i, b) in result.bends.iter().enumerate() {
        let error = (b.reached_angle - b.programmed_angle).to_degrees();
        let class = if error.abs() < 1.0 { "ok" } else { "bad" };
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{:.2}</td><td class=\"{class}\">{:.2}</td><td>{:+.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
            i + 1,
            b.programmed_angle.to_degrees(),
            b.reached_angle.to_degrees(),
            error,
            b.position_error * 1e3,
            b.finished_at - b.started_at
        );
    }
    let _ = write!(
        h,
        "</table><p>Sheet dropped: <b class=\"{}\">{}</b>. Carried to the gauges with {:.0} % of its weight on the hands. Placement at the pedal: {}. Largest push of the sheet on the hands while the punch was in it: {:.1} N. Misplaced strokes: {}.</p>",
        if result.sheet_dropped { "bad" } else { "ok" },
        if result.sheet_dropped { "yes" } else { "no" },
        100.0 * result.carried_fraction,
        result.placement_error.map_or("never pressed".into(), |e| format!("back edge {:.2} mm from the gauge stops", e * 1e3)),
        result.flange_on_hands,
        result.misplaced_bends
    );
    let _ = write!(h, "<h2>Closest approach to the danger zone</h2><p>The zone: the slab under the punch's footprint, from the die's shoulder plane to the punch tip, along the working length; negative inside.</p><table><tr><th>hand</th>");
    for f in FINGERS {
        let _ = write!(h, "<th>{f} mm</th>");
    }
    let _ = write!(h, "</tr>");
    for (i, hand) in ["right", "left"].iter().enumerate() {
        let _ = write!(h, "<tr><td>{hand}</td>");
        for f in 0..5 {
            let (d, t) = result.smallest_distance[i][f];
            let class = if d <= 0.0 { "bad" } else { "ok" };
            let _ = write!(h, "<td class=\"{class}\">{:.1} <small>at {:.2} s</small></td>", d * 1e3, t);
        }
        let _ = write!(h, "</tr>");
    }
    let _ = write!(h, "</table>");
    let series = |name: &str, f: &dyn Fn(&prehensa_press::trial::Sample) -> f64| Series {
        name: name.into(),
        points: result.timeline.iter().map(|s| (s.time, f(s))).collect(),
    };
    let panels = [
        Panel { title: "Ram".into(), x_label: "time s".into(), y_label: "travel mm".into(), series: vec![series("travel", &|s| s.ram_travel * 1e3)] },
        Panel {
            title: "Sheet".into(),
            x_label: "time s".into(),
            y_label: "fold °".into(),
            series: vec![series("fold of the bend being made", &|s| s.fold.abs().to_degrees())],
        },
        Panel {
            title: "Operator".into(),
            x_label: "time s".into(),
            y_label: "fingertip distance mm".into(),
            series: vec![series("nearest fingertip", &|s| (s.fingertip_distance * 1e3).min(300.0))],
        },
        Panel {
            title: "Contact".into(),
            x_label: "time s".into(),
            y_label: "force N".into(),
            series: if result.device.is_some() {
                vec![series("sheet on hands", &|s| s.hands_force), series("haptic arm renders", &|s| s.device_force)]
            } else {
                vec![series("sheet on hands", &|s| s.hands_force)]
            },
        },
    ];
    let _ = write!(h, "<h2>Timeline</h2>{}", svg("Trial timeline", &panels[..2]));
    let _ = write!(h, "{}", svg("Operator and contact", &panels[2..]));
    let _ = write!(
        h,
        "<h2>Computation</h2><p>Step: median {:.0} µs, 99th percentile {:.0} µs, largest {:.0} µs; {} steps with an unconverged solve; real-time factor {:.2} ({:.2} s simulated in {:.2} s).</p>",
        result.step_median * 1e6,
        result.step_p99 * 1e6,
        result.step_max * 1e6,
        result.unconverged_steps,
        result.real_time_factor(),
        result.simulated,
        result.wall
    );
    let _ = writeln!(
        h,
        "<h2>summary.json</h2><pre>{}</pre><h2>Scenario as run</h2><pre>{}</pre></body></html>",
        escape(&serde_json::to_string_pretty(summary).unwrap_or_default()),
        escape(&scenario.text)
    );
    h
}
