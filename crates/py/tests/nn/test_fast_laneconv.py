"""The fast LaneConv (aggregate first, one stacked product over operators shared by MapNet and
L2L), in both of its forms (the native fused kernel and the pure-PyTorch form that CUDA takes),
against the plain reference (gather, product and index_add per relation): the same outputs and
gradients within float32 tolerance on a real fixture batch, including empty edge sets and zero
lane nodes, and the same state dict keys; and which form each device and dtype gets."""

from __future__ import annotations

import copy
from typing import Any, Dict, List, Optional, Tuple

import cooptraj
import pytest
import torch
from conftest import MAPS, SCENES
from cooptraj import _native
from cooptraj.errors import ArgumentError
from cooptraj.nn import CoopTrajNet, config_from_preset, fused_lane_layer, stacked_lane_conv
from cooptraj.nn.layers import LaneConvBlock, set_impl
from cooptraj.nn.probe import without_lanes
from cooptraj.nn.stacked_lane_conv import LaneGraph, form_for, stacked_product
from cooptraj.train.loss import trajectory_loss
from torch import Tensor

LANE_REL = [f"pre{k}" for k in range(6)] + [f"suc{k}" for k in range(6)] + ["left", "right"]


@pytest.fixture(scope="module")
def arrays() -> Dict[str, Any]:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", seed=0)
    return ds.batch(range(5))


@pytest.fixture(scope="module")
def batch(arrays: Dict[str, Any]) -> Dict[str, Tensor]:
    return cooptraj.to_torch(arrays)


def _lane_edges(batch: Dict[str, Tensor]) -> List[Tensor]:
    return [batch[f"lane_{r}"] for r in LANE_REL]


def _close(fast: Tensor, plain: Tensor, what: str) -> None:
    # float32 tolerance: 1e-5 relative, with an absolute floor at 1e-5 of the tensor's scale
    # (sums taken in another order round differently, near-zero entries included).
    fast, plain = fast.detach(), plain.detach()
    scale = float(plain.abs().max()) or 1.0
    torch.testing.assert_close(
        fast, plain, rtol=1e-5, atol=1e-5 * scale, msg=lambda m: f"{what}: {m}"
    )


def _run(
    block: LaneConvBlock, x: Tensor, edges: object, grad: Tensor
) -> Tuple[Tensor, Tensor, Dict[str, Tensor]]:
    x = x.clone().requires_grad_()
    block.zero_grad()
    y = block(x, edges)
    y.backward(grad)
    assert x.grad is not None
    return y.detach(), x.grad, {k: p.grad for k, p in block.named_parameters()}


def _compare(
    block: LaneConvBlock,
    x: Tensor,
    edges: List[Tensor],
    dtype: torch.dtype,
    impl: str = "fast",
) -> None:
    fast = copy.deepcopy(block).to(dtype)
    fast.impl = impl
    plain = copy.deepcopy(block).to(dtype)
    plain.impl = "plain"
    x = x.to(dtype)
    grad = torch.randn(x.shape, generator=torch.Generator().manual_seed(1), dtype=dtype)
    graph = fast.prepare(edges, x.shape[0])
    yf, gxf, gwf = _run(fast, x, graph, grad)
    yp, gxp, gwp = _run(plain, x, edges, grad)
    _close(yf, yp, "output")
    _close(gxf, gxp, "input gradient")
    assert gwf.keys() == gwp.keys()
    for k in gwp:
        # A relation without edges leaves its weight's gradient None in both (Adam skips it).
        assert (gwf[k] is None) == (gwp[k] is None), k
        if gwf[k] is not None and gwp[k] is not None:
            _close(gwf[k], gwp[k], f"gradient of {k}")


