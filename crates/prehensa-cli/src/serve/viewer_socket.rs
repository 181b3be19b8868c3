//! One viewer's WebSocket (docs/viewer.md): the scene when it changes, then a frame each time
//! the physics thread refills the mailbox (a viewer too slow for that misses frames: the
//! mailbox holds one); the viewer's messages parsed into commands for the physics thread, a
//! malformed one answered with an error frame.

use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::Arc;

use axum::extract::ws::{Message, Utf8Bytes, WebSocket};
use prehensa_hand::Side;
use prehensa_io::stream::PadDiff;
use prehensa_press::cycle::OperatorCommand;
use serde_json::{json, Value};
use tokio::sync::watch;

use super::browser_driver::Keys;
use super::physics::{Command, Driver, Published};

/// A viewer that acknowledges frames gets at most this many ahead of its last acknowledgement
/// (a page busy drawing then gets fresh frames, not a backlog).
const FRAMES_IN_FLIGHT: u64 = 2;
/// Pad nodes that moved less than this since a viewer last got them are not sent again, m.
const PAD_TOLERANCE: f32 = 2e-5;
/// The longest message a viewer may send, bytes (a WebXR hand is about 3 kB).
pub const LARGEST_MESSAGE: usize = 64 * 1024;

/// What the viewers share.
pub struct Shared {
    pub mailbox: watch::Receiver<Published>,
    pub commands: SyncSender<Command>,
    /// The bundled scenarios a viewer may choose.
    pub bundled: Vec<String>,
}

