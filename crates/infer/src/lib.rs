//! # cooptraj inference engine
//!
//! The exported network on CPU (faer), loading the trainer's `model.safetensors` and
//! `model.json` (SPEC sections 4 and 6). This crate is a placeholder in the workspace until the
//! inference issue lands; it has no API yet.
