//! The virtual arm's state file (`bravo7 virtual-arm --state FILE`): what the real arm keeps in
//! flash across a restart — for now its workspace restrictions (the document: "automatically saved
//! when they are sent to the manipulator").
//!
//! JSON, SI units (m), base frame, one entry per slot (null: clear):
//!
//! ```json
//! { "format": "bravo7-virtual-arm-state", "version": 1, "units": "m",
//!   "box_obstacles": [ {"corner1": [0.3, -0.1, -0.2], "corner2": [0.5, 0.1, 0.0]}, null, null, null ],
//!   "cylinder_obstacles": [ null, {"end1": [0, 0, -0.3], "end2": [0, 0, -0.1], "radius": 0.05}, null, null ] }
//! ```
//!
//! Written whole to a temporary file beside it, flushed to disk and renamed over it, so a crash
//! leaves the old file or the new one, never half of one. Read with every field required and no
//! other allowed; a malformed file is an error naming the file and what is wrong in it.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::firmware::workspace::{BoxObstacle, CylinderObstacle, Obstacles, BOXES, CYLINDERS};

/// The `format` field's value.
pub const FORMAT: &str = "bravo7-virtual-arm-state";
/// The `version` field's value this build writes and reads.
pub const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxEntry {
    corner1: [f64; 3],
    corner2: [f64; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CylinderEntry {
    end1: [f64; 3],
    end2: [f64; 3],
    radius: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    format: String,
    version: u32,
    units: String,
    box_obstacles: [Option<BoxEntry>; BOXES],
    cylinder_obstacles: [Option<CylinderEntry>; CYLINDERS],
}

/// The obstacles kept in `path`: none if the file does not exist yet (a first run); an error
/// naming the file if it cannot be read or is malformed (bad JSON, a missing or unknown field,
/// another format, version or unit, an obstacle a packet could not set).
pub fn load(path: &Path) -> Result<Obstacles, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Obstacles::default()),
        Err(e) => return Err(format!("state file {}: cannot read it: {e}", path.display())),
    };
    parse(&text).map_err(|e| format!("state file {}: {e}", path.display()))
}

/// The obstacles of a state file's text (errors without the file's name: see [`load`]).
pub fn parse(text: &str) -> Result<Obstacles, String> {
    let file: StateFile = serde_json::from_str(text).map_err(|e| format!("not a state file: {e}"))?;
    if file.format != FORMAT {
        return Err(format!("format: expected {FORMAT:?}, got {:?}", file.format));
    }
    if file.version != VERSION {
        return Err(format!("version: expected {VERSION}, got {}", file.version));
    }
    if file.units != "m" {
        return Err(format!("units: expected \"m\" (SI), got {:?}", file.units));
    }
    let mut obstacles = Obstacles::default();
    for (k, entry) in file.box_obstacles.iter().enumerate() {
        if let Some(b) = entry {
            let checked = BoxObstacle::new(b.corner1, b.corner2).map_err(|e| format!("box_obstacles[{k}]: {e}"))?;
            obstacles.boxes[k] = Some(checked);
        }
    }
    for (k, entry) in file.cylinder_obstacles.iter().enumerate() {
        if let Some(c) = entry {
            let checked = CylinderObstacle::new(c.end1, c.end2, c.radius).map_err(|e| format!("cylinder_obstacles[{k}]: {e}"))?;
            obstacles.cylinders[k] = Some(checked);
        }
    }
    Ok(obstacles)
}

/// The state file's text for `obstacles`.
pub fn to_text(obstacles: &Obstacles) -> String {
    let file = StateFile {
        format: FORMAT.into(),
        version: VERSION,
        units: "m".into(),
        box_obstacles: obstacles.boxes.map(|b| b.map(|b| BoxEntry { corner1: b.corners[0], corner2: b.corners[1] })),
        cylinder_obstacles: obstacles.cylinders.map(|c| c.map(|c| CylinderEntry { end1: c.ends[0], end2: c.ends[1], radius: c.radius })),
    };
    let mut text = serde_json::to_string_pretty(&file).expect("plain data serialises");
    text.push('\n');
    text
}

/// Writes `obstacles` to `path` atomically: a temporary file beside it, synced, then renamed over it.
pub fn save(path: &Path, obstacles: &Obstacles) -> Result<(), String> {
    let tmp = temporary(path);
    let write = || -> std::io::Result<()> {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(to_text(obstacles).as_bytes())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("state file {}: cannot write it: {e}", path.display())
    })
}

/// `dir/.name.tmp` for `dir/name`: in the same directory, so the rename stays on one file system.
fn temporary(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}
