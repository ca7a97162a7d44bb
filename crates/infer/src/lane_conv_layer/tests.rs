use super::*;
use crate::stacked_lane_conv::tests::{patterns, reference, relations, Rng};
use crate::stacked_lane_conv::MIN_CHUNK_ROWS;

/// A random layer over `n` nodes: the relations, `x`, the stacked weights `w` (`[S d, d]`,
/// block `s` = `W_s` as `[d_out, d_in]`), `W_2` and the norms.
struct Case {
    rel: Vec<Vec<(i64, i64)>>,
    n: usize,
    d: usize,
    x: Vec<f64>,
    w: Vec<f64>,
    w2: Vec<f64>,
    norms: Vec<f64>,
}

impl Case {
    fn new(rng: &mut Rng, n: usize, slots: usize, d: usize) -> Case {
        let mut vals = |k: usize| (0..k).map(|_| rng.value()).collect::<Vec<f64>>();
        let (x, w, w2) = (vals(n * d), vals(slots * d * d), vals(d * d));
        let norms = vals(4 * d);
        let rel = relations(rng, n, slots, 2 * n);
        Case {
            rel,
            n,
            d,
            x,
            w,
            w2,
            norms,
        }
    }

    fn slots(&self) -> usize {
        self.rel.len() + 1
    }

    /// `w` as `[S d_in, d_out]` (block `s` transposed).
    fn w_t(&self) -> Vec<f64> {
        let (s, d) = (self.slots(), self.d);
        let mut w_t = vec![0.0; s * d * d];
        for b in 0..s {
            for o in 0..d {
                for i in 0..d {
                    w_t[(b * d + i) * d + o] = self.w[(b * d + o) * d + i];
                }
            }
        }
        w_t
    }

    /// The layer by the definition, one value at a time: `y`.
    fn reference_forward(&self) -> Vec<f64> {
        let (n, d) = (self.n, self.d);
        let zero = vec![0.0; n * d];
        let (t, _, _) = reference(&self.rel, &self.x, &self.w, &zero, (n, d, d));
        let ln = |row: &[f64], g: &[f64], b: &[f64]| -> Vec<f64> {
            let mean = row.iter().sum::<f64>() / d as f64;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / d as f64;
            let sd = (var + 1e-5).sqrt();
            (0..d).map(|i| (row[i] - mean) / sd * g[i] + b[i]).collect()
        };
        let nm = |k: usize| &self.norms[k * d..(k + 1) * d];
        let mut y = vec![0.0; n * d];
        for u in 0..n {
            let a: Vec<f64> = ln(&t[u * d..][..d], nm(0), nm(1))
                .iter()
                .map(|&v| v.max(0.0))
                .collect();
            let v: Vec<f64> = (0..d)
                .map(|o| (0..d).map(|i| self.w2[o * d + i] * a[i]).sum())
                .collect();
            let out = ln(&v, nm(2), nm(3));
            for i in 0..d {
                y[u * d + i] = (out[i] + self.x[u * d + i]).max(0.0);
            }
        }
        y
    }

    /// The fused forward on `threads` threads: `y`, `t`, `v`, `stats`.
    fn forward(&self, threads: usize) -> [Vec<f64>; 4] {
        let ((fp, fc), _) = patterns(&self.rel, self.n);
        let op = Stacked {
            ptr: &fp,
            cols: &fc,
            nodes: self.n,
            slots: self.slots(),
        };
        let (n, d) = (self.n, self.d);
        let (mut y, mut t, mut v) = (
            vec![f64::NAN; n * d],
            vec![f64::NAN; n * d],
            vec![f64::NAN; n * d],
        );
        let mut stats = vec![f64::NAN; n * 4];
        let tail = Tail {
            w2: &self.w2,
            norms: &self.norms,
            eps: 1e-5,
        };
        let kept = Kept {
            t: &mut t[..],
            v: &mut v[..],
            stats: &mut stats[..],
        };
        forward(op, &self.x, &self.w_t(), tail, &mut y, kept, threads).unwrap();
        [y, t, v, stats]
    }

    /// The fused backward of `L = sum(c * y)`: `dx`, `dw_t`, `dw2`, `dnorms`.
    fn backward(&self, c: &[f64], threads: usize) -> [Vec<f64>; 4] {
        let [y, t, v, stats] = self.forward(threads);
        let (_, (bp, bc)) = patterns(&self.rel, self.n);
        let op_t = Stacked {
            ptr: &bp,
            cols: &bc,
            nodes: self.n,
            slots: self.slots(),
        };
        let (n, d, s) = (self.n, self.d, self.slots());
        let (mut gx, mut gw_t) = (vec![f64::NAN; n * d], vec![f64::NAN; d * s * d]);
        let (mut gw2, mut gnorms) = (vec![f64::NAN; d * d], vec![f64::NAN; 4 * d]);
        let tail = Tail {
            w2: &self.w2,
            norms: &self.norms,
            eps: 1e-5,
        };
        let kept = Kept {
            t: &t[..],
            v: &v[..],
            stats: &stats[..],
        };
        let grads = Grads {
            x: Some(&mut gx),
            w_t: Some(&mut gw_t),
            w2: &mut gw2,
            norms: &mut gnorms,
        };
        backward(op_t, c, (&self.x, &y), kept, &self.w, tail, grads, threads).unwrap();
        [gx, gw_t, gw2, gnorms]
    }

