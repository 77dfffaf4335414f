//! The mask as used, for downloads and workers. A built-in shape is drawn from its
//! outline at the size asked (cheap, bounded); an upload is read as binarised at
//! submit (`job_masks`), never decoded again. A row stored before `job_masks` existed
//! has only its upload file: that is binarised once, the first time it is read, and
//! the canvases kept.

use mst_proto::ErrorCode;

use crate::SharedApp;
use crate::api::error::ApiError;
use crate::store::input::MaskRecord;

/// The `size`² canvas of job `id`'s mask as a grey PNG (black object on white).
pub async fn canvas_png(app: &SharedApp, id: &str, size: u32) -> Result<Vec<u8>, ApiError> {
    let (_, input) =
        app.store.job_input(id, &app.policy().mask_sizes()).await?.ok_or_else(|| ApiError::not_found("job"))?;
    let sizes = match input.mask {
        MaskRecord::Shape { name } => {
            served_at(&app.policy().mask_sizes(), size)?;
            let engine = app.engine.clone();
            return blocking(move || engine.shape_png(&name, size)).await;
        }
        MaskRecord::Upload { sizes, .. } => {
            served_at(&sizes, size)?;
            sizes
        }
    };
    if let Some(png) = app.store.stored_mask(id, size).await? {
        return Ok(png);
    }
    // A row from before `job_masks`: binarise its upload this once.
    let bytes = std::fs::read(app.cfg.data.join("uploads").join(id)).map_err(|_| ApiError::not_found("mask"))?;
    let engine = app.engine.clone();
    let masks = blocking(move || engine.prepare_upload(&bytes, &sizes)).await?.canvases;
    app.store.store_masks(id, &masks).await?;
    masks.into_iter().find(|(s, _)| *s == size).map(|(_, png)| png).ok_or_else(|| ApiError::not_found("mask"))
}

/// Only the levels' canvases are served: a built-in shape could be drawn at any
/// size, but a client must not make the server draw (and allocate) one at 2³¹.
fn served_at(sizes: &[u32], size: u32) -> Result<(), ApiError> {
    if sizes.contains(&size) {
        return Ok(());
    }
    Err(ApiError::new(ErrorCode::NotFound, format!("This job's mask is served at {sizes:?} pixels, not at {size}.")))
}

async fn blocking<T: Send + 'static>(f: impl FnOnce() -> Result<T, ApiError> + Send + 'static) -> Result<T, ApiError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|_| ApiError::new(ErrorCode::Internal, "Drawing the mask failed unexpectedly."))?
}