@pytest.mark.parametrize("form, block_bytes", [("native", None), ("torch", None), ("torch", 1)])
def test_operator_matches_the_reference_sum(
    batch: Dict[str, Tensor],
    form: str,
    block_bytes: Optional[int],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``t = W_ctr x + sum_r sum_(u<-v) W_r x_v`` and both of its gradients, in float32: the
    native kernel (its own blocks and chunks: crates/infer's tests), and the torch form in one
    block and in blocks of 16 nodes (edges crossing block boundaries both ways)."""
    if block_bytes is not None:
        monkeypatch.setattr(stacked_lane_conv, "_BLOCK_BYTES", block_bytes)
    torch.manual_seed(0)
    edges = _lane_edges(batch)
    n, d = batch["lane_ctr"].shape[0], 32
    assert n > 500 and sum(e.shape[1] for e in edges) > 5000
    x = torch.randn(n, d, requires_grad=True)
    w = torch.randn(15 * d, d, requires_grad=True)
    g = torch.randn(n, d)
    t = x @ w[:d].T
    for r, e in enumerate(edges):
        t = t.index_add(0, e[1], x[e[0]] @ w[(r + 1) * d : (r + 2) * d].T)
    ref = torch.autograd.grad(t, [x, w], g)
    graph = LaneGraph(edges, n)
    if form == "torch":
        fwd, bwd = graph.blocks(torch.float32, d)
        assert (len(fwd), len(bwd)) == ((1, 1) if block_bytes is None else (-(-n // 16),) * 2)
    out = stacked_product(x, w, graph, form)
    _close(out, t, "t")
    for a, b, what in zip(torch.autograd.grad(out, [x, w], g), ref, ["dt/dx", "dt/dw"]):
        _close(a, b, what)


def test_each_device_and_dtype_gets_its_form(
    batch: Dict[str, Tensor], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The native kernels take CPU float32 and float64 (``"fast"``: the whole fused layer);
    everything else (CUDA, half precision, any other device, or ``"fast-torch"``) the
    pure-PyTorch form, which is then the code that runs there."""
    assert form_for(torch.device("cpu"), torch.float32) == "native"
    assert form_for(torch.device("cpu"), torch.float64) == "native"
    for device, dtype in [
        ("cpu", torch.bfloat16),
        ("cpu", torch.float16),
        ("cuda", torch.float32),
        ("cuda", torch.float16),
        ("mps", torch.float32),
        ("meta", torch.float32),
    ]:
        assert form_for(torch.device(device), dtype) == "torch", (device, dtype)
    # The block's dispatch: count the calls into each form.
    calls: List[str] = []
    for name, cls in [
        ("native", stacked_lane_conv._NativeProduct),
        ("torch", stacked_lane_conv._TorchProduct),
        ("layer", fused_lane_layer._NativeLayer),
    ]:
        apply = cls.apply

        def counted(*args: Any, _apply: Any = apply, _name: str = name) -> Tensor:
            calls.append(_name)
            return _apply(*args)

        monkeypatch.setattr(cls, "apply", counted)
    block = LaneConvBlock(8, LANE_REL, 1)
    edges = _lane_edges(batch)
    x = torch.randn(batch["lane_ctr"].shape[0], 8)
    for impl, dtype, want in [
        ("fast", torch.float32, "layer"),
        ("fast", torch.float64, "layer"),
        ("fast-torch", torch.float32, "torch"),
        ("fast-torch", torch.float64, "torch"),
    ]:
        calls.clear()
        block.impl = impl
        block.to(dtype)(x.to(dtype), block.prepare(edges, x.shape[0]))
        assert calls == [want], (impl, dtype, calls)
    with pytest.raises(ValueError, match="native kernel takes CPU float32/float64"):
        stacked_product(
            x.half(), torch.zeros(15 * 8, 8).half(), LaneGraph(edges, x.shape[0]), "native"
        )


def test_torch_csr_equals_the_native_counting_sort() -> None:
    g = torch.Generator().manual_seed(5)
    rows = torch.randint(0, 50, (400,), generator=g)
    cols = torch.randint(0, 30, (400,), generator=g)
    for a, b in zip(
        stacked_lane_conv._csr_torch(rows, cols, 50), stacked_lane_conv._csr_native(rows, cols, 50)
    ):
        assert torch.equal(a, b)


@pytest.mark.parametrize("impl", ["fast", "fast-torch"])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_block_matches_plain_on_a_fixture_batch(
    batch: Dict[str, Tensor], dtype: torch.dtype, impl: str
) -> None:
    torch.manual_seed(0)
    d = 32
    block = LaneConvBlock(d, LANE_REL, 4)
    x = torch.randn(batch["lane_ctr"].shape[0], d)
    _compare(block, x, _lane_edges(batch), dtype, impl)


@pytest.mark.parametrize("impl", ["fast", "fast-torch"])
def test_empty_edge_sets_and_zero_nodes(batch: Dict[str, Tensor], impl: str) -> None:
    torch.manual_seed(0)
    d = 16
    block = LaneConvBlock(d, LANE_REL, 2)
    edges = _lane_edges(batch)
    n = batch["lane_ctr"].shape[0]
    x = torch.randn(n, d)
    # Some relations empty (left, right, the longest dilations).
    some = [e if i < 4 or i in (6, 7) else e[:, :0] for i, e in enumerate(edges)]
    _compare(block, x, some, torch.float32, impl)
    graph = block.prepare(some, n)
    assert isinstance(graph, LaneGraph) and graph.used == [0, 1, 2, 3, 6, 7]
    # Every relation empty: only the centre term.
    _compare(block, x, [e[:, :0] for e in edges], torch.float32, impl)
    # Zero lane nodes: the block is the identity map on an empty [0, d] array.
    empty = [e[:, :0] for e in edges]
    assert isinstance(block.prepare(empty, 0), list)
    y = block(torch.zeros(0, d, requires_grad=True), empty)
    assert y.shape == (0, d)


@pytest.mark.parametrize("impl", ["fast", "fast-torch"])
def test_model_fast_vs_plain_and_state_dict_keys(batch: Dict[str, Tensor], impl: str) -> None:
    torch.manual_seed(0)
    config = config_from_preset("tiny")
    fast = CoopTrajNet(config)
    set_impl(fast, impl)
    keys_before = list(fast.state_dict().keys())
    plain = copy.deepcopy(fast)
    set_impl(plain, "plain")
    # The implementation is not state: same keys, same tensors, loadable both ways.
    assert list(plain.state_dict().keys()) == keys_before
    assert "mapnet.rel.0.pre0.weight" in keys_before and "l2l.ctr.3.weight" not in keys_before
    assert "mapnet.rel.1.right.weight" in keys_before and "l2l.rel.1.left.weight" in keys_before
    plain.load_state_dict(fast.state_dict())
    fast.load_state_dict(plain.state_dict())
    assert {m.impl for m in fast.modules() if isinstance(m, LaneConvBlock)} == {impl}
    assert {getattr(m, "impl", "plain") for m in plain.modules()} == {"plain"}

    pf, pp = fast(batch), plain(batch)
    _close(pf.traj, pp.traj, "traj")
    _close(pf.logits, pp.logits, "logits")
    # Gradients through the whole network in float64: in float32 the two orders of summation,
    # carried through ~20 layers, differ by a few 1e-5 of a gradient's scale (rounding, not
    # semantics; the block-level test above holds in float32).
    fast.double()
    plain.double()
    b64 = {
        k: v.double() if torch.is_tensor(v) and v.is_floating_point() else v
        for k, v in batch.items()
    }
    trajectory_loss(fast(b64), b64).total.backward()
    trajectory_loss(plain(b64), b64).total.backward()
    grads_p = dict(plain.named_parameters())
    for k, p in fast.named_parameters():
        q = grads_p[k]
        assert (p.grad is None) == (q.grad is None), k
        if p.grad is not None and q.grad is not None:
            _close(p.grad, q.grad, f"gradient of {k}")


def test_model_with_zero_lane_nodes(arrays: Dict[str, Any]) -> None:
    torch.manual_seed(0)
    net = CoopTrajNet(config_from_preset("tiny"))
    b = cooptraj.to_torch(without_lanes(arrays))
    pred = net(b)
    trajectory_loss(pred, b).total.backward()
    assert torch.isfinite(pred.traj).all()


def test_unknown_impl_is_an_error() -> None:
    block = LaneConvBlock(8, ["pre0"], 1)
    with pytest.raises(ValueError, match="unknown implementation"):
        set_impl(block, "sparse")


def test_native_lane_conv_kernel_errors_name_the_argument(batch: Dict[str, Tensor]) -> None:
    edges = _lane_edges(batch)
    n = batch["lane_ctr"].shape[0]
    graph = LaneGraph(edges, n)
    (fp, fc), (bp, bc) = graph.forward_csr, graph.backward_csr
    s, d = graph.slots, 4
    x, out = torch.zeros(n, d), torch.zeros(n, d)
    w_t, w = torch.zeros(s * d, d), torch.zeros(s * d, d)
    fwd = (fp.numpy(), fc.numpy(), s)
    _native.lane_conv_forward(*fwd, x.numpy(), w_t.numpy(), out.numpy(), 2)
    for args, match in [
        ((x.numpy(), w_t[1:].numpy(), out.numpy()), "w_t"),
        ((x.numpy(), w_t.numpy(), out[1:].numpy()), "out"),
        ((x.numpy(), w_t.numpy(), out.double().numpy()), "float32 or float64"),
        ((x.numpy(), w_t.numpy(), torch.zeros(d, n).T.numpy()), "C-contiguous"),
    ]:
        with pytest.raises(ArgumentError, match=match):
            _native.lane_conv_forward(*fwd, *args, 1)
    with pytest.raises(ArgumentError, match="cols"):
        _native.lane_conv_forward(
            fp.numpy(), (fc + n).numpy(), s, x.numpy(), w_t.numpy(), out.numpy(), 1
        )
    bwd = (bp.numpy(), bc.numpy(), s)
    gx, gw_t = torch.zeros(n, d), torch.zeros(d, s * d)
    _native.lane_conv_backward(*bwd, out.numpy(), x.numpy(), w.numpy(), gx.numpy(), gw_t.numpy(), 2)
    _native.lane_conv_backward(*bwd, out.numpy(), x.numpy(), w.numpy(), None, None, 1)
    with pytest.raises(ArgumentError, match="gw_t"):
        _native.lane_conv_backward(
            *bwd, out.numpy(), x.numpy(), w.numpy(), None, gw_t[1:].numpy(), 1
        )
    with pytest.raises(ArgumentError, match="gx"):
        _native.lane_conv_backward(
            *bwd, out.numpy(), x.numpy(), w.numpy(), gx.double().numpy(), None, 1
        )


def test_native_row_sums_against_a_dense_product() -> None:
    """``_native.csr_sum_rows`` / ``csr_from_coo`` against a dense 0/1 matrix product, for both
    dtypes and thread counts, and their errors."""
    g = torch.Generator().manual_seed(3)
    for dtype in (torch.float32, torch.float64):
        rows = torch.randint(0, 40, (300,), generator=g)
        cols = torch.randint(0, 25, (300,), generator=g)
        x = torch.randn(25, 7, generator=g, dtype=dtype)
        dense = torch.zeros(40, 25, dtype=dtype).index_put_(
            (rows, cols), torch.ones(300, dtype=dtype), accumulate=True
        )
        ptr, sorted_cols = _native.csr_from_coo(rows.numpy(), cols.numpy(), 40)
        assert (
            ptr[-1] == 300
            and (torch.from_numpy(ptr).diff() == torch.bincount(rows, minlength=40)).all()
        )
        for threads in (1, 2, 5):
            out = torch.full((40, 7), float("nan"), dtype=dtype)
            _native.csr_sum_rows(ptr, sorted_cols, x.numpy(), out.numpy(), threads)
            torch.testing.assert_close(out, dense @ x)
    out = torch.zeros(40, 7)
    x = torch.zeros(25, 7)
    with pytest.raises(ArgumentError, match="cols"):
        _native.csr_sum_rows(ptr, sorted_cols + 25, x.numpy(), out.numpy(), 1)
    with pytest.raises(ArgumentError, match="ptr"):
        _native.csr_sum_rows(ptr[:-1], sorted_cols, x.numpy(), out.numpy(), 1)
    with pytest.raises(ArgumentError, match="C-contiguous"):
        _native.csr_sum_rows(ptr, sorted_cols, x.numpy(), torch.zeros(7, 40).T.numpy(), 1)
    with pytest.raises(ArgumentError, match="float32 or float64"):
        _native.csr_sum_rows(ptr, sorted_cols, x.numpy(), out.double().numpy(), 1)
    with pytest.raises(ArgumentError, match="row 40"):
        _native.csr_from_coo(torch.tensor([40]).numpy(), torch.tensor([0]).numpy(), 40)
    # A row count beyond the documented bound once aborted the process allocating its pointers.
    for n_rows in (2**26 + 1, 2**62, -1):
        with pytest.raises(ArgumentError, match="n_rows"):
            _native.csr_from_coo(torch.tensor([0]).numpy(), torch.tensor([0]).numpy(), n_rows)
