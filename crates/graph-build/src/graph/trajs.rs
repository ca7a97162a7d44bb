//! Trajectory nodes (SPEC section 3): steps t = 3, 6, ..., 30 of each trajectory actor's re-timed
//! future, with the time feature t/H. They have no edges among themselves.

use super::scene_graph::Trajs;
use crate::scene::FUTURE_STEPS;

/// Every how many steps a trajectory node is taken.
pub const TRAJ_STRIDE_STEPS: usize = 3;

/// Builds the trajectory nodes. `owners` lists, in actor order, each trajectory actor with its
/// re-timed future `q(1..=H)`, local frame, f64 metres.
pub fn build_trajs<'a>(owners: impl Iterator<Item = (usize, &'a [[f64; 2]])>) -> Trajs {
    let mut g = Trajs::default();
    for (actor, q) in owners {
        for t in (TRAJ_STRIDE_STEPS..=FUTURE_STEPS).step_by(TRAJ_STRIDE_STEPS) {
            let p = q[t - 1];
            g.pos.push([p[0] as f32, p[1] as f32]);
            g.t.push(t as f32 / FUTURE_STEPS as f32);
            g.owner.push(actor as i64);
        }
    }
    g
}
