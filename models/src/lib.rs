//! # xmmm-models — the candle networks of the hybrid planes
//!
//! The association encoder f_enc (S4 H2.1) and the query encoder (H2.2) of the Neural
//! Association Index, and their online contrastive training.
