//! # xmmm-models — the candle networks of the hybrid planes
//!
//! The association encoder f_enc (S4 H2.1) and the query encoder (H2.2) of the Neural
//! Association Index, and their online contrastive training.
//!
//! - [`AssociationEncoder`] is the trainable pair of towers (candle, CPU): the association
//!   tower maps (anchor state, motor action, emotion vector, AS) to a unit vector of width
//!   [`EncoderConfig::dim`] (default 64); the query tower maps what a contextual query has (the
//!   anchor state, and the prime drive when the query is directed) into the same space.
//!   Weights initialise deterministically from [`EncoderConfig::seed`] and save/load as
//!   safetensors (file or bytes; the configuration travels in the safetensors metadata).
//! - [`FrozenEncoder`] is a plain-Rust copy of the weights for the loop's own thread: one query
//!   costs a few microseconds and no candle call; it is `Send + Sync` and immutable.
//! - [`Corpus`] is an owned copy of the association columns the training needs, and
//!   [`AssociationEncoder::train`] runs InfoNCE over pairs mined from it (see [`train`]).
//!
//! - [`attention::DeviceKeys`] is the Neural Gut-Feel Aggregator's gated attention pass as
//!   candle tensor operations, on the CPU or (with the `cuda` feature) a CUDA device.
//!
//! This crate knows nothing of the core's types (it takes plain slices); the planes crate
//! builds a [`Corpus`] from the read-only database view.

pub mod attention;
pub mod train;

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

pub use train::{Corpus, TrainConfig, TrainReport};

/// Errors of the models crate.
#[derive(Debug, Error)]
pub enum ModelError {
    /// A candle operation failed.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// Reading or writing safetensors failed.
    #[error("safetensors: {0}")]
    Safetensors(String),
    /// A weights file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The IO error.
        source: std::io::Error,
    },
    /// A weight is missing from a checkpoint.
    #[error("weights: tensor `{0}` missing")]
    MissingTensor(String),
    /// Something has the wrong shape (a weight in a checkpoint, an input row, a configuration).
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// What was checked.
        what: String,
        /// The expected size or shape.
        expected: String,
        /// What was found.
        got: String,
    },
    /// The configuration stored with the weights is missing or unreadable.
    #[error("weights: configuration `{key}` missing or invalid ({value:?})")]
    BadConfig {
        /// The metadata key.
        key: String,
        /// Its value, if present.
        value: Option<String>,
    },
}

fn shape_err(what: &str, expected: impl ToString, got: impl ToString) -> ModelError {
    ModelError::Shape {
        what: what.to_string(),
        expected: expected.to_string(),
        got: got.to_string(),
    }
}

/// Shape of the encoder networks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderConfig {
    /// Width of the anchor state `[√λ_S·Ŝ, √λ_D·D̂]`.
    pub anchor_width: usize,
    /// Width of an association's emotion vector.
    pub emotion_width: usize,
    /// Motor-action vocabulary (action ids are `0..actions`).
    pub actions: usize,
    /// Prime-drive vocabulary (ids `0..prime_drives`; one more row embeds "undirected").
    pub prime_drives: usize,
    /// Embedding width d.
    pub dim: usize,
    /// Hidden width of each tower.
    pub hidden: usize,
    /// Width of the action and prime-drive embeddings.
    pub token_embed: usize,
    /// Seed of the initial weights.
    pub seed: u64,
}

impl EncoderConfig {
    /// Defaults (d = 64, hidden 128, token embeddings of 8, 32 actions, 32 prime drives, seed 0)
    /// for anchors and emotion vectors of these widths.
    pub fn new(anchor_width: usize, emotion_width: usize) -> Self {
        Self {
            anchor_width,
            emotion_width,
            actions: 32,
            prime_drives: 32,
            dim: 64,
            hidden: 128,
            token_embed: 8,
            seed: 0,
        }
    }

