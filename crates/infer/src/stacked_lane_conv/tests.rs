use super::*;
use crate::csr::csr_from_pairs;

/// A small deterministic generator (xorshift).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn below(&mut self, m: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % m
    }

    pub(crate) fn value(&mut self) -> f64 {
        self.below(2001) as f64 / 1000.0 - 1.0
    }
}

/// Random relations over `n` nodes: per slot `s >= 1`, edges `(source, target)`.
pub(crate) fn relations(
    rng: &mut Rng,
    n: usize,
    slots: usize,
    edges: usize,
) -> Vec<Vec<(i64, i64)>> {
    (1..slots)
        .map(|_| {
            (0..edges)
                .map(|_| (rng.below(n as u64) as i64, rng.below(n as u64) as i64))
                .collect()
        })
        .collect()
}

/// The stacked forward pattern (row `u * S + s`, columns the sources) and its transpose
/// (row `v * S + s`, columns the targets), slot 0 the identity.
pub(crate) fn patterns(rel: &[Vec<(i64, i64)>], n: usize) -> (Csr2, Csr2) {
    let s = rel.len() + 1;
    let (mut fr, mut fc, mut br, mut bc) = (vec![], vec![], vec![], vec![]);
    for u in 0..n as i64 {
        fr.push(u * s as i64);
        fc.push(u);
        br.push(u * s as i64);
        bc.push(u);
    }
    for (r, edges) in rel.iter().enumerate() {
        for &(src, tgt) in edges {
            fr.push(tgt * s as i64 + 1 + r as i64);
            fc.push(src);
            br.push(src * s as i64 + 1 + r as i64);
            bc.push(tgt);
        }
    }
    let f = csr_from_pairs(&fr, &fc, n * s).unwrap();
    let b = csr_from_pairs(&br, &bc, n * s).unwrap();
    ((f.ptr, f.cols), (b.ptr, b.cols))
}

pub(crate) type Csr2 = (Vec<i64>, Vec<i64>);

/// Brute force in f64: `t = x W_0^T + sum_r A_r x W_r^T` with `W_s = w[s]` (`[d_out, d_in]`),
/// and for a gradient `g`, `dx = g W_0 + sum_r A_r^T g W_r` and `dW_s = (A_s^T g)^T x`.
pub(crate) fn reference(
    rel: &[Vec<(i64, i64)>],
    x: &[f64],
    w: &[f64],
    g: &[f64],
    (n, d_in, d_out): (usize, usize, usize),
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let s = rel.len() + 1;
    let mut t = vec![0.0; n * d_out];
    let mut dx = vec![0.0; n * d_in];
    let mut dw = vec![0.0; s * d_out * d_in];
    let identity: Vec<(i64, i64)> = (0..n as i64).map(|u| (u, u)).collect();
    for (slot, edges) in std::iter::once(&identity).chain(rel).enumerate() {
        let ws = &w[slot * d_out * d_in..][..d_out * d_in];
        for &(src, tgt) in edges {
            let (src, tgt) = (src as usize, tgt as usize);
            for o in 0..d_out {
                for i in 0..d_in {
                    let wv = ws[o * d_in + i];
                    t[tgt * d_out + o] += wv * x[src * d_in + i];
                    dx[src * d_in + i] += wv * g[tgt * d_out + o];
                    dw[(slot * d_out + o) * d_in + i] += g[tgt * d_out + o] * x[src * d_in + i];
                }
            }
        }
    }
    (t, dx, dw)
}

