"""The building blocks of SPEC section 4: the actor TCN, the node encoders, LaneConv blocks and
the GATv2 fusion layers. GN is ``GroupNorm(1, C)`` with eps 1e-5 throughout."""

from __future__ import annotations

from typing import List, Optional, Sequence, Union

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from .fused_lane_layer import lane_conv_layer
from .gatv2 import GATv2Conv
from .stacked_lane_conv import LaneGraph, form_for, stacked_product

__all__ = [
    "IMPLS",
    "ActorTCN",
    "FusionModule",
    "LaneConvBlock",
    "LaneGraph",
    "NodeEncoder",
    "gn",
    "set_impl",
]


def gn(channels: int) -> nn.GroupNorm:
    """GroupNorm(1, C), eps 1e-5: on [N, C] per node over C; on [N, C, L] over C * L jointly."""
    return nn.GroupNorm(1, channels, eps=1e-5)


#: The implementations of the model's kernels (see :func:`set_impl`).
IMPLS = ("fast", "fast-torch", "plain")


def _row_norm(norm: nn.GroupNorm, x: Tensor) -> Tensor:
    """``GroupNorm(1, C)`` of [N, C] rows, computed as the identical ``layer_norm`` over C with
    the GroupNorm's per-channel weight and bias: the same values, and on the CPU a backward
    several times faster than ``native_group_norm_backward`` for many short rows."""
    assert norm.num_groups == 1 and x.dim() == 2
    return F.layer_norm(x, (x.shape[1],), norm.weight, norm.bias, norm.eps)


def _norm(norm: nn.GroupNorm, x: Tensor, impl: str = "plain") -> Tensor:
    """GroupNorm that also accepts zero rows (a batch without lane, path or actor nodes). With
    a fast ``impl``, [N, C] rows go through the identical ``layer_norm`` (:func:`_row_norm`)."""
    if not x.shape[0]:
        return x
    if impl != "plain" and x.dim() == 2:
        return _row_norm(norm, x)
    return norm(x)


