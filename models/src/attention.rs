//! The NGA's gated attention pass on a candle [`Device`] (S4 Eq. H2.4, Plane 2 on a GPU).
//!
//! The planes crate's CPU kernel (`xmmm_planes::Nga`) streams f16 key columns through a fused
//! loop; this is the same pass as tensor operations, so that it runs wherever candle runs
//! (`Device::Cpu` here, `Device::Cuda` with the crate's `cuda` feature on a machine with
//! CUDA). One call, for a query `q` (the sensory part `√λ_S·Ŝ`), the current IF of every row
//! and its value `v = IF·AS`:
//!
//! ```text
//! c = K·q                                  (rows × 1, the raw sensory inner products)
//! g = 1[c ≥ cut]                           (threshold gate)
//!   | σ(x) · 1[x > cutoff],  x = β·(c/λ − s)   (sigmoid gate)
//! w = g ⊙ IF
//! (Σ w ⊙ v,  Σ w)                          (read back once, after every chunk)
//! ```
//!
//! **Keys stay on the device; IF and values are uploaded per call.** Anchors never change
//! once stored, so the keys are uploaded once. IF decays and is rewritten every cycle, and the
//! core may rewrite an association's stored AS when it merges an experience into it, so both
//! travel with each call (8 bytes a row).
//!
//! **Growth without re-uploads.** The agent stores about one association per cycle. New rows
//! arrive as a small chunk, and chunks merge on the device like a binary counter: while the
//! last chunk is at least as large as the one before it, and the merge stays within
//! `chunk_rows`, the two are concatenated. A row is therefore copied O(log chunk_rows) times
//! in all, and a pass sees at most |A| / chunk_rows + log₂ chunk_rows chunks.

use candle_core::Tensor;
pub use candle_core::{DType, Device};

use crate::ModelError;

/// The gate on the raw sensory inner product `c` (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttentionGate {
    /// `1[c ≥ cut]`, `cut = s·λ_S`: the serial S-match.
    Threshold {
        /// The threshold on the raw inner product.
        cut: f32,
    },
    /// `σ(x)·1[x > cutoff]`, `x = sharpness·(c·inv_lambda − threshold)`.
    Sigmoid {
        /// β, per unit of cosine similarity.
        sharpness: f32,
        /// 1/λ_S: turns the raw inner product into the cosine.
        inv_lambda: f32,
        /// The S-match threshold s.
        threshold: f32,
        /// Logits at or below this get no weight (compact support).
        cutoff: f32,
    },
}

/// Keys (rows × width, in `dtype`) on a device, in chunks.
#[derive(Debug, Clone)]
pub struct DeviceKeys {
    device: Device,
    dtype: DType,
    width: usize,
    chunk_rows: usize,
    /// (keys, rows), in row order.
    chunks: Vec<(Tensor, usize)>,
    rows: usize,
}

impl DeviceKeys {
    /// Empty keys of `width` columns on `device`, stored as `dtype` (F32, or F16/BF16 to halve
    /// the bytes a pass reads), merged into chunks of at most `chunk_rows` rows.
    pub fn new(device: Device, dtype: DType, width: usize, chunk_rows: usize) -> Self {
        Self {
            device,
            dtype,
            width,
            chunk_rows: chunk_rows.max(1),
            chunks: Vec::new(),
            rows: 0,
        }
    }

    /// The device.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Columns per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows held.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Chunks held (for tests and reports).
    pub fn chunks(&self) -> usize {
        self.chunks.len()
    }

    /// Bytes of keys on the device.
    pub fn bytes(&self) -> usize {
        self.rows * self.width * self.dtype.size_in_bytes()
    }

    /// Append `rows` rows, `keys` row-major (`rows × width`).
    pub fn push(&mut self, keys: &[f32], rows: usize) -> Result<(), ModelError> {
        if keys.len() != rows * self.width || self.width == 0 {
            return Err(ModelError::Shape {
                what: "device keys".into(),
                expected: format!("{rows} × {} values", self.width),
                got: keys.len().to_string(),
            });
        }
        for k in keys.chunks(self.chunk_rows * self.width) {
            let r = k.len() / self.width;
            let kt = Tensor::from_slice(k, (r, self.width), &self.device)?.to_dtype(self.dtype)?;
            self.chunks.push((kt, r));
            self.rows += r;
            self.merge()?;
        }
        Ok(())
    }

    /// Concatenate the last two chunks while the last is at least as large as the one before
    /// and the merge fits in `chunk_rows`.
    fn merge(&mut self) -> Result<(), ModelError> {
        while let [.., (_, a), (_, b)] = self.chunks[..]
            && b >= a
            && a + b <= self.chunk_rows
        {
            let (k2, r2) = self.chunks.pop().ok_or_else(|| ModelError::Shape {
                what: "device keys".into(),
                expected: "two chunks".into(),
                got: "fewer".into(),
            })?;
            let last = self.chunks.len() - 1;
            let (k1, r1) = &self.chunks[last];
            let merged = (Tensor::cat(&[k1, &k2], 0)?, r1 + r2);
            self.chunks[last] = merged;
        }
        Ok(())
    }

