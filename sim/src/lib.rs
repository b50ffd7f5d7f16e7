//! # xmmm-sim — rapier2d worlds for XMMM agents
