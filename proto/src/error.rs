//! The error body: `{ "error": { "code": "...", "message": "..." } }`.
//!
//! `code` is for programs (stable, snake_case); `message` is one sentence for people.

use serde::{Deserialize, Serialize};

/// Every machine-readable error the API returns. Stable within `/v1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The body is not valid JSON (syntax).
    InvalidJson,
    /// The JSON is well formed but a field is missing, of the wrong type or out of range.
    InvalidField,
    /// A multipart body is malformed or lacks a required part.
    InvalidMultipart,
    /// The query string is malformed.
    InvalidQuery,
    /// An id in the path is not a well-formed id.
    InvalidId,
    /// A pagination cursor is not one this server issued.
    InvalidCursor,
    /// The word is empty.
    WordEmpty,
    /// The word has more characters than the engine allows.
    WordTooLong,
    /// No installed font covers one of the word's characters.
    UncoveredCharacter,
    /// The word carries control or format characters (other than ZWJ/ZWNJ: the message
    /// names their code points), or has nothing to draw.
    InvalidWord,
    /// No built-in shape has that name.
    UnknownShape,
    /// No installed font has that name.
    UnknownFont,
    /// `top` (N) is larger than `candidates` (K): there are not N candidates to keep.
    TopExceedsCandidates,
    /// Neither a built-in shape nor an uploaded mask was given (or both were).
    MaskMissing,
    /// The mask has no object pixels.
    MaskEmpty,
    /// The mask's object is too small to fill.
    MaskTooSmall,
    /// The mask image is larger than the limit.
    MaskTooLarge,
    /// The uploaded mask is not a PNG, JPEG or WebP image.
    MaskNotImage,
    /// The body (or one upload) is larger than the limit.
    PayloadTooLarge,
    /// The body's content type is not one this endpoint accepts.
    UnsupportedMediaType,
    /// The body did not arrive in full within the server's deadline.
    RequestTimeout,
    /// No API key, or one this server does not know.
    Unauthorized,
    /// The key is valid but its role may not do this.
    Forbidden,
    /// No such resource (or it belongs to someone else).
    NotFound,
    /// The method is not allowed on this path.
    MethodNotAllowed,
    /// The Idempotency-Key was already used for a different request.
    IdempotencyConflict,
    /// A user with that name exists already.
    NameTaken,
    /// The job is already finished and cannot be cancelled.
    JobFinished,
    /// The result or candidate is not ready yet.
    NotReady,
    /// A worker's lease is no longer current: its result is ignored.
    StaleLease,
    /// Too many jobs in flight for this user: retry later.
    TooManyRequests,
    /// The server is shutting down or not ready.
    Unavailable,
    /// A bug on our side: the message says what failed.
    Internal,
}

impl ErrorCode {
    /// The HTTP status this code is sent with.
    pub fn status(self) -> u16 {
        use ErrorCode::*;
        match self {
            InvalidJson | InvalidMultipart | InvalidQuery | InvalidId | InvalidCursor | MaskMissing => 400,
            InvalidField | WordEmpty | WordTooLong | UncoveredCharacter | InvalidWord | UnknownShape | UnknownFont
            | MaskEmpty | MaskTooSmall | MaskTooLarge | MaskNotImage => 422,
            TopExceedsCandidates => 422,
            Unauthorized => 401,
            Forbidden => 403,
            NotFound => 404,
            MethodNotAllowed => 405,
            IdempotencyConflict | NameTaken | JobFinished | NotReady | StaleLease => 409,
            RequestTimeout => 408,
            PayloadTooLarge => 413,
            UnsupportedMediaType => 415,
            TooManyRequests => 429,
            Internal => 500,
            Unavailable => 503,
        }
    }
}

/// The inner error object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ErrorDetail {
    pub code: ErrorCode,
    /// One sentence a person understands.
    pub message: String,
}

/// The body of every error response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ErrorBody {
    pub error: ErrorDetail,
}

impl ErrorBody {
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Self { error: ErrorDetail { code, message: message.into() } }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_body_has_the_documented_shape() {
        let b = ErrorBody::new(ErrorCode::UnknownShape, "No built-in shape is named 'sharkk'.");
        let v = serde_json::to_value(&b).unwrap();
        assert_eq!(v["error"]["code"], "unknown_shape");
        assert_eq!(v["error"]["message"], "No built-in shape is named 'sharkk'.");
        assert_eq!(serde_json::from_value::<ErrorBody>(v).unwrap(), b);
    }

    #[test]
    fn client_errors_are_4xx() {
        use ErrorCode::*;
        for c in [
            InvalidJson,
            InvalidField,
            WordTooLong,
            UnknownShape,
            MaskEmpty,
            PayloadTooLarge,
            Unauthorized,
            NotFound,
            StaleLease,
            TooManyRequests,
        ] {
            assert!((400..500).contains(&c.status()), "{c:?}");
        }
        assert_eq!(Internal.status(), 500);
    }
}
