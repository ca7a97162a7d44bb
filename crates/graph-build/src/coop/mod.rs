//! Simulated cooperative information (SPEC section 2): who transmits what ([`sample`]), the beta
//! re-timing of their futures ([`retime`]) and the 2 m resampling of paths ([`path`]); or given
//! as transmitted messages ([`messages`]).

pub mod messages;
pub mod path;
pub mod retime;
pub mod sample;
pub mod source;
