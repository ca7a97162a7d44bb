//! Named arrays round trip.

use super::*;

#[test]
fn arrays_round_trip_and_name_what_is_wrong() {
    use graph_build::graph::arrays::Data;
    let ds = fixture_dataset();
    for i in 0..ds.len() {
        let g = ds.get(i, &train()).unwrap();
        assert_eq!(SceneGraph::from_arrays(g.clone().into_arrays()).unwrap(), g);
    }
    let g = ds.get(0, &train()).unwrap();
    let without = |name: &str| {
        g.arrays()
            .into_iter()
            .filter(|a| a.name != name)
            .collect::<Vec<_>>()
    };
    let err = SceneGraph::from_arrays(without("edge_t2l_attr"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("edge_t2l_attr") && err.contains("missing"),
        "{err}"
    );
    let mut wrong = g.arrays();
    let a = wrong.iter_mut().find(|a| a.name == "actor_kind").unwrap();
    a.data = Data::I64(vec![0; a.data.len()]);
    let err = SceneGraph::from_arrays(wrong).unwrap_err().to_string();
    assert!(err.contains("actor_kind") && err.contains("int64"), "{err}");
    let mut shape = g.arrays();
    shape
        .iter_mut()
        .find(|a| a.name == "lane_ctr")
        .unwrap()
        .shape = vec![2, 0];
    let err = SceneGraph::from_arrays(shape).unwrap_err().to_string();
    assert!(err.contains("lane_ctr") && err.contains("shape"), "{err}");
    let mut oob = g.arrays();
    if let Data::I64(v) = &mut oob.iter_mut().find(|a| a.name == "edge_l2a").unwrap().data {
        v[0] = 1_000_000;
    }
    let err = SceneGraph::from_arrays(oob).unwrap_err().to_string();
    assert!(err.contains("edge_l2a"), "{err}");
}

#[test]
fn split_inverts_collate_and_batch_arrays_round_trip() {
    use graph_build::graph::arrays::Data;
    let ds = fixture_dataset();
    let indices: Vec<usize> = (0..ds.len()).chain([1]).collect();
    let graphs = build_graphs(&ds, &indices, &train(), 1).unwrap();
    let b = Batch::collate(&graphs).unwrap();
    assert_eq!(b.split().unwrap(), graphs);
    assert_eq!(Batch::collate(&[]).unwrap().split().unwrap(), vec![]);
    assert_eq!(Batch::from_arrays(b.clone().into_arrays()).unwrap(), b);

    // Edges out of graph order still go to the graph of their target.
    let mut shuffled = b.clone();
    let e = &mut shuffled.fusion.a2a;
    let n = e.len();
    e.index[..n].reverse();
    e.index[n..].reverse();
    let rows: Vec<Vec<f32>> = e
        .attr
        .chunks(e.attr_dim)
        .rev()
        .map(|c| c.to_vec())
        .collect();
    e.attr = rows.concat();
    let split = shuffled.split().unwrap();
    for (g, want) in split.iter().zip(&graphs) {
        let (got, want) = (&g.fusion.a2a, &want.fusion.a2a);
        assert_eq!(got.len(), want.len());
        let mut pairs: Vec<_> = got.sources().iter().zip(got.targets()).collect();
        let mut wpairs: Vec<_> = want.sources().iter().zip(want.targets()).collect();
        pairs.sort();
        wpairs.sort();
        assert_eq!(pairs, wpairs);
    }

    // An edge joining two graphs, or a bad ptr, is named.
    let mut joined = b.clone();
    let n = joined.fusion.l2a.len();
    joined.fusion.l2a.index[n] = joined.actor_ptr[1]; // target in graph 1, source in graph 0
    let err = joined.split().unwrap_err().to_string();
    assert!(err.contains("edge_l2a") && err.contains("joins"), "{err}");
    let mut arrays = b.clone().into_arrays();
    let a = arrays.iter_mut().find(|a| a.name == "lane_ptr").unwrap();
    a.data = Data::I64(vec![0; indices.len() + 1]);
    let err = Batch::from_arrays(arrays).unwrap_err().to_string();
    assert!(err.contains("lane_ptr"), "{err}");
}