#[test]
fn forward_and_backward_equal_the_brute_force_for_any_thread_count() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    // A graph of four chunks of 1,034 nodes (the last 1,031), each of two blocks (1,024
    // nodes and the rest, forward; 819 and the rest, backward, at these widths), and a tiny
    // one.
    for (n, slots, d_in, d_out) in [(4 * MIN_CHUNK_ROWS + 37, 4, 16, 20), (7, 3, 4, 2)] {
        let op = Stacked {
            ptr: &[],
            cols: &[],
            nodes: n,
            slots,
        };
        if n > MIN_CHUNK_ROWS {
            assert_eq!(chunk_rows(n), 1034);
            assert_eq!(op.block_rows::<f64>(d_in), 1024);
            assert_eq!(op.block_rows::<f64>(d_out), 819);
        }
        let rel = relations(&mut rng, n, slots, 3 * n);
        let ((fp, fc), (bp, bc)) = patterns(&rel, n);
        let x: Vec<f64> = (0..n * d_in).map(|_| rng.value()).collect();
        let w: Vec<f64> = (0..slots * d_out * d_in).map(|_| rng.value()).collect();
        let g: Vec<f64> = (0..n * d_out).map(|_| rng.value()).collect();
        let (t_ref, dx_ref, dw_ref) = reference(&rel, &x, &w, &g, (n, d_in, d_out));
        // w_t: [S * d_in, d_out], block s the transpose of W_s.
        let mut w_t = vec![0.0; slots * d_in * d_out];
        for s in 0..slots {
            for o in 0..d_out {
                for i in 0..d_in {
                    w_t[(s * d_in + i) * d_out + o] = w[(s * d_out + o) * d_in + i];
                }
            }
        }
        let fwd = Stacked {
            ptr: &fp,
            cols: &fc,
            nodes: n,
            slots,
        };
        let bwd = Stacked {
            ptr: &bp,
            cols: &bc,
            nodes: n,
            slots,
        };
        let mut first: Option<(Vec<f64>, Vec<f64>, Vec<f64>)> = None;
        for threads in [1, 2, 3, 8] {
            let mut t = vec![f64::NAN; n * d_out];
            forward(fwd, &x, &w_t, d_out, &mut t, threads).unwrap();
            let mut gx = vec![f64::NAN; n * d_in];
            let mut gw_t = vec![f64::NAN; d_in * slots * d_out];
            backward(bwd, &g, &x, &w, Some(&mut gx), Some(&mut gw_t), threads).unwrap();
            for (a, b) in t.iter().zip(&t_ref).chain(gx.iter().zip(&dx_ref)) {
                assert!((a - b).abs() < 1e-9, "{a} vs {b} on {threads} threads");
            }
            for s in 0..slots {
                for o in 0..d_out {
                    for i in 0..d_in {
                        let got = gw_t[i * slots * d_out + s * d_out + o];
                        let want = dw_ref[(s * d_out + o) * d_in + i];
                        assert!((got - want).abs() < 1e-9, "dW {got} vs {want}");
                    }
                }
            }
            match &first {
                None => first = Some((t, gx, gw_t)),
                Some(f) => assert!(*f == (t, gx, gw_t), "{threads} threads differ from 1"),
            }
        }
        // Only the weight gradient, or only the input gradient: the same values.
        let (_, gx1, gw1) = first.unwrap();
        let mut gw_only = vec![0.0; gw1.len()];
        backward(bwd, &g, &x, &w, None, Some(&mut gw_only), 2).unwrap();
        assert_eq!(gw_only, gw1);
        let mut gx_only = vec![0.0; gx1.len()];
        backward(bwd, &g, &x, &w, Some(&mut gx_only), None, 2).unwrap();
        assert_eq!(gx_only, gx1);
    }
}

#[test]
fn chunks_are_a_power_of_two_of_equal_size() {
    // (nodes, rows per chunk): one chunk below 2 * MIN_CHUNK_ROWS, then 2, 4, 8, 16 chunks.
    for (nodes, rows) in [
        (0, 1),
        (1, 1),
        (2047, 2047),
        (2048, 1024),
        (12_000, 1500),
        (48_393, 3025),
        (1 << 20, 1 << 16),
    ] {
        assert_eq!(chunk_rows(nodes), rows, "{nodes} nodes");
    }
    // Every chunk is full but the last, and their number is a power of two.
    for nodes in [1usize, 1000, 3000, 5000, 9999, 16_385, 100_001] {
        let rows = chunk_rows(nodes);
        let chunks = nodes.div_ceil(rows);
        assert!(
            chunks.is_power_of_two() && chunks <= MAX_CHUNKS,
            "{nodes}: {chunks}"
        );
        assert!(chunks == 1 || rows >= MIN_CHUNK_ROWS);
        assert!(nodes > (chunks - 1) * rows);
    }
}

#[test]
fn bad_shapes_and_indices_name_the_argument() {
    let (ptr, cols) = (vec![0i64, 1, 2], vec![0i64, 1]);
    let op = Stacked {
        ptr: &ptr,
        cols: &cols,
        nodes: 2,
        slots: 1,
    };
    let x = [1.0f32, 2.0];
    let mut out = [0.0f32; 2];
    let err = |r: Result<()>| r.unwrap_err().to_string();
    assert!(err(forward(op, &x, &[1.0; 3], 1, &mut out, 1)).contains("w_t"));
    assert!(err(forward(op, &x, &[1.0], 1, &mut [0.0; 3], 1)).contains("out"));
    assert!(err(forward(op, &x[..1], &[1.0], 1, &mut out, 1)).contains("x"));
    let bad = [0i64, 2];
    let op_bad = Stacked { cols: &bad, ..op };
    assert!(err(forward(op_bad, &x, &[1.0], 1, &mut out, 1)).contains("cols"));
    let op_none = Stacked { slots: 0, ..op };
    assert!(err(forward(op_none, &x, &[1.0], 1, &mut out, 1)).contains("slots"));
    let op_slots = Stacked { slots: 2, ..op };
    assert!(err(forward(op_slots, &x, &[1.0; 2], 1, &mut out, 1)).contains("ptr"));
    let mut gx = [0.0f32; 3];
    assert!(err(backward(op, &x, &x, &[1.0], Some(&mut gx), None, 1)).contains("gx"));
    let mut gw = [0.0f32; 2];
    assert!(err(backward(op, &x, &x, &[1.0], None, Some(&mut gw), 1)).contains("gw_t"));
}
