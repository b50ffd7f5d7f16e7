//! # xmmm-core — the symbolic Xzistor Mathematical Model of Mind
//!
//! The serial reference implementation of the XMMM as specified in Document S0 of the paper.
//! This crate is the sole authority over every decision an agent makes.

pub mod world;