    fn association_input(&self) -> usize {
        self.anchor_width + self.token_embed + self.emotion_width + 1
    }

    fn query_input(&self) -> usize {
        self.anchor_width + self.token_embed
    }

    fn to_metadata(self) -> HashMap<String, String> {
        [
            ("anchor_width", self.anchor_width as u64),
            ("emotion_width", self.emotion_width as u64),
            ("actions", self.actions as u64),
            ("prime_drives", self.prime_drives as u64),
            ("dim", self.dim as u64),
            ("hidden", self.hidden as u64),
            ("token_embed", self.token_embed as u64),
            ("seed", self.seed),
        ]
        .into_iter()
        .map(|(k, v)| (format!("xmmm.encoder.{k}"), v.to_string()))
        .collect()
    }

    fn from_metadata(m: &HashMap<String, String>) -> Result<Self, ModelError> {
        let get = |k: &str| -> Result<u64, ModelError> {
            let key = format!("xmmm.encoder.{k}");
            let v = m.get(&key);
            v.and_then(|s| s.parse().ok())
                .ok_or(ModelError::BadConfig { key, value: v.cloned() })
        };
        Ok(Self {
            anchor_width: get("anchor_width")? as usize,
            emotion_width: get("emotion_width")? as usize,
            actions: get("actions")? as usize,
            prime_drives: get("prime_drives")? as usize,
            dim: get("dim")? as usize,
            hidden: get("hidden")? as usize,
            token_embed: get("token_embed")? as usize,
            seed: get("seed")?,
        })
    }
}

/// One association's inputs to f_enc (S4 H2.1).
#[derive(Debug, Clone, Copy)]
pub struct AssociationInput<'a> {
    /// The anchor state.
    pub anchor: &'a [f32],
    /// The motor action id.
    pub action: u8,
    /// The emotion vector.
    pub emotions: &'a [f32],
    /// The stored autonomic stress AS_j.
    pub autonomic: f32,
}

/// One query's inputs to the query encoder (S4 H2.2).
#[derive(Debug, Clone, Copy)]
pub struct QueryInput<'a> {
    /// The current anchor state.
    pub anchor: &'a [f32],
    /// The prime drive of a directed query (`None`: undirected).
    pub prime_drive: Option<u8>,
}

/// Weight names, in a fixed order.
const NAMES: [&str; 10] = [
    "assoc.action_embed",
    "assoc.w1",
    "assoc.b1",
    "assoc.w2",
    "assoc.b2",
    "query.drive_embed",
    "query.w1",
    "query.b1",
    "query.w2",
    "query.b2",
];

fn shapes(c: &EncoderConfig) -> [Vec<usize>; 10] {
    [
        vec![c.actions, c.token_embed],
        vec![c.association_input(), c.hidden],
        vec![c.hidden],
        vec![c.hidden, c.dim],
        vec![c.dim],
        vec![c.prime_drives + 1, c.token_embed],
        vec![c.query_input(), c.hidden],
        vec![c.hidden],
        vec![c.hidden, c.dim],
        vec![c.dim],
    ]
}

/// The trainable encoders (candle, CPU): f_enc and the query encoder, two MLP towers
/// (input → hidden, ReLU → d, L2-normalised) with learned action and prime-drive embeddings.
pub struct AssociationEncoder {
    config: EncoderConfig,
    device: Device,
    /// In the order of `NAMES`.
    vars: Vec<Var>,
}

impl std::fmt::Debug for AssociationEncoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AssociationEncoder")
            .field("config", &self.config)
            .finish()
    }
}

