"""The LaneConv product of the fast form, ``t = [x | A_1 x | ... | A_R x] @ W_stack^T``, with its
own backward, in two implementations of the same sums:

- ``"native"``: the fused Rust kernel (``_native.lane_conv_forward`` / ``lane_conv_backward``,
  ``infer::stacked_lane_conv``): aggregation and product in cache-sized row blocks, so the
  ``[N, S * d]`` aggregate never reaches main memory. CPU tensors of float32 or float64.
- ``"torch"``: pure PyTorch, on any device and dtype (CUDA, half precision): per block of nodes,
  a sparse CSR product (``torch.sparse.mm``) into the block's aggregate, then one matmul.

:func:`form_for` says which one a tensor gets. Both run over a :class:`LaneGraph`, built once
per batch and shared by every layer of MapNet and L2L. Backward, with ``g = dL/dt`` and
``P = A^T g`` (per source node and slot, the sum of the gradients of its targets):
``dL/dx = P @ W_stack`` and ``dL/dW_stack^T = x^T P``; no ``[N, S * d]`` array is stored."""

from __future__ import annotations

import warnings
from typing import Any, Dict, List, Optional, Sequence, Tuple

import torch
from torch import Tensor

from .. import _native

__all__ = ["FORMS", "LaneGraph", "NATIVE_DTYPES", "form_for", "stacked_product"]

#: The implementations of the stacked product.
FORMS = ("native", "torch")

#: The dtypes of the native kernel.
NATIVE_DTYPES = (torch.float32, torch.float64)

#: Bytes of one block's aggregate ``[B, S * d]`` in the torch form (32 MiB: few, large sparse
#: products; the native kernel picks its own cache-sized blocks).
_BLOCK_BYTES = 1 << 25


def form_for(device: torch.device, dtype: torch.dtype) -> str:
    """``"native"`` where the native kernel runs (CPU, float32 or float64), else ``"torch"``."""
    return "native" if device.type == "cpu" and dtype in NATIVE_DTYPES else "torch"


def _csr_native(rows: Tensor, cols: Tensor, n_rows: int) -> Tuple[Tensor, Tensor]:
    ptr, sorted_cols = _native.csr_from_coo(rows.numpy(), cols.numpy(), n_rows)
    return torch.from_numpy(ptr), torch.from_numpy(sorted_cols)


def _csr_torch(rows: Tensor, cols: Tensor, n_rows: int) -> Tuple[Tensor, Tensor]:
    """The same CSR as the native counting sort (a row keeps its entries in input order), in
    torch operations on the indices' device."""
    order = torch.argsort(rows, stable=True)
    ptr = torch.zeros(n_rows + 1, dtype=torch.int64, device=rows.device)
    ptr[1:] = torch.bincount(rows, minlength=n_rows).cumsum(0)
    return ptr, cols[order]


_Block = Tuple[int, int, Tensor]  # first node, end node, the block's sparse CSR operator


