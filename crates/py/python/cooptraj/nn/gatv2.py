"""GATv2 attention from source to target nodes (Brody et al., "How Attentive are Graph Attention
Networks?"), the one configuration SPEC 4.4 uses, in plain PyTorch.

It is the layer that ``torch_geometric.nn.GATv2Conv((d, d), C, heads=H, concat=True,
edge_dim=E, add_self_loops=False)`` computes, with the same parameters under the same names
(``lin_l``, ``lin_r``, ``att``, ``lin_edge``, ``bias``), the same initialisation drawn in the
same order from torch's generator, and the same values within float rounding. cooptraj no longer
imports PyG for it (README, "Dependencies"); ``tests/nn/test_gatv2.py`` checks it against outputs
and gradients that PyG 2.8.1 computed (a committed fixture) and against PyG itself where PyG
imports. For an edge ``j -> i`` with feature ``e``, per head::

    z_ij  = LeakyReLU_0.2(lin_r(x_i) + lin_l(x_j) + lin_edge(e))      # [C]
    s_ij  = att . z_ij
    a_ij  = exp(s_ij - max_k s_ik) / (sum_k exp(s_ik - max_k s_ik) + 1e-16)
    out_i = concat_heads(sum_j a_ij lin_l(x_j)) + bias

The max is taken without gradient (it cancels in ``a_ij``); a target without incoming edges
gets ``out_i = bias``. The Rust engine computes the same (``crates/infer/src/fusion``)."""

from __future__ import annotations

import math
from typing import Optional, Tuple, Union

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["GATv2Conv", "segment_softmax"]


def _glorot_(weight: Tensor) -> None:
    """U(-a, a) with a = sqrt(6 / (fan_in + fan_out)) over the last two dimensions."""
    a = math.sqrt(6.0 / (weight.size(-2) + weight.size(-1)))
    with torch.no_grad():
        weight.uniform_(-a, a)


class _GlorotLinear(nn.Linear):
    """``nn.Linear`` with a Glorot-uniform weight and, if any, a bias from U(+-1/sqrt(in)), drawn
    in that order (weight, then bias)."""

    def reset_parameters(self) -> None:
        _glorot_(self.weight)
        if self.bias is not None:
            bound = 1.0 / math.sqrt(self.in_features)
            with torch.no_grad():
                self.bias.uniform_(-bound, bound)


def segment_softmax(scores: Tensor, index: Tensor, num_segments: int) -> Tensor:
    """Softmax of ``scores`` [E, H] over the edges that share ``index`` [E] (values in
    ``0..num_segments``), per column: max-subtracted (the max without gradient) and ``+ 1e-16``
    in the denominator. Empty segments take no part."""
    heads = scores.shape[1]
    rows = index.unsqueeze(1).expand(-1, heads)
    peak = scores.new_zeros(num_segments, heads)
    peak = peak.scatter_reduce(0, rows, scores.detach(), reduce="amax", include_self=False)
    e = (scores - peak.index_select(0, index)).exp()
    total = e.new_zeros(num_segments, heads).index_add(0, index, e) + 1e-16
    return e / total.index_select(0, index)


class GATv2Conv(nn.Module):
    """GATv2 from ``in_channels = (d_src, d_dst)`` features to ``heads * out_channels``
    (concatenated heads), with ``edge_dim`` edge features, no self loops and separate source and
    target projections. ``dropout`` (0 <= p < 1) drops attention coefficients in training mode.

    The settings the exporter records (``concat``, ``negative_slope``, ``add_self_loops``,
    ``share_weights``, ``residual``) are attributes with the one value this layer implements."""

    concat = True
    negative_slope = 0.2
    add_self_loops = False
    share_weights = False
    residual = False

    def __init__(
        self,
        in_channels: Tuple[int, int],
        out_channels: int,
        heads: int,
        edge_dim: int,
        dropout: float = 0.0,
    ) -> None:
        super().__init__()
        d_src, d_dst = in_channels
        if min(d_src, d_dst, out_channels, heads, edge_dim) < 1:
            raise ValueError(
                f"GATv2Conv: in_channels {in_channels}, out_channels {out_channels}, heads "
                f"{heads} and edge_dim {edge_dim} must all be >= 1"
            )
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"GATv2Conv: dropout {dropout} must lie in [0, 1)")
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.heads = heads
        self.edge_dim = edge_dim
        self.dropout = dropout
        width = heads * out_channels
        # Registration order as PyG's, so the state dict lists the same keys in the same order.
        self.lin_l = _GlorotLinear(d_src, width)
        self.lin_r = _GlorotLinear(d_dst, width)
        self.att = nn.Parameter(torch.empty(1, heads, out_channels))
        self.lin_edge = _GlorotLinear(edge_dim, width, bias=False)
        self.bias = nn.Parameter(torch.empty(width))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Glorot weights, U(+-1/sqrt(in)) projection biases, zero output bias; the projections
        were drawn once already at construction, as PyG does, so the generator advances alike."""
        self.lin_l.reset_parameters()
        self.lin_r.reset_parameters()
        self.lin_edge.reset_parameters()
        _glorot_(self.att)
        with torch.no_grad():
            self.bias.zero_()

    def forward(
        self,
        x: Tuple[Tensor, Tensor],
        edge_index: Tensor,
        edge_attr: Tensor,
        return_attention_weights: Optional[bool] = None,
    ) -> Union[Tensor, Tuple[Tensor, Tuple[Tensor, Tensor]]]:
        """``x = (x_src [S, d_src], x_dst [T, d_dst])``; ``edge_index`` int64 [2, E] (row 0
        source in ``0..S``, row 1 target in ``0..T``); ``edge_attr`` [E, edge_dim]. Returns
        [T, heads * out_channels], and with ``return_attention_weights`` also
        ``(edge_index, alpha [E, heads])``."""
        x_src, x_dst = x
        h, c = self.heads, self.out_channels
        src, dst = edge_index[0], edge_index[1]
        value = self.lin_l(x_src).view(-1, h, c)
        query = self.lin_r(x_dst).view(-1, h, c)
        value_j = value.index_select(0, src)  # gathered once, for the score and the message
        z = query.index_select(0, dst) + value_j
        z = z + self.lin_edge(edge_attr).view(-1, h, c)
        scores = (F.leaky_relu(z, self.negative_slope) * self.att).sum(-1)
        alpha = segment_softmax(scores, dst, x_dst.shape[0])
        alpha = F.dropout(alpha, p=self.dropout, training=self.training)
        message = value_j * alpha.unsqueeze(-1)
        out = message.new_zeros(x_dst.shape[0], h, c).index_add(0, dst, message)
        out = out.view(-1, h * c) + self.bias
        if return_attention_weights:
            return out, (edge_index, alpha)
        return out

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, heads={self.heads}"
