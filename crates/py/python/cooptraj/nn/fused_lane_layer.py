"""One whole LaneConv layer of the fast form on the CPU as a single native kernel, forward and
backward (``_native.lane_conv_layer_forward`` / ``lane_conv_layer_backward``,
``infer::lane_conv_layer``):

    t = [x | A_1 x | ... | A_R x] @ W_stack^T;  y = ReLU(GN_2(ReLU(GN_1(t)) @ W_2^T) + x)

The same values as the composition of :func:`~cooptraj.nn.stacked_lane_conv.stacked_product`,
``layer_norm``, ``ReLU``, the ``W_2`` product and the residual (float rounding aside), with one
native call each way instead of about a dozen torch operations over ``[N, d]`` arrays: the rest
of the layer runs on each block of rows while it is in cache. CPU float32 / float64 only
(:func:`~cooptraj.nn.stacked_lane_conv.form_for` says ``"native"``)."""

from __future__ import annotations

from typing import Any, Optional, Tuple

import torch
from torch import Tensor, nn

from .. import _native
from .stacked_lane_conv import LaneGraph, _stacked_t, form_for

__all__ = ["lane_conv_layer"]


class _NativeLayer(torch.autograd.Function):
    """The fused layer; saves ``x``, the weights, ``y`` and the kernel's ``t``, ``v`` and row
    statistics for the backward."""

    @staticmethod
    def forward(
        ctx: Any,
        x: Tensor,
        w: Tensor,
        w2: Tensor,
        norms: Tensor,
        graph: LaneGraph,
        eps: float,
    ) -> Tensor:
        s = graph.slots
        x, w = x.detach().contiguous(), w.detach().contiguous()
        w2, norms = w2.detach().contiguous(), norms.detach().contiguous()
        n, d = x.shape
        y, t, v = (x.new_empty(n, d) for _ in range(3))
        stats = x.new_empty(n, 4)
        ptr, cols = graph.forward_csr
        _native.lane_conv_layer_forward(
            ptr.numpy(),
            cols.numpy(),
            s,
            x.numpy(),
            _stacked_t(w, s).contiguous().numpy(),
            w2.numpy(),
            norms.numpy(),
            eps,
            y.numpy(),
            t.numpy(),
            v.numpy(),
            stats.numpy(),
            torch.get_num_threads(),
        )
        ctx.save_for_backward(x, w, w2, norms, y, t, v, stats)
        ctx.graph, ctx.eps = graph, eps
        return y

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> Tuple[Optional[Tensor], ...]:
        x, w, w2, norms, y, t, v, stats = ctx.saved_tensors
        gx = x.new_empty(x.shape) if ctx.needs_input_grad[0] else None
        gw_t = w.new_empty(w.shape[1], w.shape[0]) if ctx.needs_input_grad[1] else None
        gw2, gnorms = torch.empty_like(w2), torch.empty_like(norms)
        ptr, cols = ctx.graph.backward_csr
        _native.lane_conv_layer_backward(
            ptr.numpy(),
            cols.numpy(),
            ctx.graph.slots,
            grad.contiguous().numpy(),
            x.numpy(),
            y.numpy(),
            t.numpy(),
            v.numpy(),
            stats.numpy(),
            w.numpy(),
            w2.numpy(),
            norms.numpy(),
            ctx.eps,
            None if gx is None else gx.numpy(),
            None if gw_t is None else gw_t.numpy(),
            gw2.numpy(),
            gnorms.numpy(),
            torch.get_num_threads(),
        )
        return gx, None if gw_t is None else gw_t.T, gw2, gnorms, None, None


def lane_conv_layer(
    x: Tensor,
    w: Tensor,
    w2: Tensor,
    norm1: nn.GroupNorm,
    norm2: nn.GroupNorm,
    graph: LaneGraph,
) -> Tensor:
    """``ReLU(GN_2(ReLU(GN_1(stacked product of x, w)) @ w2^T) + x)``, differentiable in ``x``,
    the stacked weights ``w`` (``[S * d, d]``, ``nn.Linear`` layout over ``graph.used``), ``w2``
    (``[d, d]``) and both GroupNorms' weights and biases. ``x`` is a CPU float32/float64
    ``[N, d]`` tensor with ``N = graph.num_nodes >= 1``; both norms are ``GroupNorm(1, d)`` with
    one ``eps``."""
    if form_for(x.device, x.dtype) != "native":
        raise ValueError(f"the fused layer takes CPU float32/float64, not {x.device} {x.dtype}")
    if x.dim() != 2 or x.shape[0] != graph.num_nodes or x.shape[0] == 0:
        raise ValueError(f"x {tuple(x.shape)} for a LaneGraph of {graph.num_nodes} nodes")
    if norm1.num_groups != 1 or norm2.num_groups != 1 or norm1.eps != norm2.eps:
        raise ValueError("the fused layer takes two GroupNorm(1, d) with one eps")
    norms = torch.stack([norm1.weight, norm1.bias, norm2.weight, norm2.bias])
    return _NativeLayer.apply(x, w, w2, norms, graph, float(norm1.eps))
