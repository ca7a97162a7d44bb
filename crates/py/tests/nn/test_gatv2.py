"""cooptraj's own GATv2 layer (cooptraj.nn.gatv2) against three independent truths: a per-edge
loop written from the formula, the outputs and gradients PyG 2.8.1 computed (the committed
fixture ``fixtures/gatv2_pyg.npz``, written by ``tools/gatv2_reference.py``), and PyG itself
where it imports (the floor leg of scripts/test.sh, which sets COOPTRAJ_REQUIRE_PYG=1)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Dict

import numpy as np
import pytest
import torch
from conftest import pyg_or_skip
from cooptraj.nn.gatv2 import GATv2Conv, segment_softmax

FIXTURE = Path(__file__).parent / "fixtures" / "gatv2_pyg.npz"


def _fixture() -> Dict[str, np.ndarray]:
    if not FIXTURE.exists():
        pytest.fail(f"{FIXTURE} is missing: write it with `python tools/gatv2_reference.py`")
    with np.load(FIXTURE) as f:
        return {k: f[k] for k in f.files}


def _cases(store: Dict[str, np.ndarray]) -> Dict[str, np.ndarray]:
    return {k.split("/")[0]: store[k] for k in store if k.endswith("/shape")}


def _layer(shape: np.ndarray) -> GATv2Conv:
    seed, d_src, d_dst, heads, c, e_dim = (int(v) for v in shape)
    torch.manual_seed(seed)
    return GATv2Conv((d_src, d_dst), c, heads=heads, edge_dim=e_dim)


def _run(conv: torch.nn.Module, store: Dict[str, np.ndarray], name: str) -> Dict[str, np.ndarray]:
    """Output, attention and gradients of ``sum(out * w)`` of ``conv`` in float64 on the case's
    inputs, named as in the fixture."""
    conv = conv.double()
    inputs = {
        k: torch.from_numpy(store[f"{name}/input/{k}"])
        for k in ("x_src", "x_dst", "edge_attr", "edge_index")
    }
    for k in ("x_src", "x_dst", "edge_attr"):
        inputs[k].requires_grad_()
    out, (_, alpha) = conv(
        (inputs["x_src"], inputs["x_dst"]),
        inputs["edge_index"],
        inputs["edge_attr"],
        return_attention_weights=True,
    )
    (out * torch.from_numpy(store[f"{name}/input/out_weight"])).sum().backward()
    got = {f"{name}/out": out.detach().numpy(), f"{name}/alpha": alpha.detach().numpy()}
    for k in ("x_src", "x_dst", "edge_attr"):
        got[f"{name}/grad/{k}"] = inputs[k].grad.numpy()
    for k, p in conv.named_parameters():
        got[f"{name}/grad/{k}"] = p.grad.numpy()
    return got


def test_the_initial_parameters_are_pygs_draws_bit_for_bit() -> None:
    store = _fixture()
    for name, shape in _cases(store).items():
        ours = _layer(shape).state_dict()
        theirs = [k for k in store if k.startswith(f"{name}/init/")]
        assert list(ours) == [k.split("/init/")[1] for k in theirs], name
        for key in theirs:
            np.testing.assert_array_equal(ours[key.split("/init/")[1]].numpy(), store[key])


def test_outputs_and_gradients_equal_pygs() -> None:
    store = _fixture()
    for name, shape in _cases(store).items():
        conv = _layer(shape)
        conv.load_state_dict(
            {
                k.split("/init/")[1]: torch.from_numpy(store[k])
                for k in store
                if k.startswith(f"{name}/init/")
            }
        )
        got = _run(conv, store, name)
        assert set(got) == {k for k in store if k.startswith(name) and "/init/" not in k} - {
            k for k in store if k.startswith(f"{name}/input/") or k == f"{name}/shape"
        }
        for key, value in got.items():
            np.testing.assert_allclose(value, store[key], rtol=1e-10, atol=1e-12, err_msg=key)
        # Target 0 has no incoming edge: its output is the bias.
        np.testing.assert_array_equal(got[f"{name}/out"][0], conv.bias.detach().numpy())


def test_one_edge_loop_from_the_formula() -> None:
    """A brute-force loop over targets and heads, written from the formula in the module's
    docstring, on a case with a target that has several edges, one with one and one with none."""
    torch.manual_seed(0)
    conv = GATv2Conv((3, 2), 2, heads=2, edge_dim=1).double()
    with torch.no_grad():
        conv.bias.normal_()
    x_src = torch.randn(4, 3, dtype=torch.float64)
    x_dst = torch.randn(3, 2, dtype=torch.float64)
    edges = torch.tensor([[0, 1, 3, 2], [1, 1, 1, 2]])
    attr = torch.randn(4, 1, dtype=torch.float64)
    got = conv((x_src, x_dst), edges, attr).detach()

    def lin(m: torch.nn.Linear, v: torch.Tensor) -> torch.Tensor:
        return m.weight.detach() @ v + (0 if m.bias is None else m.bias.detach())

    att = conv.att.detach()[0]
    for i in range(3):
        for h in range(2):
            cols = slice(2 * h, 2 * h + 2)
            scores, values = [], []
            for k in range(edges.shape[1]):
                j = int(edges[0, k])
                if int(edges[1, k]) != i:
                    continue
                z = (
                    lin(conv.lin_r, x_dst[i])
                    + lin(conv.lin_l, x_src[j])
                    + lin(conv.lin_edge, attr[k])
                )
                z = torch.where(z > 0, z, 0.2 * z)[cols]
                scores.append(float(att[h] @ z))
                values.append(lin(conv.lin_l, x_src[j])[cols])
            want = conv.bias.detach()[cols].clone()
            if scores:
                top = max(scores)
                weights = [math.exp(s - top) for s in scores]
                total = sum(weights) + 1e-16
                want += sum(w / total * v for w, v in zip(weights, values))
            torch.testing.assert_close(got[i, cols], want, rtol=1e-12, atol=1e-12)


def test_segment_softmax_sums_to_one_per_target_and_ignores_empty_ones() -> None:
    scores = torch.tensor([[1000.0, 0.0], [1001.0, -1.0], [-5.0, 3.0]], dtype=torch.float64)
    index = torch.tensor([2, 2, 0])
    a = segment_softmax(scores, index, 4)
    assert torch.isfinite(a).all()  # max-subtracted: no overflow at 1000
    torch.testing.assert_close(a[2], torch.ones(2, dtype=torch.float64))
    torch.testing.assert_close(a[0] + a[1], torch.ones(2, dtype=torch.float64))
    torch.testing.assert_close(a[1, 0] / a[0, 0], torch.tensor(math.e, dtype=torch.float64))


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="heads 0"):
        GATv2Conv((4, 4), 2, heads=0, edge_dim=3)
    with pytest.raises(ValueError, match=r"dropout 1.0 must lie in \[0, 1\)"):
        GATv2Conv((4, 4), 2, heads=1, edge_dim=3, dropout=1.0)


def test_live_pyg_parity_on_the_fixture_cases() -> None:
    pyg_conv = pyg_or_skip().nn.GATv2Conv
    store = _fixture()
    for name, shape in _cases(store).items():
        seed, d_src, d_dst, heads, c, e_dim = (int(v) for v in shape)
        torch.manual_seed(seed)
        theirs = pyg_conv(
            (d_src, d_dst), c, heads=heads, concat=True, edge_dim=e_dim, add_self_loops=False
        )
        ours = _layer(shape)
        for (k, a), (k2, b) in zip(ours.state_dict().items(), theirs.state_dict().items()):
            assert k == k2
            torch.testing.assert_close(a, b, rtol=0, atol=0)
        want, got = _run(theirs, store, name), _run(ours, store, name)
        for key in want:
            np.testing.assert_allclose(got[key], want[key], rtol=1e-10, atol=1e-12, err_msg=key)