impl AssociationEncoder {
    /// Fresh weights from `config.seed` (Xavier-uniform matrices, zero biases, small uniform
    /// embeddings): the same seed gives the same weights.
    pub fn new(config: EncoderConfig) -> Result<Self, ModelError> {
        if config.dim == 0 || config.hidden == 0 || config.anchor_width == 0 || config.actions == 0 {
            return Err(shape_err(
                "encoder configuration",
                "non-zero widths",
                format!("{config:?}"),
            ));
        }
        let device = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut vars = Vec::with_capacity(NAMES.len());
        for (name, shape) in NAMES.iter().zip(shapes(&config)) {
            let n: usize = shape.iter().product();
            let data: Vec<f32> = if name.ends_with("_embed") {
                (0..n).map(|_| rng.random_range(-0.5..0.5)).collect()
            } else if shape.len() == 2 {
                let a = (6.0 / (shape[0] + shape[1]) as f32).sqrt();
                (0..n).map(|_| rng.random_range(-a..a)).collect()
            } else {
                vec![0.0; n]
            };
            vars.push(Var::from_tensor(&Tensor::from_vec(data, shape, &device)?)?);
        }
        Ok(Self { config, device, vars })
    }

    /// The configuration.
    pub fn config(&self) -> &EncoderConfig {
        &self.config
    }

