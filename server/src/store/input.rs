//! A job's input as the server validated it, stored once at submit (`jobs.input`):
//! versioned JSON, so a row written by an older build still loads, and a row written
//! before the record existed (migration 0002) is read from its `spec` and `mask`
//! columns instead. Workers are handed what is here, never the request as sent.

use mst_proto::JobSpec;
use serde::{Deserialize, Serialize};

/// The record's current version. A reader accepts every version up to this one.
pub const VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputRecord {
    pub version: u32,
    /// The word as validated (shaping normalises it the same way everywhere).
    pub word: String,
    /// The script under its canonical name; `None`: guessed from the characters.
    pub script: Option<String>,
    /// An installed font's name; `None`: the script's defaults.
    pub font: Option<String>,
    pub mask: MaskRecord,
}

/// Where the mask comes from, by source: a built-in shape is drawn at each level's
/// size from its outline; an upload was binarised at submit into `job_masks`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum MaskRecord {
    Shape {
        name: String,
    },
    Upload {
        /// The canvas sizes stored in `job_masks`.
        sizes: Vec<u32>,
        /// Of the upload as received (hex).
        sha256: String,
        /// Specks dropped when it was binarised (issue 12): absent when none, and on
        /// records from before.
        #[serde(default, skip_serializing_if = "is_zero")]
        dropped_specks: u32,
    },
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl InputRecord {
    /// The record of a validated spec (the shape already under its canonical name).
    pub fn new(spec: &JobSpec, mask: MaskRecord) -> InputRecord {
        InputRecord {
            version: VERSION,
            word: spec.word.clone(),
            script: spec.script.clone(),
            font: spec.font.clone(),
            mask,
        }
    }

    /// Reads a stored record; one of a version this build does not know is an error.
    pub fn parse(json: &str) -> Result<InputRecord, String> {
        #[derive(Deserialize)]
        struct Version {
            version: u32,
        }
        let v: Version = serde_json::from_str(json).map_err(|e| format!("the stored input is not readable: {e}"))?;
        if v.version == 0 || v.version > VERSION {
            return Err(format!("the stored input is of version {}; this build reads 1 to {VERSION}", v.version));
        }
        serde_json::from_str(json).map_err(|e| format!("the stored input is not readable: {e}"))
    }

    /// The record of a row stored before records existed: its spec, and an upload's
    /// canvases at `sizes` (made from the stored upload the first time they are read).
    pub fn legacy(spec: &JobSpec, sizes: &[u32]) -> InputRecord {
        let mask = match &spec.shape {
            Some(name) => MaskRecord::Shape { name: name.clone() },
            None => MaskRecord::Upload { sizes: sizes.to_vec(), sha256: String::new(), dropped_specks: 0 },
        };
        InputRecord::new(spec, mask)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(json: serde_json::Value) -> JobSpec {
        serde_json::from_value(json).unwrap()
    }

    #[test]
    fn a_record_round_trips_in_its_documented_shape() {
        let r = InputRecord::new(
            &spec(serde_json::json!({ "word": "FISH", "script": "latin" })),
            MaskRecord::Upload { sizes: vec![256, 512], sha256: "ab".into(), dropped_specks: 0 },
        );
        let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        assert_eq!(
            v,
            serde_json::json!({ "version": 1, "word": "FISH", "script": "latin", "font": null,
                "mask": { "source": "upload", "sizes": [256, 512], "sha256": "ab" } })
        );
        assert_eq!(InputRecord::parse(&r.to_json()), Ok(r));
    }

    #[test]
    fn a_newer_version_is_refused_and_a_legacy_row_is_read_from_its_spec() {
        let newer = r#"{"version": 2, "word": "FISH", "mask": {"source": "hologram"}}"#;
        assert!(InputRecord::parse(newer).unwrap_err().contains("version 2"));
        let shape = InputRecord::legacy(&spec(serde_json::json!({ "word": "CAT", "shape": "cat" })), &[256, 512]);
        assert_eq!(shape.mask, MaskRecord::Shape { name: "cat".into() });
        let upload = InputRecord::legacy(&spec(serde_json::json!({ "word": "CAT" })), &[256, 512]);
        assert!(matches!(upload.mask, MaskRecord::Upload { ref sizes, .. } if sizes == &[256, 512]));
    }
}
