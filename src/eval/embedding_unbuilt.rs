//! Sentence embeddings in a build without the `onnx` feature: no embedder can be loaded
//! (MiniLM runs on ONNX Runtime), so `eval --symbol-sim auto` scores symbols by char-set
//! Jaccard and `--symbol-sim minilm` is refused with the reason.

#[derive(Debug, thiserror::Error)]
pub enum EmbeddingError {
    #[error("MiniLM embeddings need the `onnx` feature, which this signnav was built without")]
    NotBuilt,
}

/// No embedder exists without `onnx`: a type with no values.
pub enum SentenceEmbedder {}

impl SentenceEmbedder {
    pub fn load_from_models_dir() -> Result<SentenceEmbedder, EmbeddingError> {
        Err(EmbeddingError::NotBuilt)
    }

    pub fn similarity(&mut self, _: &str, _: &str) -> Result<f64, EmbeddingError> {
        match *self {}
    }
}
