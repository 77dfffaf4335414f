//! The API's error code for each reason the engine refuses an input: one table, used
//! by the server when it checks a job at submit time and by a worker when a task's
//! input does not run where it landed, so both say the same thing.

use mst_proto::ErrorCode;

use crate::input::InputError;
use crate::mask::MaskError;
use crate::text::TextError;

/// The code for a word that cannot be typeset.
pub fn text_code(e: &TextError) -> ErrorCode {
    match e {
        TextError::Empty => ErrorCode::WordEmpty,
        TextError::TooLong { .. } => ErrorCode::WordTooLong,
        TextError::Uncovered { .. } => ErrorCode::UncoveredCharacter,
        TextError::Font { .. } => ErrorCode::UnknownFont,
        TextError::Invisible { .. } | TextError::NothingToDraw => ErrorCode::InvalidWord,
    }
}

/// The code for a mask that cannot be loaded.
pub fn mask_code(e: &MaskError) -> ErrorCode {
    match e {
        MaskError::NotAnImage { .. } | MaskError::Io { .. } => ErrorCode::MaskNotImage,
        MaskError::Empty => ErrorCode::MaskEmpty,
        MaskError::TooSmall { .. } => ErrorCode::MaskTooSmall,
        MaskError::TooLarge { .. } => ErrorCode::MaskTooLarge,
        MaskError::UnknownShape { .. } | MaskError::UnknownConcept { .. } => ErrorCode::UnknownShape,
        // The service's own mismatch (a level's size the mask was not stored at).
        MaskError::NotStored { .. } => ErrorCode::Internal,
    }
}

/// The code for an input that cannot run.
pub fn input_code(e: &InputError) -> ErrorCode {
    match e {
        InputError::Script(_) => ErrorCode::InvalidField,
        InputError::Text(t) => text_code(t),
        InputError::Mask(m) => mask_code(m),
    }
}