    /// The two sums `(Σ w·v, Σ w)` over every row for `query` (length `width`), with `impact`
    /// the current IF of each row and `values` its IF·AS (each of length [`Self::rows`]).
    pub fn sums(
        &self,
        query: &[f32],
        impact: &[f32],
        values: &[f32],
        gate: AttentionGate,
    ) -> Result<(f32, f32), ModelError> {
        if query.len() != self.width || impact.len() != self.rows || values.len() != self.rows {
            return Err(ModelError::Shape {
                what: "attention query, IF and values".into(),
                expected: format!("{}, {} and {}", self.width, self.rows, self.rows),
                got: format!("{}, {} and {}", query.len(), impact.len(), values.len()),
            });
        }
        if self.rows == 0 {
            return Ok((0.0, 0.0));
        }
        let q = Tensor::from_slice(query, (self.width, 1), &self.device)?.to_dtype(self.dtype)?;
        let (mut acc, mut weight): (Option<Tensor>, Option<Tensor>) = (None, None);
        let mut start = 0;
        for (keys, rows) in &self.chunks {
            let c = keys.matmul(&q)?.to_dtype(DType::F32)?.squeeze(1)?;
            let g = match gate {
                AttentionGate::Threshold { cut } => c.ge(cut as f64)?.to_dtype(DType::F32)?,
                AttentionGate::Sigmoid {
                    sharpness,
                    inv_lambda,
                    threshold,
                    cutoff,
                } => {
                    let x = c.affine(f64::from(sharpness * inv_lambda), -f64::from(sharpness * threshold))?;
                    let open = x.gt(f64::from(cutoff))?.to_dtype(DType::F32)?;
                    candle_nn::ops::sigmoid(&x)?.mul(&open)?
                }
            };
            let f = Tensor::from_slice(&impact[start..start + rows], *rows, &self.device)?;
            let v = Tensor::from_slice(&values[start..start + rows], *rows, &self.device)?;
            let w = g.mul(&f)?;
            let a = w.mul(&v)?.sum_all()?;
            let s = w.sum_all()?;
            acc = Some(match acc {
                Some(t) => t.add(&a)?,
                None => a,
            });
            weight = Some(match weight {
                Some(t) => t.add(&s)?,
                None => s,
            });
            start += rows;
        }
        let read = |t: Option<Tensor>| -> Result<f32, ModelError> { Ok(t.map_or(Ok(0.0), |t| t.to_scalar::<f32>())?) };
        Ok((read(acc)?, read(weight)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plain loop over the same rows: the reference for the tensor pass.
    fn reference(keys: &[f32], autonomic: &[f32], q: &[f32], impact: &[f32], gate: AttentionGate) -> (f32, f32) {
        let w = q.len();
        let (mut a, mut s) = (0.0f64, 0.0f64);
        for (j, row) in keys.chunks(w).enumerate() {
            let c: f32 = row.iter().zip(q).map(|(x, y)| x * y).sum();
            let g = match gate {
                AttentionGate::Threshold { cut } => f32::from(u8::from(c >= cut)),
                AttentionGate::Sigmoid {
                    sharpness,
                    inv_lambda,
                    threshold,
                    cutoff,
                } => {
                    let x = sharpness * (c * inv_lambda - threshold);
                    if x > cutoff { 1.0 / (1.0 + (-x).exp()) } else { 0.0 }
                }
            };
            let wj = f64::from(g * impact[j]);
            a += wj * f64::from(impact[j] * autonomic[j]);
            s += wj;
        }
        (a as f32, s as f32)
    }

    #[test]
    fn chunks_merge_like_a_binary_counter_and_the_sums_match_a_loop() {
        let (width, n) = (6, 300);
        let mut x = 0.37f32;
        let mut next = || {
            x = (x * 9301.0 + 0.49297).fract();
            x
        };
        let keys: Vec<f32> = (0..n * width).map(|_| next() * 0.5).collect();
        let autonomic: Vec<f32> = (0..n).map(|_| next() * 2.0 - 1.0).collect();
        let impact: Vec<f32> = (0..n).map(|_| next()).collect();
        let values: Vec<f32> = impact.iter().zip(&autonomic).map(|(f, a)| f * a).collect();
        let q: Vec<f32> = (0..width).map(|_| next() * 0.5).collect();
        let mut grown = DeviceKeys::new(Device::Cpu, DType::F32, width, 64);
        for j in 0..n {
            grown.push(&keys[j * width..(j + 1) * width], 1).expect("push");
        }
        let mut whole = DeviceKeys::new(Device::Cpu, DType::F32, width, 64);
        whole.push(&keys, n).expect("push");
        assert_eq!((grown.rows(), whole.rows()), (n, n));
        // 300 = 4 × 64 + 32 + 8 + 4: the counter's chunks, at most |A|/64 + log₂ 64 + 1.
        assert!(grown.chunks() <= n / 64 + 7, "{} chunks", grown.chunks());
        let gates = [
            AttentionGate::Threshold { cut: 0.3 },
            AttentionGate::Sigmoid {
                sharpness: 50.0,
                inv_lambda: 2.0,
                threshold: 0.6,
                cutoff: -20.0,
            },
        ];
        for gate in gates {
            let want = reference(&keys, &autonomic, &q, &impact, gate);
            for got in [
                grown.sums(&q, &impact, &values, gate).expect("sums"),
                whole.sums(&q, &impact, &values, gate).expect("sums"),
            ] {
                assert!(
                    (got.0 - want.0).abs() < 1e-4 && (got.1 - want.1).abs() < 1e-3,
                    "{gate:?}: {got:?} against {want:?}"
                );
            }
            assert!(want.1 > 1.0, "{gate:?}: the test data must open the gate for some rows");
        }
        assert!(grown.sums(&q[..2], &impact, &values, gates[0]).is_err());
        assert!(grown.sums(&q, &impact[1..], &values, gates[0]).is_err());
        assert!(grown.push(&keys[..5], 1).is_err());
    }
}
