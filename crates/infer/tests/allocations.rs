//! Steady-state inference allocates per call, never per edge or per layer: with a reused
//! workspace, a forward pass makes the same number of allocations for networks of 2 and 4
//! LaneConv layers (1 and 2 fusion layers), and for graphs of the same shape but other edge
//! counts. Counted by a global allocator, per thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::HashMap;

use infer::architecture::Architecture;
use infer::export::Export;
use infer::write_export::{random_tensors, write_export};
use infer::{Model, Workspace};

mod common;
use common::{case_graph, read_fixture, FIXTURES};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn a_forward_pass_allocates_per_call_not_per_edge_or_layer() {
    let bytes = read_fixture("model_tiny.safetensors");
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    let meta: HashMap<String, String> = header.metadata().clone().unwrap_or_default();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let tiny = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    let deep_arch = Architecture {
        lane_layers: 4,
        path_layers: 4,
        fusion_layers: 2,
        ..Export::open(format!("{FIXTURES}/tiny"))
            .unwrap()
            .architecture
    };
    let tmp = tempfile::tempdir().unwrap();
    write_export(tmp.path(), &deep_arch, &random_tensors(&deep_arch, 3)).unwrap();
    let deep = Model::load(tmp.path()).unwrap();

    let graph = case_graph(&st, &meta, "mixed");
    // The same graph with half of several edge sets (none emptied).
    let mut fewer = graph.clone();
    for e in [
        &mut fewer.fusion.a2a,
        &mut fewer.fusion.l2a,
        &mut fewer.fusion.t2a,
        &mut fewer.lanes.pre[0],
        &mut fewer.lanes.suc[1],
    ] {
        let (n, keep) = (e.len(), e.len().div_ceil(2));
        assert!(n > 1);
        let (src, tgt) = e.index.split_at(n);
        e.index = [&src[..keep], &tgt[..keep]].concat();
        e.attr.truncate(keep * e.attr_dim);
    }
    let mut counts = Vec::new();
    for (name, g) in [("mixed", &graph), ("mixed, fewer edges", &fewer)] {
        for model in [&tiny, &deep] {
            let mut ws = Workspace::default();
            model.predict_with(g, &mut ws).unwrap();
            let n = allocations(|| {
                model.predict_with(g, &mut ws).unwrap();
            });
            counts.push((name, model.architecture.lane_layers, n));
        }
    }
    eprintln!("allocations per forward pass: {counts:?}");
    let n = counts[0].2;
    assert!(counts.iter().all(|c| c.2 == n), "{counts:?}");
    // Per call: the edge structures of each module (CSR, feature copies), the prediction.
    assert!(n < 200, "{n} allocations per call");
}