    /// A deep copy (independent weights).
    pub fn try_clone(&self) -> Result<Self, ModelError> {
        let vars = self
            .vars
            .iter()
            .map(|v| Var::from_tensor(&v.as_tensor().copy()?))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            config: self.config,
            device: self.device.clone(),
            vars,
        })
    }

    pub(crate) fn vars(&self) -> &[Var] {
        &self.vars
    }

    pub(crate) fn device(&self) -> &Device {
        &self.device
    }

    fn tower(&self, x: &Tensor, first: usize) -> Result<Tensor, ModelError> {
        let v = |i: usize| self.vars[first + i].as_tensor();
        let h = x.matmul(v(0))?.broadcast_add(v(1))?.relu()?;
        let z = h.matmul(v(2))?.broadcast_add(v(3))?;
        let norm = z.sqr()?.sum_keepdim(1)?.affine(1.0, 1e-12)?.sqrt()?;
        Ok(z.broadcast_div(&norm)?)
    }

    /// f_enc over a batch given as tensors: anchors `n × w`, action ids `n` (u32), emotions
    /// `n × e`, AS `n × 1`. Returns `n × d` unit rows.
    pub(crate) fn forward_associations(
        &self,
        anchors: &Tensor,
        actions: &Tensor,
        emotions: &Tensor,
        autonomic: &Tensor,
    ) -> Result<Tensor, ModelError> {
        let emb = self.vars[0].as_tensor().index_select(actions, 0)?;
        let x = Tensor::cat(&[anchors, &emb, emotions, autonomic], 1)?;
        self.tower(&x, 1)
    }

    /// The query encoder over a batch: anchors `n × w`, prime-drive tokens `n` (u32; the
    /// token `prime_drives` is "undirected"). Returns `n × d` unit rows.
    pub(crate) fn forward_queries(&self, anchors: &Tensor, drives: &Tensor) -> Result<Tensor, ModelError> {
        let emb = self.vars[5].as_tensor().index_select(drives, 0)?;
        let x = Tensor::cat(&[anchors, &emb], 1)?;
        self.tower(&x, 6)
    }

    pub(crate) fn action_token(&self, action: u8) -> Result<u32, ModelError> {
        let a = action as usize;
        if a >= self.config.actions {
            return Err(shape_err("action id", format!("< {}", self.config.actions), a));
        }
        Ok(a as u32)
    }

    pub(crate) fn drive_token(&self, prime_drive: Option<u8>) -> Result<u32, ModelError> {
        match prime_drive {
            None => Ok(self.config.prime_drives as u32),
            Some(p) if (p as usize) < self.config.prime_drives => Ok(u32::from(p)),
            Some(p) => Err(shape_err(
                "prime drive id",
                format!("< {}", self.config.prime_drives),
                p,
            )),
        }
    }

    /// f_enc (H2.1) for every association of `corpus`, in batches: `len × d` row-major.
    pub fn encode_corpus(&self, corpus: &Corpus) -> Result<Vec<f32>, ModelError> {
        self.check_corpus(corpus)?;
        let (w, e) = (corpus.width(), corpus.emotion_width());
        let mut out = Vec::with_capacity(corpus.len() * self.config.dim);
        const BATCH: usize = 8192;
        for start in (0..corpus.len()).step_by(BATCH) {
            let end = (start + BATCH).min(corpus.len());
            let n = end - start;
            let anchors = Tensor::from_slice(&corpus.anchors()[start * w..end * w], (n, w), &self.device)?;
            let acts: Vec<u32> = corpus.actions()[start..end]
                .iter()
                .map(|&a| self.action_token(a))
                .collect::<Result<_, _>>()?;
            let acts = Tensor::from_vec(acts, n, &self.device)?;
            let emotions = Tensor::from_slice(&corpus.emotions()[start * e..end * e], (n, e), &self.device)?;
            let autonomic = Tensor::from_slice(&corpus.autonomic()[start..end], (n, 1), &self.device)?;
            let z = self.forward_associations(&anchors, &acts, &emotions, &autonomic)?;
            out.extend(z.flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(out)
    }

    /// The query encoder (H2.2) for a batch of queries: `len × d` row-major.
    pub fn encode_queries(&self, queries: &[QueryInput<'_>]) -> Result<Vec<f32>, ModelError> {
        let w = self.config.anchor_width;
        let mut anchors = Vec::with_capacity(queries.len() * w);
        let mut drives = Vec::with_capacity(queries.len());
        for q in queries {
            if q.anchor.len() != w {
                return Err(shape_err("query anchor width", w, q.anchor.len()));
            }
            anchors.extend_from_slice(q.anchor);
            drives.push(self.drive_token(q.prime_drive)?);
        }
        let n = queries.len();
        let anchors = Tensor::from_vec(anchors, (n, w), &self.device)?;
        let drives = Tensor::from_vec(drives, n, &self.device)?;
        let z = self.forward_queries(&anchors, &drives)?;
        Ok(z.flatten_all()?.to_vec1::<f32>()?)
    }

    pub(crate) fn check_corpus(&self, corpus: &Corpus) -> Result<(), ModelError> {
        if corpus.width() != self.config.anchor_width {
            return Err(shape_err(
                "corpus anchor width",
                self.config.anchor_width,
                corpus.width(),
            ));
        }
        if corpus.emotion_width() != self.config.emotion_width {
            return Err(shape_err(
                "corpus emotion width",
                self.config.emotion_width,
                corpus.emotion_width(),
            ));
        }
        Ok(())
    }

    /// A plain-Rust copy of the current weights, for inference off candle.
    pub fn freeze(&self) -> Result<FrozenEncoder, ModelError> {
        let mut w = Vec::with_capacity(self.vars.len());
        for v in &self.vars {
            w.push(v.as_tensor().flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(FrozenEncoder { config: self.config, w })
    }

    /// The weights as safetensors bytes (the configuration in the metadata; the metadata's key
    /// order is not fixed, so compare weights through [`Self::freeze`], not bytes).
    pub fn to_bytes(&self) -> Result<Vec<u8>, ModelError> {
        let tensors: Vec<(&str, &Tensor)> = NAMES
            .iter()
            .copied()
            .zip(self.vars.iter().map(|v| v.as_tensor()))
            .collect();
        safetensors::serialize(tensors, Some(self.config.to_metadata()))
            .map_err(|e| ModelError::Safetensors(e.to_string()))
    }

    /// Weights from safetensors bytes written by [`Self::to_bytes`]; every tensor's shape is
    /// checked against the stored configuration.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ModelError> {
        let (_, header) =
            safetensors::SafeTensors::read_metadata(bytes).map_err(|e| ModelError::Safetensors(e.to_string()))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let config = EncoderConfig::from_metadata(&meta)?;
        let device = Device::Cpu;
        let tensors = candle_core::safetensors::load_buffer(bytes, &device)?;
        let mut vars = Vec::with_capacity(NAMES.len());
        for (name, shape) in NAMES.iter().zip(shapes(&config)) {
            let t = tensors
                .get(*name)
                .ok_or_else(|| ModelError::MissingTensor(name.to_string()))?;
            if t.dims() != shape.as_slice() {
                return Err(shape_err(name, format!("{shape:?}"), format!("{:?}", t.dims())));
            }
            vars.push(Var::from_tensor(&t.to_dtype(DType::F32)?)?);
        }
        Ok(Self { config, device, vars })
    }

    /// Save the weights to a safetensors file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ModelError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_bytes()?).map_err(|source| ModelError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Load weights saved by [`Self::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }
}

/// The encoders' weights as plain vectors: inference without candle, for the loop's thread.
/// Two are equal when their configurations and every weight are equal.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenEncoder {
    config: EncoderConfig,
    /// In the order of `NAMES`, row-major.
    w: Vec<Vec<f32>>,
}

impl FrozenEncoder {
    /// The configuration.
    pub fn config(&self) -> &EncoderConfig {
        &self.config
    }

    /// The embedding width d.
    pub fn dim(&self) -> usize {
        self.config.dim
    }

    fn tower(&self, x: &[f32], first: usize, out: &mut Vec<f32>) {
        let (h, d) = (self.config.hidden, self.config.dim);
        let (w1, b1, w2, b2) = (
            &self.w[first],
            &self.w[first + 1],
            &self.w[first + 2],
            &self.w[first + 3],
        );
        let mut hid = b1.clone();
        for (i, &xi) in x.iter().enumerate() {
            if xi != 0.0 {
                for (hj, &wij) in hid.iter_mut().zip(&w1[i * h..(i + 1) * h]) {
                    *hj += xi * wij;
                }
            }
        }
        out.clear();
        out.extend_from_slice(b2);
        for (j, &hj) in hid.iter().enumerate() {
            let hj = hj.max(0.0);
            if hj != 0.0 {
                for (o, &w) in out.iter_mut().zip(&w2[j * d..(j + 1) * d]) {
                    *o += hj * w;
                }
            }
        }
        let norm = (out.iter().map(|v| v * v).sum::<f32>() + 1e-12).sqrt();
        for o in out.iter_mut() {
            *o /= norm;
        }
    }

    /// f_enc (H2.1) of one association into `out` (d unit-norm values).
    pub fn encode_association(&self, a: &AssociationInput<'_>, out: &mut Vec<f32>) -> Result<(), ModelError> {
        let c = &self.config;
        if a.anchor.len() != c.anchor_width || a.emotions.len() != c.emotion_width {
            return Err(shape_err(
                "association input widths",
                format!("{} / {}", c.anchor_width, c.emotion_width),
                format!("{} / {}", a.anchor.len(), a.emotions.len()),
            ));
        }
        let t = a.action as usize;
        if t >= c.actions {
            return Err(shape_err("action id", format!("< {}", c.actions), t));
        }
        let mut x = Vec::with_capacity(c.association_input());
        x.extend_from_slice(a.anchor);
        x.extend_from_slice(&self.w[0][t * c.token_embed..(t + 1) * c.token_embed]);
        x.extend_from_slice(a.emotions);
        x.push(a.autonomic);
        self.tower(&x, 1, out);
        Ok(())
    }

    /// The query encoder (H2.2) of one query into `out` (d unit-norm values).
    pub fn encode_query(&self, q: &QueryInput<'_>, out: &mut Vec<f32>) -> Result<(), ModelError> {
        let c = &self.config;
        if q.anchor.len() != c.anchor_width {
            return Err(shape_err("query anchor width", c.anchor_width, q.anchor.len()));
        }
        let t = match q.prime_drive {
            None => c.prime_drives,
            Some(p) if (p as usize) < c.prime_drives => p as usize,
            Some(p) => return Err(shape_err("prime drive id", format!("< {}", c.prime_drives), p)),
        };
        let mut x = Vec::with_capacity(c.query_input());
        x.extend_from_slice(q.anchor);
        x.extend_from_slice(&self.w[5][t * c.token_embed..(t + 1) * c.token_embed]);
        self.tower(&x, 6, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> EncoderConfig {
        EncoderConfig {
            seed: 5,
            ..EncoderConfig::new(10, 4)
        }
    }

    fn corpus(n: usize, seed: u64) -> Corpus {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut c = Corpus::new(10, 4);
        for j in 0..n {
            let a: Vec<f32> = (0..10).map(|_| rng.random_range(-0.3..0.3)).collect();
            let e: Vec<f32> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
            c.push(
                &a,
                (j % 5) as u8,
                &e,
                rng.random_range(-1.0..1.0),
                0.5,
                (j % 3) as u8,
                j as u64,
            );
        }
        c
    }

    #[test]
    fn shapes_unit_norm_and_frozen_copy_agree() {
        let enc = AssociationEncoder::new(config()).unwrap();
        let c = corpus(20, 1);
        let e = enc.encode_corpus(&c).unwrap();
        assert_eq!(e.len(), 20 * 64);
        let frozen = enc.freeze().unwrap();
        let mut row = Vec::new();
        for j in 0..20 {
            let r = &e[j * 64..(j + 1) * 64];
            let n: f32 = r.iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-4, "unit norm, got {n}");
            frozen.encode_association(&c.input(j), &mut row).unwrap();
            let err = row.iter().zip(r).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            assert!(err < 1e-4, "frozen association encoder differs by {err}");
        }
        let qs: Vec<QueryInput> = (0..3)
            .map(|j| QueryInput {
                anchor: c.anchor(j),
                prime_drive: if j == 0 { None } else { Some(j as u8) },
            })
            .collect();
        let q = enc.encode_queries(&qs).unwrap();
        assert_eq!(q.len(), 3 * 64);
        for (j, qi) in qs.iter().enumerate() {
            frozen.encode_query(qi, &mut row).unwrap();
            let err = row
                .iter()
                .zip(&q[j * 64..(j + 1) * 64])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            assert!(err < 1e-4, "frozen query encoder differs by {err}");
        }
        assert!(matches!(
            frozen.encode_query(
                &QueryInput {
                    anchor: &[0.0; 3],
                    prime_drive: None
                },
                &mut row
            ),
            Err(ModelError::Shape { .. })
        ));
    }

    #[test]
    fn the_same_seed_gives_the_same_weights() {
        let a = AssociationEncoder::new(config()).unwrap().freeze().unwrap();
        let b = AssociationEncoder::new(config()).unwrap().freeze().unwrap();
        let c = AssociationEncoder::new(EncoderConfig { seed: 6, ..config() })
            .unwrap()
            .freeze()
            .unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn save_and_load_round_trip() {
        let enc = AssociationEncoder::new(config()).unwrap();
        let dir = std::env::temp_dir().join(format!("xmmm-models-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("enc.safetensors");
        enc.save(&path).unwrap();
        let back = AssociationEncoder::load(&path).unwrap();
        assert_eq!(back.config(), enc.config());
        let c = corpus(7, 2);
        assert_eq!(back.encode_corpus(&c).unwrap(), enc.encode_corpus(&c).unwrap());
        assert_eq!(back.freeze().unwrap(), enc.freeze().unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
        // A truncated or foreign buffer is a typed error, not a panic.
        let bytes = enc.to_bytes().unwrap();
        assert!(AssociationEncoder::from_bytes(&bytes[..bytes.len() / 2]).is_err());
        assert!(AssociationEncoder::from_bytes(b"not safetensors").is_err());
        assert!(AssociationEncoder::load(dir.join("missing")).is_err());
    }
}
