//! What a submission must be: the body read (JSON or multipart with an uploaded
//! mask), every field checked, the word shaped, the shape looked up and an upload
//! decoded and binarised, all before anything is written.

use axum::extract::{FromRequest, Multipart, Request};
use axum::http::{HeaderMap, StatusCode};
use mst_proto::{ErrorCode, JobSpec, bounds};

use super::error::{ApiError, parse_json};
use crate::SharedApp;
use crate::engine::PreparedUpload;

/// The longest `Idempotency-Key` (visible ASCII).
pub const MAX_IDEMPOTENCY_KEY: usize = 200;

pub(super) fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get("idempotency-key") else { return Ok(None) };
    match v.to_str() {
        Ok(s) if !s.is_empty() && s.len() <= MAX_IDEMPOTENCY_KEY && s.bytes().all(|b| b.is_ascii_graphic()) => {
            Ok(Some(s.to_string()))
        }
        _ => Err(ApiError::new(
            ErrorCode::InvalidField,
            "The Idempotency-Key header must be 1 to 200 visible ASCII characters.",
        )),
    }
}

/// A multipart read that failed: too large (413), too slow (408) or malformed (400).
fn multipart_error(e: &axum::extract::multipart::MultipartError) -> ApiError {
    if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        return ApiError::new(ErrorCode::PayloadTooLarge, "The upload is larger than the limit.");
    }
    super::error::timeout_of(e).unwrap_or_else(|| {
        ApiError::new(ErrorCode::InvalidMultipart, format!("The multipart body is malformed: {}.", e.body_text()))
    })
}

pub(super) async fn read_multipart(app: &SharedApp, req: Request) -> Result<(JobSpec, Option<Vec<u8>>), ApiError> {
    let bad = |m: String| ApiError::new(ErrorCode::InvalidMultipart, m);
    let mut form = Multipart::from_request(req, app)
        .await
        .map_err(|e| bad(format!("The multipart body is malformed: {}.", e.body_text())))?;
    let (mut spec, mut mask) = (None, None);
    loop {
        let field = match form.next_field().await {
            Ok(Some(f)) => f,
            Ok(None) => break,
            Err(e) => return Err(multipart_error(&e)),
        };
        let name = field.name().unwrap_or("").to_string();
        // A repeated part would silently win over the first: refuse it before reading it.
        if (name == "spec" && spec.is_some()) || (name == "mask" && mask.is_some()) {
            return Err(bad(format!("The '{name}' part appears more than once: send each part once.")));
        }
        let limit = if name == "mask" { app.cfg.max_upload } else { app.cfg.max_json };
        let mut buf = Vec::new();
        let mut field = field;
        loop {
            match field.chunk().await {
                Ok(Some(chunk)) => {
                    if buf.len() + chunk.len() > limit {
                        return Err(ApiError::new(
                            ErrorCode::PayloadTooLarge,
                            format!("The '{name}' part is larger than the {limit}-byte limit."),
                        ));
                    }
                    buf.extend_from_slice(&chunk);
                }
                Ok(None) => break,
                Err(e) => return Err(multipart_error(&e)),
            }
        }
        match name.as_str() {
            "spec" => spec = Some(parse_json::<JobSpec>(&buf)?),
            "mask" => mask = Some(buf),
            other => return Err(bad(format!("Unexpected part '{other}': send only 'spec' and 'mask'."))),
        }
    }
    let spec = spec.ok_or_else(|| bad("The multipart body needs a 'spec' part holding the job as JSON.".into()))?;
    Ok((spec, mask))
}

