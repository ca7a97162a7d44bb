//! [`CoopSource`]: where a scene's cooperative information comes from, simulated from its
//! future or given as transmitted messages.

use super::messages::CoopMessages;
use crate::dataset::Sampling;

/// Where a scene's cooperative information comes from.
#[derive(Debug, Clone)]
pub enum CoopSource {
    /// Simulated from the scene's future under these rules (SPEC section 2).
    Simulated(Sampling),
    /// The messages vehicles transmitted (one scene's; `docs/coop-format.md`).
    Given(CoopMessages),
}
