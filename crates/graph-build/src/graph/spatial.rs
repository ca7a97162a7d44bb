//! Radius queries over 2-D points for the fusion edges (SPEC section 3).
//!
//! Three interchangeable indexes answer "which indexed points lie within `r` of `q`": brute force,
//! a uniform grid, and parry's BVH. They return exactly the same sets, because each one only
//! proposes candidates (padded by [`CANDIDATE_PAD_M`]) and the same exact test decides:
//! [`offset`]`(point, q).2 <= r` in f32. `benches/spatial.rs` compares them on real scenes;
//! `BENCHMARKS.md` records which one each fusion edge kind uses.

use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Vector;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};

/// Extra margin on candidate searches, metres: covers f32 rounding in the exact test, so an
/// index never misses a point that the exact test accepts.
pub const CANDIDATE_PAD_M: f32 = 0.01;

/// `(dx, dy, dist)` from `source` to `target` in f32: `(dx, dy) = target - source`, `dist =
/// sqrt(dx^2 + dy^2)`. This is both the exact radius test and the edge feature.
#[inline]
pub fn offset(source: [f32; 2], target: [f32; 2]) -> (f32, f32, f32) {
    let (dx, dy) = (target[0] - source[0], target[1] - source[1]);
    (dx, dy, (dx * dx + dy * dy).sqrt())
}

/// The kinds of index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Test every point.
    BruteForce,
    /// A uniform grid with square cells (cell size given at build).
    Grid,
    /// parry's bounding-volume hierarchy over the points.
    Bvh,
}

/// A uniform grid: points bucketed by cell in CSR form (cells row-major, points ascending).
#[derive(Clone, Debug)]
struct Grid {
    min: [f32; 2],
    inv_cell_m: f32,
    dims: [usize; 2],
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn new(points: &[[f32; 2]], cell_m: f32) -> Self {
        let (mut min, mut max) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in points {
            for k in 0..2 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        if points.is_empty() {
            (min, max) = ([0.0; 2], [0.0; 2]);
        }
        // At most 1024 cells along an axis, whatever the spread of the points.
        let extent = (max[0] - min[0]).max(max[1] - min[1]);
        let cell_m = cell_m.max(extent / 1024.0);
        let dims = [0, 1].map(|k| ((max[k] - min[k]) / cell_m) as usize + 1);
        let mut grid = Grid {
            min,
            inv_cell_m: 1.0 / cell_m,
            dims,
            offsets: vec![0; dims[0] * dims[1] + 1],
            items: vec![0; points.len()],
        };
        let cells: Vec<usize> = points.iter().map(|&p| grid.cell_of(p)).collect();
        for &c in &cells {
            grid.offsets[c + 1] += 1;
        }
        for c in 0..dims[0] * dims[1] {
            grid.offsets[c + 1] += grid.offsets[c];
        }
        let mut fill = grid.offsets.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    /// Cell coordinate along axis `k`, clamped to the grid. (Truncation after clamping at 0 is
    /// the floor; it avoids a libm `floorf` call on targets without SSE4.1.)
    #[inline]
    fn coord(&self, k: usize, x: f32) -> usize {
        let c = ((x - self.min[k]) * self.inv_cell_m).max(0.0) as usize;
        c.min(self.dims[k] - 1)
    }

    #[inline]
    fn cell_of(&self, p: [f32; 2]) -> usize {
        self.coord(1, p[1]) * self.dims[0] + self.coord(0, p[0])
    }

    fn candidates(&self, q: [f32; 2], reach: f32, mut visit: impl FnMut(u32)) {
        let lo = [0, 1].map(|k| self.coord(k, q[k] - reach));
        let hi = [0, 1].map(|k| self.coord(k, q[k] + reach));
        for y in lo[1]..=hi[1] {
            let row = y * self.dims[0];
            let (a, b) = (self.offsets[row + lo[0]], self.offsets[row + hi[0] + 1]);
            for &i in &self.items[a as usize..b as usize] {
                visit(i);
            }
        }
    }
}

#[derive(Clone)]
enum Index {
    BruteForce,
    Grid(Grid),
    Bvh(Bvh),
}

/// Points with an index for radius queries.
#[derive(Clone)]
pub struct PointIndex<'a> {
    points: &'a [[f32; 2]],
    index: Index,
}

impl<'a> PointIndex<'a> {
    /// Indexes `points` (metres). `cell_m` is the grid cell size and is used only by
    /// [`Method::Grid`]; the query radius is a good choice. Precondition: finite points,
    /// `cell_m > 0`.
    pub fn new(points: &'a [[f32; 2]], method: Method, cell_m: f32) -> Self {
        let index = match method {
            Method::BruteForce => Index::BruteForce,
            Method::Grid => Index::Grid(Grid::new(points, cell_m)),
            Method::Bvh => {
                let leaves: Vec<Aabb> = points
                    .iter()
                    .map(|p| {
                        let v = Vector::new(p[0] as f64, p[1] as f64);
                        Aabb::new(v, v)
                    })
                    .collect();
                Index::Bvh(Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves))
            }
        };
        PointIndex { points, index }
    }

    /// The indexed points.
    pub fn points(&self) -> &'a [[f32; 2]] {
        self.points
    }

    /// Appends to `out` the indices `i` with `offset(points[i], q).2 <= r` (the indexed point is
    /// the source), in ascending order. Precondition: `r >= 0`, finite `q`.
    pub fn within(&self, q: [f32; 2], r: f32, out: &mut Vec<u32>) {
        let start = out.len();
        let points = self.points;
        let test = |i: u32| {
            if offset(points[i as usize], q).2 <= r {
                out.push(i);
            }
        };
        let reach = r + CANDIDATE_PAD_M;
        match &self.index {
            Index::BruteForce => (0..points.len() as u32).for_each(test),
            Index::Grid(grid) => grid.candidates(q, reach, test),
            Index::Bvh(bvh) => {
                let (x, y, d) = (q[0] as f64, q[1] as f64, reach as f64);
                let query = Aabb::new(Vector::new(x - d, y - d), Vector::new(x + d, y + d));
                bvh.intersect_aabb(&query).for_each(test);
            }
        }
        if !matches!(self.index, Index::BruteForce) {
            out[start..].sort_unstable();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_radius_is_inclusive() {
        let pts = [
            [0.0, 0.0],
            [3.0, 4.0],
            [3.0, 4.1],
            [-7.0, 0.0],
            [100.0, 100.0],
        ];
        for method in [Method::BruteForce, Method::Grid, Method::Bvh] {
            let idx = PointIndex::new(&pts, method, 7.0);
            let mut out = Vec::new();
            idx.within([0.0, 0.0], 5.0, &mut out);
            assert_eq!(out, [0, 1], "{method:?}: (3,4) is exactly 5 m away");
            out.clear();
            idx.within([0.0, 0.0], 7.0, &mut out);
            assert_eq!(out, [0, 1, 2, 3], "{method:?}");
            out.clear();
            idx.within([500.0, -500.0], 7.0, &mut out);
            assert!(out.is_empty(), "{method:?}: a query outside the grid");
        }
        let empty: [[f32; 2]; 0] = [];
        let mut out = Vec::new();
        PointIndex::new(&empty, Method::Grid, 7.0).within([0.0, 0.0], 7.0, &mut out);
        PointIndex::new(&empty, Method::Bvh, 7.0).within([0.0, 0.0], 7.0, &mut out);
        assert!(out.is_empty());
    }
}