    /// The input named `name`.
    fn field(&mut self, name: &str) -> &mut Vec<f64> {
        match name {
            "x" => &mut self.x,
            "w" => &mut self.w,
            "w2" => &mut self.w2,
            _ => &mut self.norms,
        }
    }

    fn loss(&self, c: &[f64]) -> f64 {
        self.reference_forward()
            .iter()
            .zip(c)
            .map(|(a, b)| a * b)
            .sum()
    }
}

#[test]
fn forward_equals_the_definition_and_backward_equals_finite_differences() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    // The last case has the identity operator (one slot, no relations).
    for (n, slots, d) in [(9, 3, 4), (2 * MIN_CHUNK_ROWS + 5, 4, 6), (11, 1, 5)] {
        let mut case = Case::new(&mut rng, n, slots, d);
        let y_ref = case.reference_forward();
        let [y, ..] = case.forward(2);
        for (a, b) in y.iter().zip(&y_ref) {
            assert!((a - b).abs() < 1e-9, "y {a} vs {b}");
        }
        let c: Vec<f64> = (0..n * d).map(|_| rng.value()).collect();
        let [gx, gw_t, gw2, gnorms] = case.backward(&c, 2);
        // Central differences of the definition at a few coordinates of every input.
        let h = 1e-6;
        for k in 0..12 {
            let picks = [
                ("x", (k * 7919) % (n * d)),
                ("w", (k * 104_729) % (slots * d * d)),
                ("w2", (k * 31) % (d * d)),
                ("norms", (k * 13) % (4 * d)),
            ];
            for (name, i) in picks {
                let v0 = case.field(name)[i];
                case.field(name)[i] = v0 + h;
                let up = case.loss(&c);
                case.field(name)[i] = v0 - h;
                let down = case.loss(&c);
                case.field(name)[i] = v0;
                let want = (up - down) / (2.0 * h);
                let got = match name {
                    "x" => gx[i],
                    // w[(s d + o) d + i] is gw_t[i][s d + o].
                    "w" => {
                        let (row, col) = (i / d, i % d);
                        gw_t[col * slots * d + row]
                    }
                    "w2" => gw2[i],
                    _ => gnorms[i],
                };
                assert!(
                    (got - want).abs() < 1e-5 * (1.0 + want.abs()),
                    "d{name}[{i}]: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    // Four chunks of several blocks each.
    let case = Case::new(&mut rng, 4 * MIN_CHUNK_ROWS + 37, 15, 8);
    let c: Vec<f64> = (0..case.n * case.d).map(|_| rng.value()).collect();
    let (f1, b1) = (case.forward(1), case.backward(&c, 1));
    for threads in [2, 3, 8] {
        assert!(case.forward(threads) == f1, "forward on {threads} threads");
        assert!(
            case.backward(&c, threads) == b1,
            "backward on {threads} threads"
        );
    }
}

#[test]
fn bad_arguments_name_themselves() {
    let mut rng = Rng(7);
    let case = Case::new(&mut rng, 5, 2, 3);
    let ((fp, fc), _) = patterns(&case.rel, case.n);
    let op = Stacked {
        ptr: &fp,
        cols: &fc,
        nodes: 5,
        slots: 2,
    };
    let (mut y, mut t, mut v, mut st) =
        (vec![0.0; 15], vec![0.0; 15], vec![0.0; 15], vec![0.0; 20]);
    let w_t = case.w_t();
    let mut run = |w2: &[f64], norms: &[f64], eps: f64, stats_len: usize| {
        let kept = Kept {
            t: &mut t[..],
            v: &mut v[..],
            stats: &mut st[..stats_len],
        };
        let tail = Tail { w2, norms, eps };
        forward(op, &case.x, &w_t, tail, &mut y, kept, 1)
            .unwrap_err()
            .to_string()
    };
    assert!(run(&case.w2[..8], &case.norms, 1e-5, 20).contains("w2"));
    assert!(run(&case.w2, &case.norms[..11], 1e-5, 20).contains("norms"));
    assert!(run(&case.w2, &case.norms, 0.0, 20).contains("eps"));
    assert!(run(&case.w2, &case.norms, f64::NAN, 20).contains("eps"));
    assert!(run(&case.w2, &case.norms, f64::INFINITY, 20).contains("eps"));
    assert!(run(&case.w2, &case.norms, 1e-5, 19).contains("stats"));
}
