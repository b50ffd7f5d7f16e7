//! Encoders: what the NAI indexes for each association.
//!
//! This version has only the untrained encoder, the anchor itself: its inner product with
//! the query anchor *is* the core's similarity (S0 Eq. 16 before clipping), so retrieval
//! quality is measured apart from encoder quality. A trained encoder (candle, an embedding
//! learned from the database so that the index's neighbours track IF · sim) is later work.

/// Maps an anchor to the vector the index stores and searches with.
pub trait Encoder {
    /// Width of the encoded vector for anchors of width `anchor_width`.
    fn dim(&self, anchor_width: usize) -> usize;

    /// Encode `anchor` into `out` (cleared first).
    fn encode(&self, anchor: &[f32], out: &mut Vec<f32>);
}

/// The untrained encoder: the anchor `[√λ_S·Ŝ, √λ_D·D̂]` unchanged.
#[derive(Debug, Clone, Copy, Default)]
pub struct AnchorEncoder;

impl Encoder for AnchorEncoder {
    fn dim(&self, anchor_width: usize) -> usize {
        anchor_width
    }

    fn encode(&self, anchor: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(anchor);
    }
}
