"""The fused LaneConv layer (``cooptraj.nn.fused_lane_layer``, ``infer::lane_conv_layer``):
the same bits on any thread count, and its errors. Its values and gradients against the plain
form are the block and model tests of ``test_fast_laneconv.py`` (``impl="fast"`` on the CPU
runs this layer); its backward against finite differences is crates/infer's test."""

from __future__ import annotations

from typing import Dict, List

import cooptraj
import numpy as np
import pytest
import torch
from conftest import MAPS, SCENES
from cooptraj import _native
from cooptraj.errors import ArgumentError
from cooptraj.nn.fused_lane_layer import lane_conv_layer
from cooptraj.nn.layers import gn
from cooptraj.nn.stacked_lane_conv import LaneGraph
from torch import Tensor

LANE_REL = [f"pre{k}" for k in range(6)] + [f"suc{k}" for k in range(6)] + ["left", "right"]


@pytest.fixture(scope="module")
def graph() -> LaneGraph:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", seed=0)
    b = cooptraj.to_torch(ds.batch(range(5)))
    return LaneGraph([b[f"lane_{r}"] for r in LANE_REL], b["lane_ctr"].shape[0])


def _layer_and_grads(graph: LaneGraph, threads: int) -> List[Tensor]:
    g = torch.Generator().manual_seed(3)
    n, s, d = graph.num_nodes, graph.slots, 16
    x = torch.randn(n, d, generator=g).requires_grad_()
    w = (torch.randn(s * d, d, generator=g) / (s * d) ** 0.5).requires_grad_()
    w2 = (torch.randn(d, d, generator=g) / d**0.5).requires_grad_()
    norm1, norm2 = gn(d), gn(d)
    with torch.no_grad():
        for p in (norm1.weight, norm1.bias, norm2.weight, norm2.bias):
            p.copy_(torch.randn(d, generator=g))
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        y = lane_conv_layer(x, w, w2, norm1, norm2, graph)
        y.backward(torch.randn(n, d, generator=g))
    finally:
        torch.set_num_threads(before)
    params = [x, w, w2, norm1.weight, norm1.bias, norm2.weight, norm2.bias]
    grads = [p.grad for p in params]
    assert all(gr is not None for gr in grads)
    return [y.detach()] + [gr for gr in grads if gr is not None]


def test_the_same_bits_on_one_and_two_threads(graph: LaneGraph) -> None:
    assert graph.num_nodes > 2048  # at least two chunks (infer::stacked_lane_conv::chunk_rows)
    one, two = _layer_and_grads(graph, 1), _layer_and_grads(graph, 2)
    for a, b in zip(one, two):
        assert torch.equal(a, b)
        assert torch.isfinite(a).all()


def test_wrong_inputs_raise_errors_that_name_them(graph: LaneGraph) -> None:
    n, s, d = graph.num_nodes, graph.slots, 8
    x, w, w2 = torch.randn(n, d), torch.randn(s * d, d), torch.randn(d, d)
    with pytest.raises(ValueError, match="CPU float32/float64"):
        lane_conv_layer(x.half(), w.half(), w2.half(), gn(d).half(), gn(d).half(), graph)
    with pytest.raises(ValueError, match="x \\(3, 8\\) for a LaneGraph"):
        lane_conv_layer(x[:3], w, w2, gn(d), gn(d), graph)
    other = gn(d)
    other.eps = 1e-3
    with pytest.raises(ValueError, match="one eps"):
        lane_conv_layer(x, w, w2, gn(d), other, graph)
    # The native entry points check every array.
    ptr, cols = (a.numpy() for a in graph.forward_csr)
    w_t = np.zeros((s * d, d), np.float32)
    norms = np.ones((4, d), np.float32)
    y, t, v, st = (np.zeros((n, k), np.float32) for k in (d, d, d, 4))
    xs = x.numpy()

    def forward(**kw: object) -> None:
        args: Dict[str, object] = dict(
            ptr=ptr, cols=cols, slots=s, x=xs, w_t=w_t, w2=w2.numpy(), norms=norms, eps=1e-5,
            y=y, t=t, v=v, stats=st, threads=1,
        )  # fmt: skip
        args.update(kw)
        _native.lane_conv_layer_forward(**args)  # type: ignore[arg-type]

    forward()
    assert np.isfinite(y).all()
    for kw, name in [
        ({"eps": 0.0}, "eps"),
        ({"eps": float("nan")}, "eps"),
        ({"w2": np.zeros((d, d + 1), np.float32)}, "w2"),
        ({"norms": np.zeros((3, d), np.float32)}, "norms"),
        ({"stats": np.zeros((n, 3), np.float32)}, "stats"),
        ({"w_t": np.zeros((s * d, d), np.float64)}, "w_t"),
        ({"x": xs.astype(np.int32)}, "x"),
        ({"ptr": ptr[:-1]}, "ptr"),
        ({"cols": np.full_like(cols, n)}, "cols"),
    ]:
        with pytest.raises(ArgumentError, match=name):
            forward(**kw)
