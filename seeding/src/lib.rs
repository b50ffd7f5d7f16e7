//! # xmmm-seeding — the Foundation Model Seeding Interface (S4 Plane 4)
//!
//! Turns (context, action, outcome) triples from a foundation model into low-weight seed
//! associations (H2.7–H2.8) that the core decides to admit.
