"""The building blocks of SPEC section 4: the actor TCN, the node encoders, LaneConv blocks and
the GATv2 fusion layers. GN is ``GroupNorm(1, C)`` with eps 1e-5 throughout."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch_geometric.nn import GATv2Conv

from cooptraj import _native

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
IMPLS = ("fast", "plain")


def _row_norm(norm: nn.GroupNorm, x: Tensor) -> Tensor:
    """``GroupNorm(1, C)`` of [N, C] rows, computed as the identical ``layer_norm`` over C with
    the GroupNorm's per-channel weight and bias: the same values, and on the CPU a backward
    several times faster than ``native_group_norm_backward`` for many short rows."""
    assert norm.num_groups == 1 and x.dim() == 2
    return F.layer_norm(x, (x.shape[1],), norm.weight, norm.bias, norm.eps)


def _norm(norm: nn.GroupNorm, x: Tensor, impl: str = "plain") -> Tensor:
    """GroupNorm that also accepts zero rows (a batch without lane, path or actor nodes). With
    ``impl="fast"``, [N, C] rows go through the identical ``layer_norm`` (:func:`_row_norm`)."""
    if not x.shape[0]:
        return x
    if impl == "fast" and x.dim() == 2:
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


#: The dtypes of the fast LaneConv's native kernel; others take the plain form.
_FAST_DTYPES = (torch.float32, torch.float64)

_Block = Tuple[int, int, Tensor, Tensor]  # first node, end node, CSR ptr (from 0) and cols


class LaneGraph:
    """The relations of a LaneConv block, prepared once per batch for the fast LaneConv and shared
    by every layer of every block over the same edges (MapNet and L2L).

    Slot 0 is the centre (identity) and slot ``1 + r`` relation ``r``. The forward operator
    ``A`` has row ``u * S + s`` and column ``v`` for each edge ``u <- v`` of slot ``s``
    (``S = 1 + R``), so that ``(A x).view(N, S * d)`` is ``[x | A_1 x | ... | A_R x]``; the
    backward operator is its transpose with rows ``v * S + s`` and columns ``u``. Both are 0/1
    CSR patterns (built by the native counting sort, ``_native.csr_from_coo``), cut into blocks
    of whole nodes (``_BLOCK_BYTES`` of aggregate each), so that the ``[N, S * d]`` aggregate is
    never whole in memory."""

    def __init__(self, edges: Sequence[Tensor], num_nodes: int) -> None:
        self.edges = list(edges)
        self.num_nodes = n = int(num_nodes)
        #: The relations with edges, in order: only they get slots (and gradients, as in the
        #: plain form, where a relation without edges leaves its weight's gradient None).
        self.used = [r for r, e in enumerate(self.edges) if e.shape[1]]
        self.slots = s = 1 + len(self.used)
        node = torch.arange(n, dtype=torch.int64)
        kept = [self.edges[r] for r in self.used]
        tgt = [node * s] + [e[1] * s + (1 + i) for i, e in enumerate(kept)]
        src = [node * s] + [e[0] * s + (1 + i) for i, e in enumerate(kept)]
        others = [node] + [e[0] for e in kept]
        targets = [node] + [e[1] for e in kept]
        self._fwd = _csr(torch.cat(tgt), torch.cat(others), n * s)
        self._bwd = _csr(torch.cat(src), torch.cat(targets), n * s)
        self._blocks: Dict[Tuple[torch.dtype, int], Tuple[List[_Block], List[_Block]]] = {}

    def blocks(self, dtype: torch.dtype, d: int) -> Tuple[List[_Block], List[_Block]]:
        """The forward and backward CSR blocks for features of width ``d`` (built on first use)."""
        key = (dtype, d)
        if key not in self._blocks:
            rows = max(16, _BLOCK_BYTES // (self.slots * d * torch.finfo(dtype).bits // 8))
            self._blocks[key] = (
                _csr_blocks(*self._fwd, self.num_nodes, self.slots, rows),
                _csr_blocks(*self._bwd, self.num_nodes, self.slots, rows),
            )
        return self._blocks[key]


#: Bytes of one block's aggregate ``[B, S * d]``. Cache-sized blocks (2 MiB) lose on a loaded
#: 2-core machine, where each of the many small parallel regions waits for a descheduled thread;
#: 32 MiB (about 12 blocks for 48,000 lanes at d = 128) measured fastest there (BENCHMARKS.md).
_BLOCK_BYTES = 1 << 25


def _csr(rows: Tensor, cols: Tensor, n_rows: int) -> Tuple[Tensor, Tensor]:
    """Row pointers and column indices of the 0/1 matrix with entries ``(rows[i], cols[i])``;
    a row keeps its entries in input order."""
    ptr, sorted_cols = _native.csr_from_coo(rows.numpy(), cols.numpy(), n_rows)
    return torch.from_numpy(ptr), torch.from_numpy(sorted_cols)


def _csr_blocks(ptr: Tensor, cols: Tensor, n: int, slots: int, rows: int) -> List[_Block]:
    out: List[_Block] = []
    bounds = ptr[:: rows * slots].tolist() + [int(ptr[-1])]
    for i, first in enumerate(range(0, n, rows)):
        end = min(n, first + rows)
        a, z = bounds[i], bounds[i + 1]
        out.append((first, end, ptr[first * slots : end * slots + 1] - a, cols[a:z]))
    return out


def _sum_rows(block: _Block, x: Tensor, out: Tensor) -> None:
    """``out[r] = sum of x[c]`` over the columns ``c`` of the block's row ``r`` (native, in
    place, on torch's thread count)."""
    _, _, ptr, cols = block
    _native.csr_sum_rows(
        ptr.numpy(), cols.numpy(), x.detach().numpy(), out.numpy(), torch.get_num_threads()
    )


