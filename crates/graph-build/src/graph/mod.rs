//! Graph construction (SPEC section 3). All positions are local-frame f32 metres.

pub mod dilate;
pub mod lanes;
