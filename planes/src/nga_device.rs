//! Plane 2 on a candle device: [`NgaDevice`], the NGA's gated attention pass as tensor
//! operations ([`xmmm_models::attention`]), for a GPU.
//!
//! [`crate::Nga`] is the CPU kernel (f16 key columns, one fused loop). `NgaDevice` computes
//! the same form — `GF = Σ w·IF·AS / (ε + Σ w)`, `w = IF · g(c)` with the threshold or sigmoid
//! gate of [`Gate`] — with candle on any [`Device`]: `Device::Cpu` here (where it is tested
//! against the serial sum and the CPU kernel), `Device::Cuda` when the crate is built with the
//! `cuda` feature on a machine with CUDA ([`NgaDevice::best_available`] picks it, with f16
//! keys). The keys (the anchors' sensory parts) live on the device and grow by chunks; the
//! current IF of every row (lazy decay, S0 Eq. 15) and its value IF·AS are computed on the
//! host and uploaded with each call, 8 bytes a row (the core may rewrite a stored AS when it
//! merges an experience into an association). The softmax gate is the CPU kernel's only.
//!
//! A device error inside [`GutFeel::gut_feel`] returns NaN, which the core discards (the
//! serial sum serves that cycle); [`NgaDevice::last_error`] keeps the message.

use thiserror::Error;
use xmmm_core::association::{AssociationDb, AssociationId};
use xmmm_core::seams::{AssociationView, GutFeel, gut_feel_from_sums};
use xmmm_models::ModelError;
use xmmm_models::attention::{AttentionGate, DType, Device, DeviceKeys};

use crate::nga::{CUTOFF, Gate, NgaConfig};

/// Why an [`NgaDevice`] cannot be built.
#[derive(Debug, Error)]
pub enum NgaDeviceError {
    /// The gate has no tensor form here.
    #[error("the device NGA supports the threshold and sigmoid gates, not {0:?}")]
    Gate(Gate),
    /// The device failed.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Rows per device chunk.
const CHUNK_ROWS: usize = 1 << 16;

/// The NGA on a candle device (see the module doc).
#[derive(Debug)]
pub struct NgaDevice {
    config: NgaConfig,
    device: Device,
    dtype: DType,
    keys: Option<DeviceKeys>,
    /// The first and the last synced row's sensory parts (to detect a different database).
    first: Vec<f32>,
    last: Vec<f32>,
    impact: Vec<f32>,
    values: Vec<f32>,
    last_error: Option<String>,
}

impl NgaDevice {
    /// An NGA on `device` with keys stored as `dtype` (F32; F16 or BF16 halve what a pass
    /// reads). Fails for the softmax gate.
    pub fn new(config: NgaConfig, device: Device, dtype: DType) -> Result<Self, NgaDeviceError> {
        if matches!(config.gate, Gate::Softmax { .. }) {
            return Err(NgaDeviceError::Gate(config.gate));
        }
        Ok(Self {
            config,
            device,
            dtype,
            keys: None,
            first: Vec::new(),
            last: Vec::new(),
            impact: Vec::new(),
            values: Vec::new(),
            last_error: None,
        })
    }

    /// On the first CUDA device with f16 keys when this build has the `cuda` feature and a
    /// device answers, else on the CPU with f32 keys.
    pub fn best_available(config: NgaConfig) -> Result<Self, NgaDeviceError> {
        let device = Device::cuda_if_available(0).map_err(ModelError::from)?;
        let dtype = if device.is_cuda() { DType::F16 } else { DType::F32 };
        Self::new(config, device, dtype)
    }

    /// The device.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Rows held on the device.
    pub fn len(&self) -> usize {
        self.keys.as_ref().map_or(0, DeviceKeys::rows)
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes of keys on the device.
    pub fn device_bytes(&self) -> usize {
        self.keys.as_ref().map_or(0, DeviceKeys::bytes)
    }

    /// The last device error met by [`GutFeel::gut_feel`], if any.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// Bring the device keys up to date with `db` (append-only; another database is re-keyed).
    pub fn sync(&mut self, db: &AssociationDb) -> Result<(), ModelError> {
        let (w, ws) = (db.width(), db.sensory_width());
        let have = self.len();
        let row = |j: usize| &db.anchors()[j * w..j * w + ws];
        let stale = self.keys.as_ref().is_some_and(|k| k.width() != ws)
            || have > db.len()
            || (have > 0 && (self.first[..] != *row(0) || self.last[..] != *row(have - 1)));
        if stale || self.keys.is_none() {
            self.keys = Some(DeviceKeys::new(self.device.clone(), self.dtype, ws, CHUNK_ROWS));
            self.first.clear();
        }
        let Some(keys) = self.keys.as_mut() else {
            return Ok(());
        };
        let have = keys.rows();
        if have == db.len() {
            return Ok(());
        }
        if have == 0 {
            self.first.extend_from_slice(&db.anchors()[..ws]);
        }
        let rows: Vec<f32> = db.anchors()[have * w..]
            .chunks_exact(w)
            .flat_map(|row| row[..ws].iter().copied())
            .collect();
        keys.push(&rows, db.len() - have)?;
        self.last.clear();
        self.last.extend_from_slice(row(db.len() - 1));
        Ok(())
    }

    fn try_gut_feel(
        &mut self,
        view: &AssociationView<'_>,
        sensory_query: &[f32],
        threshold: f32,
    ) -> Result<f32, ModelError> {
        let db = view.db();
        self.sync(db)?;
        let Some(keys) = self.keys.as_ref() else {
            return Ok(0.0);
        };
        let lambda = db.sensory_weight().max(1e-12);
        self.impact.clear();
        self.impact
            .extend((0..db.len()).map(|j| view.impact(AssociationId(j as u32))));
        self.values.clear();
        self.values
            .extend(self.impact.iter().zip(db.autonomic_raw()).map(|(f, a)| f * a));
        let (gate, sink) = match self.config.gate {
            Gate::Threshold => (
                AttentionGate::Threshold {
                    cut: threshold * lambda,
                },
                0.0,
            ),
            Gate::Sigmoid { sharpness, sink } => (
                AttentionGate::Sigmoid {
                    sharpness,
                    inv_lambda: 1.0 / lambda,
                    threshold,
                    cutoff: CUTOFF,
                },
                sink,
            ),
            Gate::Softmax { .. } => unreachable!("refused by NgaDevice::new"),
        };
        let (acc, weight) = keys.sums(sensory_query, &self.impact, &self.values, gate)?;
        let weight = weight + if weight > 0.0 { sink } else { 0.0 };
        Ok(gut_feel_from_sums(acc, weight))
    }
}

impl GutFeel for NgaDevice {
    fn gut_feel(&mut self, view: &AssociationView<'_>, sensory_query: &[f32], threshold: f32) -> f32 {
        match self.try_gut_feel(view, sensory_query, threshold) {
            Ok(gf) => gf,
            Err(e) => {
                self.last_error = Some(e.to_string());
                f32::NAN
            }
        }
    }

    fn name(&self) -> &'static str {
        "nga-device"
    }
}