class ActorTCN(nn.Module):
    """SPEC 4.1: three dilated Conv1d (kernel 3, 'same', no bias) 3 -> d/2 -> d -> d, each
    followed by GN and ReLU; the third adds a residual before its ReLU. Input [A, 3, 50]
    (dx, dy, valid); output [A, d, 50]."""

    def __init__(self, d: int, dilations: Sequence[int]) -> None:
        super().__init__()
        widths = [3, d // 2, d, d]
        self.convs = nn.ModuleList(
            nn.Conv1d(widths[i], widths[i + 1], 3, padding=k, dilation=k, bias=False)
            for i, k in enumerate(dilations)
        )
        self.norms = nn.ModuleList(gn(widths[i + 1]) for i in range(3))

    def forward(self, seq: Tensor) -> Tensor:
        x = seq
        for i, (conv, norm) in enumerate(zip(self.convs, self.norms)):
            y = _norm(norm, conv(x))
            x = torch.relu(y + x if i == 2 else y)
        return x


class _MLP(nn.Module):
    """Linear -> ReLU -> Linear (no bias) -> GN."""

    def __init__(self, n_in: int, d: int) -> None:
        super().__init__()
        self.fc1 = nn.Linear(n_in, d)
        self.fc2 = nn.Linear(d, d, bias=False)
        self.norm = gn(d)
        self.impl = "fast"

    def forward(self, x: Tensor) -> Tensor:
        return _norm(self.norm, self.fc2(torch.relu(self.fc1(x))), self.impl)


class NodeEncoder(nn.Module):
    """SPEC 4.2: ``x = ReLU(MLP_a(pos) + MLP_b(features))`` for lane (ctr; vec, turn, control,
    intersect) and path (pos; vec) nodes."""

    def __init__(self, n_pos: int, n_feat: int, d: int) -> None:
        super().__init__()
        self.pos = _MLP(n_pos, d)
        self.feat = _MLP(n_feat, d)

    def forward(self, pos: Tensor, feat: Tensor) -> Tensor:
        return torch.relu(self.pos(pos) + self.feat(feat))


class LaneConvBlock(nn.Module):
    """SPEC 4.3: ``layers`` LaneConv layers over ``relations`` edge sets, each
    ``t = W_ctr x + sum_r sum_(u<-v) W_r x_v``; ``y = ReLU(GN(t))``; ``y = GN(W_2 y)``;
    ``x = ReLU(y + x)``. No biases, no degree normalisation.

    ``relation_names`` name the weights (``pre0``, ..., ``left``), so the state dict keys read
    like the edge arrays.

    ``impl`` selects how ``t`` is computed (the same sums; float32 rounding aside, the same
    values): ``"fast"`` (the default) aggregates first, ``[x | A_1 x | ... | A_R x]``, and
    multiplies once by the stacked weights over a :class:`LaneGraph`
    (:func:`~cooptraj.nn.stacked_lane_conv.stacked_product`: the native fused kernel on CPU
    float32/float64, the pure-PyTorch form elsewhere); ``"fast-torch"`` is the same with the
    pure-PyTorch form everywhere; ``"plain"`` is the reference, a gather, a product and an
    ``index_add`` per relation. On CPU float32/float64, ``"fast"`` runs each whole layer as one
    native kernel (:func:`~cooptraj.nn.fused_lane_layer.lane_conv_layer`)."""

    def __init__(self, d: int, relation_names: Sequence[str], layers: int) -> None:
        super().__init__()
        self.relation_names = list(relation_names)
        self.impl = "fast"
        self.ctr = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.rel = nn.ModuleList(
            nn.ModuleDict({r: nn.Linear(d, d, bias=False) for r in relation_names})
            for _ in range(layers)
        )
        self.norm1 = nn.ModuleList(gn(d) for _ in range(layers))
        self.out = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm2 = nn.ModuleList(gn(d) for _ in range(layers))

    def prepare(self, edges: Sequence[Tensor], num_nodes: int) -> Union[List[Tensor], LaneGraph]:
        """What :meth:`forward` takes for ``edges`` over ``num_nodes`` nodes: a
        :class:`LaneGraph` for the fast implementation (build it once per batch and pass it to
        every block over the same edges), else the edge list."""
        if self.impl != "plain" and num_nodes > 0:
            return LaneGraph(edges, num_nodes)
        return list(edges)

    def forward(self, x: Tensor, edges: Union[Sequence[Tensor], LaneGraph]) -> Tensor:
        """``edges[r]`` is the int64 [2, E] index of relation ``r`` (row 0 source, row 1 target),
        or a :class:`LaneGraph` of them (built once per batch and shared between blocks)."""
        if self.impl not in IMPLS:
            raise ValueError(f"LaneConvBlock.impl must be one of {IMPLS}")
        fast = self.impl != "plain" and x.shape[0] > 0
        form = "torch" if self.impl == "fast-torch" else None
        # "fast" on the CPU: each layer is one native kernel (cooptraj.nn.fused_lane_layer).
        whole_layer = self.impl == "fast" and form_for(x.device, x.dtype) == "native"
        if isinstance(edges, LaneGraph):
            graph: Optional[LaneGraph] = edges
            edge_list = edges.edges
        else:
            edge_list = list(edges)
            graph = LaneGraph(edge_list, x.shape[0]) if fast else None
        if len(edge_list) != len(self.relation_names):
            raise ValueError(
                f"LaneConvBlock: {len(edge_list)} edge sets for relations {self.relation_names}"
            )
        for ctr, rel, norm1, out, norm2 in zip(
            self.ctr, self.rel, self.norm1, self.out, self.norm2
        ):
            if fast and graph is not None:
                names = [self.relation_names[r] for r in graph.used]
                w = torch.cat([ctr.weight] + [rel[n].weight for n in names])
                if whole_layer:
                    x = lane_conv_layer(x, w, out.weight, norm1, norm2, graph)
                    continue
                t = stacked_product(x, w, graph, form)
                # In place where autograd allows it (a layer norm keeps its input, not its
                # output): two fewer [N, d] arrays written and read per layer.
                y = torch.relu_(_row_norm(norm1, t))
                y = _row_norm(norm2, out(y))
                x = torch.relu_(y.add_(x))
            else:
                t = ctr(x)
                for name, e in zip(self.relation_names, edge_list):
                    if e.shape[1]:
                        t = t.index_add(0, e[1], rel[name](x[e[0]]))
                y = torch.relu(_norm(norm1, t))
                y = _norm(norm2, out(y))
                x = torch.relu(y + x)
        return x


def set_impl(model: nn.Module, impl: str) -> None:
    """Sets ``impl`` on every module of ``model`` that has one: ``"fast"`` (the default: the
    fast LaneConv, native on CPU float32/float64 and pure PyTorch elsewhere, and GroupNorm of
    [N, C] rows as ``layer_norm``), ``"fast-torch"`` (the same, the LaneConv in its pure-PyTorch
    form on every device) or ``"plain"`` (the
    reference form: gather / product / ``index_add`` per relation, ``nn.GroupNorm``). The
    parameters, state dict keys and, float32 rounding aside, the values are the same for both."""
    if impl not in IMPLS:
        raise ValueError(f"unknown implementation {impl!r}; one of {IMPLS}")
    for m in model.modules():
        if isinstance(m, (LaneConvBlock, _MLP, FusionModule)):
            m.impl = impl


class FusionModule(nn.Module):
    """SPEC 4.4: ``layers`` fusion layers from source to target nodes, each
    ``a = GATv2Conv((x_src, x_dst))`` (8 x 32 concatenated, no self loops);
    ``h = W_self x_dst + a``; ``h = ReLU(GN(h))``; ``h = GN(W_2 h)``; ``x_dst = ReLU(h + x_dst)``.
    A target without incoming edges gets ``a = bias``. With ``x_src`` None the sources are the
    targets (A2A), each layer reading them as the previous layer left them."""

    def __init__(self, d: int, heads: int, head_dim: int, edge_dim: int, layers: int) -> None:
        super().__init__()
        self.att = nn.ModuleList(
            GATv2Conv((d, d), head_dim, heads=heads, edge_dim=edge_dim) for _ in range(layers)
        )
        self.self_proj = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm1 = nn.ModuleList(gn(d) for _ in range(layers))
        self.out = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm2 = nn.ModuleList(gn(d) for _ in range(layers))
        self.impl = "fast"

    def forward(
        self, x_src: Optional[Tensor], x_dst: Tensor, edge_index: Tensor, edge_attr: Tensor
    ) -> Tensor:
        if x_dst.shape[0] == 0:
            return x_dst
        for att, self_proj, norm1, out, norm2 in zip(
            self.att, self.self_proj, self.norm1, self.out, self.norm2
        ):
            a = att((x_dst if x_src is None else x_src, x_dst), edge_index, edge_attr)
            if self.impl == "plain":
                h = torch.relu(_norm(norm1, self_proj(x_dst) + a))
                h = _norm(norm2, out(h))
                x_dst = torch.relu(h + x_dst)
            else:  # the same values, in place where autograd allows it (as in LaneConvBlock)
                h = torch.relu_(_norm(norm1, self_proj(x_dst).add_(a), self.impl))
                h = _norm(norm2, out(h), self.impl)
                x_dst = torch.relu_(h.add_(x_dst))
        return x_dst


def relation_edges(
    batch: dict, prefix: str, levels: int, extra: Optional[List[str]] = None
) -> List[Tensor]:
    """The edge indices of a LaneConv block: ``<prefix>_pre0..``, ``<prefix>_suc0..`` and any
    extra arrays (``lane_left``, ``lane_right``), in relation order."""
    names = [f"{prefix}_pre{k}" for k in range(levels)] + [
        f"{prefix}_suc{k}" for k in range(levels)
    ]
    names += extra or []
    return [batch[n] for n in names]
