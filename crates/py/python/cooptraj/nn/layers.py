"""The building blocks of SPEC section 4: the actor TCN, the node encoders, LaneConv blocks and
the GATv2 fusion layers. GN is ``GroupNorm(1, C)`` with eps 1e-5 throughout."""

from __future__ import annotations

from typing import List, Optional, Sequence

import torch
from torch import Tensor, nn
from torch_geometric.nn import GATv2Conv

__all__ = ["ActorTCN", "FusionModule", "LaneConvBlock", "NodeEncoder", "gn"]


def gn(channels: int) -> nn.GroupNorm:
    """GroupNorm(1, C), eps 1e-5: on [N, C] per node over C; on [N, C, L] over C * L jointly."""
    return nn.GroupNorm(1, channels, eps=1e-5)


def _norm(norm: nn.GroupNorm, x: Tensor) -> Tensor:
    """GroupNorm that also accepts zero rows (a batch without lane, path or actor nodes)."""
    return norm(x) if x.shape[0] else x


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

    def forward(self, x: Tensor) -> Tensor:
        return _norm(self.norm, self.fc2(torch.relu(self.fc1(x))))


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
    like the edge arrays."""

    def __init__(self, d: int, relation_names: Sequence[str], layers: int) -> None:
        super().__init__()
        self.relation_names = list(relation_names)
        self.ctr = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.rel = nn.ModuleList(
            nn.ModuleDict({r: nn.Linear(d, d, bias=False) for r in relation_names})
            for _ in range(layers)
        )
        self.norm1 = nn.ModuleList(gn(d) for _ in range(layers))
        self.out = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm2 = nn.ModuleList(gn(d) for _ in range(layers))

    def forward(self, x: Tensor, edges: Sequence[Tensor]) -> Tensor:
        """``edges[r]`` is the int64 [2, E] index of relation ``r`` (row 0 source, row 1 target)."""
        for ctr, rel, norm1, out, norm2 in zip(
            self.ctr, self.rel, self.norm1, self.out, self.norm2
        ):
            t = ctr(x)
            for name, e in zip(self.relation_names, edges):
                if e.shape[1]:
                    t = t.index_add(0, e[1], rel[name](x[e[0]]))
            y = torch.relu(_norm(norm1, t))
            y = _norm(norm2, out(y))
            x = torch.relu(y + x)
        return x


class FusionModule(nn.Module):
    """SPEC 4.4: ``layers`` fusion layers from source to target nodes, each
    ``a = GATv2Conv((x_src, x_dst))`` (8 x 32 concatenated, no self loops);
    ``h = W_self x_dst + a``; ``h = ReLU(GN(h))``; ``h = GN(W_2 h)``; ``x_dst = ReLU(h + x_dst)``.
    A target without incoming edges gets ``a = bias``."""

    def __init__(self, d: int, heads: int, head_dim: int, edge_dim: int, layers: int) -> None:
        super().__init__()
        self.att = nn.ModuleList(
            GATv2Conv(
                (d, d),
                head_dim,
                heads=heads,
                concat=True,
                edge_dim=edge_dim,
                add_self_loops=False,
            )
            for _ in range(layers)
        )
        self.self_proj = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm1 = nn.ModuleList(gn(d) for _ in range(layers))
        self.out = nn.ModuleList(nn.Linear(d, d, bias=False) for _ in range(layers))
        self.norm2 = nn.ModuleList(gn(d) for _ in range(layers))

    def forward(
        self, x_src: Tensor, x_dst: Tensor, edge_index: Tensor, edge_attr: Tensor
    ) -> Tensor:
        if x_dst.shape[0] == 0:
            return x_dst
        for att, self_proj, norm1, out, norm2 in zip(
            self.att, self.self_proj, self.norm1, self.out, self.norm2
        ):
            a = att((x_src, x_dst), edge_index, edge_attr)
            h = torch.relu(norm1(self_proj(x_dst) + a))
            h = norm2(out(h))
            x_dst = torch.relu(h + x_dst)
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