class _FastLaneConv(torch.autograd.Function):
    """``t = [x | A_1 x | ... | A_R x] @ W_stack_t`` block by block, where ``w`` is the
    vertical stack ``[W_ctr; W_1; ...; W_R]`` ([S * d_out, d_in], nn.Linear layout).

    Backward, with ``g = dL/dt`` and ``P = (A^T g).view(N, S * d)`` (per source node and slot,
    the sum of the gradients of its targets): ``dL/dx = P @ w`` and ``dL/dw = P^T @ x``, again
    block by block, so that no [N, S * d] array is ever stored. The aggregations are the native
    row sums; the products are torch's."""

    @staticmethod
    def forward(ctx: Any, x: Tensor, w: Tensor, graph: LaneGraph) -> Tensor:
        s, d_out, d_in = graph.slots, w.shape[0] // graph.slots, w.shape[1]
        if x.shape[0] != graph.num_nodes or w.shape[0] != s * d_out:
            raise ValueError(f"LaneGraph of {graph.num_nodes} nodes, {s} slots: x {tuple(x.shape)}")
        x = x.contiguous()
        fwd, _ = graph.blocks(x.dtype, d_in)
        w_t = w.view(s, d_out, d_in).transpose(1, 2).reshape(s * d_in, d_out)
        out = x.new_empty(x.shape[0], d_out)
        buf = x.new_empty(max(end - first for first, end, _, _ in fwd) * s * d_in)
        for block in fwd:
            first, end = block[0], block[1]
            z = buf[: (end - first) * s * d_in]
            _sum_rows(block, x, z.view(-1, d_in))
            torch.mm(z.view(end - first, s * d_in), w_t, out=out[first:end])
        ctx.save_for_backward(x, w)
        ctx.graph = graph
        return out

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> Tuple[Optional[Tensor], Optional[Tensor], None]:
        x, w = ctx.saved_tensors
        graph: LaneGraph = ctx.graph
        s, d_out = graph.slots, w.shape[0] // graph.slots
        _, bwd = graph.blocks(grad.dtype, d_out)
        grad = grad.contiguous()
        need_x, need_w = ctx.needs_input_grad[0], ctx.needs_input_grad[1]
        gx = x.new_empty(x.shape) if need_x else None
        # dL/dw accumulates transposed, [d_in, S * d_out] += x^T P: MKL runs this form about
        # 1.5x faster than P^T x into [S * d_out, d_in] (BENCHMARKS.md).
        gw_t = w.new_zeros(w.shape[1], w.shape[0]) if need_w else None
        buf = grad.new_empty(max(end - first for first, end, _, _ in bwd) * s * d_out)
        for block in bwd:
            first, end = block[0], block[1]
            p = buf[: (end - first) * s * d_out]
            _sum_rows(block, grad, p.view(-1, d_out))
            p = p.view(end - first, s * d_out)
            if gx is not None:
                torch.mm(p, w, out=gx[first:end])
            if gw_t is not None:
                gw_t.addmm_(x[first:end].T, p)
        return gx, None if gw_t is None else gw_t.T.contiguous(), None


class LaneConvBlock(nn.Module):
    """SPEC 4.3: ``layers`` LaneConv layers over ``relations`` edge sets, each
    ``t = W_ctr x + sum_r sum_(u<-v) W_r x_v``; ``y = ReLU(GN(t))``; ``y = GN(W_2 y)``;
    ``x = ReLU(y + x)``. No biases, no degree normalisation.

    ``relation_names`` name the weights (``pre0``, ..., ``left``), so the state dict keys read
    like the edge arrays.

    ``impl`` selects how ``t`` is computed (the same sums; float32 rounding aside, the same
    values): ``"fast"`` (the default) aggregates first, ``[x | A_1 x | ... | A_R x]``, and
    multiplies once by the stacked weights, block by block over a :class:`LaneGraph`;
    ``"plain"`` is the reference, a gather, a product and an ``index_add`` per relation."""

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
        if self.impl == "fast" and num_nodes > 0 and all(not e.is_cuda for e in edges):
            return LaneGraph(edges, num_nodes)
        return list(edges)

    def forward(self, x: Tensor, edges: Union[Sequence[Tensor], LaneGraph]) -> Tensor:
        """``edges[r]`` is the int64 [2, E] index of relation ``r`` (row 0 source, row 1 target),
        or a :class:`LaneGraph` of them (built once per batch and shared between blocks)."""
        if self.impl not in IMPLS:
            raise ValueError(f"LaneConvBlock.impl must be one of {IMPLS}")
        fast = self.impl == "fast" and x.shape[0] > 0 and not x.is_cuda and x.dtype in _FAST_DTYPES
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
                t = _FastLaneConv.apply(x, w, graph)
                y = torch.relu(_row_norm(norm1, t))
                y = _row_norm(norm2, out(y))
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
    fast LaneConv, and GroupNorm of [N, C] rows as ``layer_norm``) or ``"plain"`` (the
    reference PyG form: gather / product / ``index_add`` per relation, ``nn.GroupNorm``). The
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
        self.impl = "fast"

    def forward(
        self, x_src: Tensor, x_dst: Tensor, edge_index: Tensor, edge_attr: Tensor
    ) -> Tensor:
        if x_dst.shape[0] == 0:
            return x_dst
        for att, self_proj, norm1, out, norm2 in zip(
            self.att, self.self_proj, self.norm1, self.out, self.norm2
        ):
            a = att((x_src, x_dst), edge_index, edge_attr)
            h = torch.relu(_norm(norm1, self_proj(x_dst) + a, self.impl))
            h = _norm(norm2, out(h), self.impl)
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