/// Serves one viewer until it leaves.
pub async fn serve_viewer(mut socket: WebSocket, shared: Arc<Shared>) {
    let mut mailbox = shared.mailbox.clone();
    mailbox.mark_changed();
    let (mut scene_sent, mut events_sent) = (u64::MAX, u64::MAX);
    let mut pads = PadDiff::new();
    let mut seq = 0u64;
    let mut acked: Option<u64> = None;
    loop {
        tokio::select! {
            changed = mailbox.changed() => {
                if changed.is_err() {
                    break;
                }
                // Only Arcs are cloned under the lock: the physics thread never waits on a viewer.
                let latest = mailbox.borrow_and_update().clone();
                if latest.scene.is_empty() {
                    continue; // the first trial is still being built
                }
                if acked.is_some_and(|a| seq >= a + FRAMES_IN_FLIGHT) && latest.scene_id == scene_sent {
                    continue; // dropped: this viewer has not caught up yet
                }
                let mut out = Vec::with_capacity(2);
                if latest.scene_id != scene_sent {
                    scene_sent = latest.scene_id;
                    pads.reset();
                    events_sent = u64::MAX;
                    out.push(latest.scene.as_str().to_string());
                }
                seq += 1;
                // This viewer's own part (its pad differences, events when they changed), then
                // the part all viewers share, serialised once per frame.
                let mut own = format!(r#"{{"type":"frame","seq":{seq},"scene_id":{},"pads":{}"#, latest.scene_id, pads.changes(&latest.world.pads, PAD_TOLERANCE));
                if latest.events_id != events_sent {
                    events_sent = latest.events_id;
                    own.push_str(&format!(r#","events":{}"#, latest.events));
                }
                out.push(format!("{own},{}}}", latest.shared_json()));
                for text in out {
                    if socket.send(Message::Text(Utf8Bytes::from(text))).await.is_err() {
                        return;
                    }
                }
            }
            incoming = socket.recv() => {
                let reply = match incoming {
                    None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                    Some(Ok(Message::Text(text))) => match ack(text.as_str()) {
                        Some(n) => {
                            acked = Some(n.min(seq));
                            None
                        }
                        None => handle(text.as_str(), &shared),
                    },
                    Some(Ok(Message::Binary(_))) => Some(error("binary messages are not understood; send JSON text (docs/viewer.md)", "")),
                    Some(Ok(_)) => None,
                };
                if let Some(reply) = reply {
                    if socket.send(Message::Text(Utf8Bytes::from(reply.to_string()))).await.is_err() {
                        return;
                    }
                }
            }
        }
    }
}

/// The frame number of an acknowledgement `{"type":"ack","seq":N}` (checked before the full parse:
/// a viewer sends one per frame).
fn ack(text: &str) -> Option<u64> {
    if !text.contains("\"ack\"") {
        return None;
    }
    let v: Value = serde_json::from_str(text).ok()?;
    (v.get("type")?.as_str()? == "ack").then(|| v.get("seq")?.as_u64()).flatten()
}

fn error(message: &str, received: &str) -> Value {
    let shown: String = received.chars().take(200).collect();
    json!({"type": "error", "message": message, "received": shown})
}

/// A viewer's message: its command passed on, or the reply (an error, a pong).
fn handle(text: &str, shared: &Shared) -> Option<Value> {
    if text.len() > LARGEST_MESSAGE {
        return Some(error(&format!("message of {} bytes; at most {LARGEST_MESSAGE}", text.len()), text));
    }
    let command = match parse(text, &shared.bundled) {
        Ok(Some(c)) => c,
        Ok(None) => return Some(json!({"type": "pong"})),
        Err(e) => return Some(error(&e, text)),
    };
    match shared.commands.try_send(command) {
        Ok(()) => None,
        Err(TrySendError::Full(_)) => Some(error("the physics thread's command queue is full; the message was dropped", text)),
        Err(TrySendError::Disconnected(_)) => Some(error("the simulation has stopped", text)),
    }
}

fn number(v: &Value, field: &str) -> Result<f64, String> {
    v.get(field).and_then(Value::as_f64).filter(|x| x.is_finite()).ok_or_else(|| format!("field '{field}': expected a finite number"))
}

fn side(v: &Value) -> Result<Side, String> {
    match v.get("hand").and_then(Value::as_str) {
        Some("right") => Ok(Side::Right),
        Some("left") => Ok(Side::Left),
        _ => Err("field 'hand': expected \"right\" or \"left\"".into()),
    }
}

/// A viewer's JSON message as a command (`Ok(None)`: a ping). The error names the field and
/// what was expected.
pub fn parse(text: &str, bundled: &[String]) -> Result<Option<Command>, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let kind = v
        .get("type")
        .and_then(Value::as_str)
        .ok_or("field 'type': expected a string (play, pause, step, speed, restart, scenario, replay, drive, keys, xr_hand, ping)")?;
    Ok(Some(match kind {
        "ping" => return Ok(None),
        "play" => Command::Play,
        "pause" => Command::Pause,
        "restart" => Command::Restart,
        "step" => {
            let n = v
                .get("steps")
                .map_or(Some(1), Value::as_u64)
                .filter(|n| (1..=10_000).contains(n))
                .ok_or("field 'steps': expected an integer from 1 to 10000")?;
            Command::Step(n as usize)
        }
        "speed" => {
            let s = number(&v, "value")?;
            if !(0.01..=1.0).contains(&s) {
                return Err("field 'value': expected a share of real time from 0.01 to 1".into());
            }
            Command::Speed(s)
        }
        "scenario" => {
            let name = v.get("name").and_then(Value::as_str).ok_or("field 'name': expected a bundled scenario's name")?;
            if !bundled.iter().any(|b| b == name) {
                return Err(format!("field 'name': no bundled scenario '{name}' (have: {})", bundled.join(", ")));
            }
            Command::Scenario(name.to_string())
        }
        "replay" => {
            let id = v.get("trial").and_then(Value::as_i64).filter(|id| *id > 0).ok_or("field 'trial': expected a stored trial's id (a positive integer)")?;
            Command::Replay(id)
        }
        "drive" => match v.get("by").and_then(Value::as_str) {
            Some("scripted") => Command::Drive(Driver::Scripted),
            Some("browser") | Some("keyboard") | Some("xr") => Command::Drive(Driver::Browser),
            _ => return Err("field 'by': expected \"scripted\" or \"browser\"".into()),
        },
        "keys" => {
            let hand = if side(&v)? == Side::Right { 0 } else { 1 };
            let d = v.get("direction").and_then(Value::as_array).filter(|a| a.len() == 3).ok_or("field 'direction': expected three numbers")?;
            let mut direction = [0.0; 3];
            for (k, x) in d.iter().enumerate() {
                direction[k] = x.as_f64().filter(|x| x.is_finite()).ok_or("field 'direction': expected three finite numbers")?.clamp(-1.0, 1.0);
            }
            let grip = number(&v, "grip")?.clamp(0.0, 1.0);
            let command = match v.get("pedal").and_then(Value::as_str).unwrap_or("off") {
                "off" => OperatorCommand::default(),
                "run" => OperatorCommand { run: true, ..OperatorCommand::default() },
                "emergency" => OperatorCommand { emergency: true, ..OperatorCommand::default() },
                "reset" => OperatorCommand { reset: true, ..OperatorCommand::default() },
                other => return Err(format!("field 'pedal': expected off, run, emergency or reset, not '{other}'")),
            };
            Command::Keys(Keys { hand, direction, grip, command })
        }
        "xr_hand" => {
            let side = side(&v)?;
            let joints = v.get("joints").and_then(Value::as_array).filter(|a| a.len() == 25).ok_or("field 'joints': expected the 25 WebXR joints")?;
            let mut poses = Vec::with_capacity(25);
            for (k, j) in joints.iter().enumerate() {
                let j = j.as_array().filter(|a| a.len() == 7).ok_or_else(|| format!("field 'joints[{k}]': expected [x, y, z, qx, qy, qz, qw]"))?;
                let mut pose = [0.0; 7];
                for (i, x) in j.iter().enumerate() {
                    pose[i] = x.as_f64().ok_or_else(|| format!("field 'joints[{k}]': expected numbers"))?;
                }
                poses.push(pose);
            }
            Command::XrHand(side, poses)
        }
        other => return Err(format!("field 'type': '{other}' is not a message of the viewer protocol (docs/viewer.md)")),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_messages_name_the_field() {
        let bundled = vec!["careful-single-bend".to_string()];
        for (text, field) in [
            ("{", "not JSON"),
            ("{}", "field 'type'"),
            (r#"{"type":"fly"}"#, "'fly'"),
            (r#"{"type":"speed","value":3}"#, "field 'value'"),
            (r#"{"type":"step","steps":0}"#, "field 'steps'"),
            (r#"{"type":"scenario","name":"../../etc/passwd"}"#, "no bundled scenario"),
            (r#"{"type":"replay","trial":"x"}"#, "field 'trial'"),
            (r#"{"type":"keys","hand":"middle","direction":[0,0,0],"grip":0}"#, "field 'hand'"),
            (r#"{"type":"keys","hand":"right","direction":[0,0],"grip":0}"#, "field 'direction'"),
            (r#"{"type":"keys","hand":"right","direction":[0,0,0],"grip":0,"pedal":"down"}"#, "field 'pedal'"),
            (r#"{"type":"xr_hand","hand":"left","joints":[]}"#, "field 'joints'"),
        ] {
            let e = parse(text, &bundled).err().unwrap_or_else(|| panic!("{text} accepted"));
            assert!(e.contains(field), "{text}: {e}");
        }
        assert!(matches!(parse(r#"{"type":"scenario","name":"careful-single-bend"}"#, &bundled), Ok(Some(Command::Scenario(_)))));
        assert!(matches!(parse(r#"{"type":"ping"}"#, &bundled), Ok(None)));
        assert_eq!(ack(r#"{"type":"ack","seq":12}"#), Some(12));
        assert_eq!(ack(r#"{"type":"ack","seq":-1}"#), None);
        assert_eq!(ack(r#"{"type":"play"}"#), None);
    }
}