/// Every check a job must pass before it is stored. Returns the spec as validated
/// and an upload's canvases, binarised once here at each level's size.
pub(super) async fn validate(
    app: &SharedApp,
    mut spec: JobSpec,
    upload: Option<&[u8]>,
) -> Result<(JobSpec, PreparedUpload), ApiError> {
    if !bounds::CANDIDATES.contains(&spec.candidates) {
        return Err(ApiError::field(format!(
            "'candidates' must be between {} and {}.",
            bounds::CANDIDATES.start(),
            bounds::CANDIDATES.end()
        )));
    }
    if spec.seed > bounds::MAX_SEED {
        return Err(ApiError::field(format!("'seed' must be between 0 and {}.", bounds::MAX_SEED)));
    }
    if spec.top < 1 {
        return Err(ApiError::field("'top' must be between 1 and 'candidates'."));
    }
    // Its own code: the one limit on a JobSpec that its schema cannot state.
    if spec.top > spec.candidates {
        return Err(ApiError::new(ErrorCode::TopExceedsCandidates, "'top' must be between 1 and 'candidates'."));
    }
    if let Some(it) = spec.iterations
        && !bounds::ITERATIONS.contains(&it)
    {
        return Err(ApiError::field(format!(
            "'iterations' must be between {} and {}.",
            bounds::ITERATIONS.start(),
            bounds::ITERATIONS.end()
        )));
    }
    if spec.concept.is_some() && (spec.shape.is_some() || upload.is_some()) {
        return Err(ApiError::field("Give one of 'shape', 'concept' or an uploaded mask, not several."));
    }
    match (&spec.shape, upload) {
        (Some(_), Some(_)) => {
            return Err(ApiError::new(ErrorCode::MaskMissing, "Give either 'shape' or an uploaded mask, not both."));
        }
        (None, None) if spec.concept.is_none() => {
            return Err(ApiError::new(
                ErrorCode::MaskMissing,
                "Give a built-in 'shape' or a 'concept' (see /v1/shapes?q=WORD) or upload a mask image.",
            ));
        }
        _ => {}
    }
    if let Some(concept) = spec.concept.take() {
        let concept = concept_text(&concept)?;
        // The job runs on the shape the concept names; its `mask` says which.
        spec.shape = Some(app.engine.concept_shape(&concept)?);
        spec.concept = Some(concept);
    } else if let Some(shape) = &spec.shape {
        spec.shape = Some(app.engine.check_shape(shape)?);
    }
    // Stored as validated: the script under its canonical name (a bad one is refused below).
    if let Some(script) = &spec.script
        && let Ok(s) = script.parse::<mst::text::Script>()
    {
        spec.script = Some(s.name().to_string());
    }
    if upload.is_none()
        && let Some(verdict) = app.engine.cached_word(&spec.word, spec.script.as_deref(), spec.font.as_deref())
    {
        return verdict.map(|_| (spec, PreparedUpload::default()));
    }
    // Shaping and decoding are CPU work: off the async threads, and below them, so that
    // eight 8192² uploads decoding at once on two cores do not hold up the threads that
    // answer every other request. The blocking thread keeps the lower priority for
    // whatever it runs next, which is CPU or file work too.
    let engine = app.engine.clone();
    let (word, script, font) = (spec.word.clone(), spec.script.clone(), spec.font.clone());
    let upload = upload.map(|b| b.to_vec());
    let sizes = app.policy().mask_sizes();
    let masks = tokio::task::spawn_blocking(move || {
        mst::service::slot::set_thread_nice(BLOCKING_NICE);
        engine.check_word(&word, script.as_deref(), font.as_deref())?;
        match upload {
            Some(bytes) => engine.prepare_upload(&bytes, &sizes),
            None => Ok(PreparedUpload::default()),
        }
    })
    .await
    .map_err(|_| ApiError::new(ErrorCode::Internal, "Validation failed unexpectedly."))??;
    Ok((spec, masks))
}

/// The nice value of the threads that shape words and decode uploads at submit
/// (embedded workers run at 10).
const BLOCKING_NICE: i32 = 5;

/// The longest concept, in characters.
pub const MAX_CONCEPT: usize = 100;

/// A concept as stored: trimmed, 1 to 100 characters.
pub(super) fn concept_text(concept: &str) -> Result<String, ApiError> {
    let c = concept.trim();
    if c.is_empty() || c.chars().count() > MAX_CONCEPT {
        return Err(ApiError::field("'concept' must be 1 to 100 characters."));
    }
    Ok(c.to_string())
}