class LaneGraph:
    """The relations of a LaneConv block as two stacked 0/1 operators, prepared once per batch.

    Slot 0 is the centre (identity) and slot ``1 + r`` relation ``r``. The forward operator has
    row ``u * S + s`` and column ``v`` for each edge ``u <- v`` of slot ``s`` (``S = 1 + R``), so
    that ``(A x).view(N, S * d)`` is ``[x | A_1 x | ... | A_R x]``; the backward operator is its
    transpose, rows ``v * S + s`` and columns ``u``. Their CSR index arrays live on the edges'
    device (built by the native counting sort on the CPU, by a stable sort elsewhere)."""

    def __init__(self, edges: Sequence[Tensor], num_nodes: int) -> None:
        self.edges = list(edges)
        self.num_nodes = n = int(num_nodes)
        #: The relations with edges, in order: only they get slots (and gradients, as in the
        #: plain form, where a relation without edges leaves its weight's gradient None).
        self.used = [r for r, e in enumerate(self.edges) if e.shape[1]]
        self.slots = s = 1 + len(self.used)
        device = self.edges[0].device if self.edges else torch.device("cpu")
        node = torch.arange(n, dtype=torch.int64, device=device)
        kept = [self.edges[r] for r in self.used]
        tgt = torch.cat([node * s] + [e[1] * s + (1 + i) for i, e in enumerate(kept)])
        src = torch.cat([node * s] + [e[0] * s + (1 + i) for i, e in enumerate(kept)])
        others = torch.cat([node] + [e[0] for e in kept])
        targets = torch.cat([node] + [e[1] for e in kept])
        csr = _csr_native if device.type == "cpu" else _csr_torch
        self.forward_csr = csr(tgt, others, n * s)
        self.backward_csr = csr(src, targets, n * s)
        self._blocks: Dict[Tuple[torch.dtype, int], Tuple[List[_Block], List[_Block]]] = {}

    def blocks(self, dtype: torch.dtype, d: int) -> Tuple[List[_Block], List[_Block]]:
        """The torch form's forward and backward operators, cut into blocks of whole nodes of
        ``_BLOCK_BYTES`` of aggregate at width ``d`` (built on first use)."""
        key = (dtype, d)
        if key not in self._blocks:
            item = torch.empty((), dtype=dtype).element_size()
            rows = max(16, _BLOCK_BYTES // (self.slots * d * item))
            self._blocks[key] = (
                self._cut(*self.forward_csr, rows, dtype),
                self._cut(*self.backward_csr, rows, dtype),
            )
        return self._blocks[key]

    def _cut(self, ptr: Tensor, cols: Tensor, rows: int, dtype: torch.dtype) -> List[_Block]:
        n, s = self.num_nodes, self.slots
        out: List[_Block] = []
        bounds = ptr[:: rows * s].tolist() + [int(ptr[-1])]
        for i, first in enumerate(range(0, n, rows)):
            end = min(n, first + rows)
            a, z = bounds[i], bounds[i + 1]
            crow = ptr[first * s : end * s + 1] - a
            ones = torch.ones(z - a, dtype=dtype, device=ptr.device)
            with warnings.catch_warnings():  # "sparse CSR support is in beta": it is what we use
                warnings.filterwarnings("ignore", message="Sparse CSR tensor support")
                op = torch.sparse_csr_tensor(
                    crow, cols[a:z], ones, ((end - first) * s, n), check_invariants=False
                )
            out.append((first, end, op))
        return out


def _stacked_t(w: Tensor, slots: int) -> Tensor:
    """The stacked weights ``w`` (``[S * d_out, d_in]``) as ``[S * d_in, d_out]``: block ``s``
    is the transpose of ``W_s``."""
    d_out, d_in = w.shape[0] // slots, w.shape[1]
    return w.view(slots, d_out, d_in).transpose(1, 2).reshape(slots * d_in, d_out)


def _check(x: Tensor, w: Tensor, graph: LaneGraph) -> None:
    if x.shape[0] != graph.num_nodes or w.shape[0] % graph.slots:
        raise ValueError(
            f"LaneGraph of {graph.num_nodes} nodes, {graph.slots} slots: "
            f"x {tuple(x.shape)}, w {tuple(w.shape)}"
        )


def _backward_buffers(
    ctx: Any, grad: Tensor
) -> Tuple[Tensor, Tensor, LaneGraph, Tensor, Optional[Tensor], Optional[Tensor]]:
    """What a backward reads (``x``, ``w``, the graph, ``grad`` contiguous) and the gradients it
    writes: ``gx`` [N, d_in] and ``gw_t`` [d_in, S * d_out] (zeros), each only if needed."""
    x, w = ctx.saved_tensors
    gx = x.new_empty(x.shape) if ctx.needs_input_grad[0] else None
    gw_t = w.new_zeros(w.shape[1], w.shape[0]) if ctx.needs_input_grad[1] else None
    return x, w, ctx.graph, grad.contiguous(), gx, gw_t


class _NativeProduct(torch.autograd.Function):
    """The native fused kernel, forward and backward (GIL released, torch's thread count)."""

    @staticmethod
    def forward(ctx: Any, x: Tensor, w: Tensor, graph: LaneGraph) -> Tensor:
        _check(x, w, graph)
        s = graph.slots
        x, w = x.detach().contiguous(), w.detach().contiguous()
        out = x.new_empty(x.shape[0], w.shape[0] // s)
        ptr, cols = graph.forward_csr
        w_t = _stacked_t(w, s).contiguous()
        threads = torch.get_num_threads()
        _native.lane_conv_forward(
            ptr.numpy(), cols.numpy(), s, x.numpy(), w_t.numpy(), out.numpy(), threads
        )
        ctx.save_for_backward(x, w)
        ctx.graph = graph
        return out

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> Tuple[Optional[Tensor], Optional[Tensor], None]:
        x, w, graph, grad, gx, gw_t = _backward_buffers(ctx, grad)
        s = graph.slots
        ptr, cols = graph.backward_csr
        _native.lane_conv_backward(
            ptr.numpy(),
            cols.numpy(),
            s,
            grad.numpy(),
            x.numpy(),
            w.numpy(),
            None if gx is None else gx.numpy(),
            None if gw_t is None else gw_t.numpy(),
            torch.get_num_threads(),
        )
        return gx, None if gw_t is None else gw_t.T.contiguous(), None


class _TorchProduct(torch.autograd.Function):
    """The pure-PyTorch form: block by block, a sparse CSR product into the block's aggregate,
    then one matmul; the backward the same over the transposed operator."""

    @staticmethod
    def forward(ctx: Any, x: Tensor, w: Tensor, graph: LaneGraph) -> Tensor:
        _check(x, w, graph)
        s, d_in = graph.slots, w.shape[1]
        x = x.detach().contiguous()
        fwd, _ = graph.blocks(x.dtype, d_in)
        w_t = _stacked_t(w.detach(), s)
        out = x.new_empty(x.shape[0], w.shape[0] // s)
        for first, end, op in fwd:
            z = torch.sparse.mm(op, x).view(end - first, s * d_in)
            torch.mm(z, w_t, out=out[first:end])
        ctx.save_for_backward(x, w.detach())
        ctx.graph = graph
        return out

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> Tuple[Optional[Tensor], Optional[Tensor], None]:
        x, w, graph, grad, gx, gw_t = _backward_buffers(ctx, grad)
        s, d_out = graph.slots, w.shape[0] // graph.slots
        _, bwd = graph.blocks(grad.dtype, d_out)
        for first, end, op in bwd:
            p = torch.sparse.mm(op, grad).view(end - first, s * d_out)
            if gx is not None:
                torch.mm(p, w, out=gx[first:end])
            if gw_t is not None:
                gw_t.addmm_(x[first:end].T, p)
        return gx, None if gw_t is None else gw_t.T.contiguous(), None


def stacked_product(x: Tensor, w: Tensor, graph: LaneGraph, form: Optional[str] = None) -> Tensor:
    """``[x | A_1 x | ... | A_R x] @ w^T`` for the stacked weights ``w`` (``[S * d_out, d_in]``,
    ``nn.Linear`` layout, ``[W_ctr; W_1; ...]`` over ``graph.used``), differentiable in ``x`` and
    ``w``; ``form`` (default :func:`form_for` of ``x``) picks the implementation."""
    form = form or form_for(x.device, x.dtype)
    if form not in FORMS:
        raise ValueError(f"unknown form {form!r}; one of {FORMS}")
    if form == "native" and form_for(x.device, x.dtype) != "native":
        raise ValueError(f"the native kernel takes CPU float32/float64, not {x.device} {x.dtype}")
    product = _NativeProduct if form == "native" else _TorchProduct
    return product.apply(x, w, graph)
