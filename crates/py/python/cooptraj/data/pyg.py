"""PyTorch Geometric view of cooptraj graphs (imports torch and torch_geometric)."""

from __future__ import annotations

from typing import Any, List, Mapping, Tuple

from ..dependencies import import_optional
from .tensors import to_torch

HeteroData = import_optional(
    "torch_geometric.data", "pyg", "cooptraj.to_hetero_data (the torch_geometric view)"
).HeteroData

__all__ = ["CoopHeteroData", "NODE_TYPES", "EDGE_TYPES", "to_hetero_data"]

#: Node types of the heterogeneous graph.
NODE_TYPES = ("actor", "lane", "path", "traj")

#: (array name, (source type, relation, target type)) of every edge set; the fusion relations
#: are named after the fusion modules.
EDGE_TYPES: List[Tuple[str, Tuple[str, str, str]]] = (
    [(f"lane_{d}{k}", ("lane", f"{d}{k}", "lane")) for d in ("pre", "suc") for k in range(6)]
    + [("lane_left", ("lane", "left", "lane")), ("lane_right", ("lane", "right", "lane"))]
    + [(f"path_{d}{k}", ("path", f"{d}{k}", "path")) for d in ("pre", "suc") for k in range(4)]
    + [
        ("edge_l2p", ("lane", "l2p", "path")),
        ("edge_p2a", ("path", "p2a", "actor")),
        ("edge_a2l", ("actor", "a2l", "lane")),
        ("edge_t2l", ("traj", "t2l", "lane")),
        ("edge_l2a", ("lane", "l2a", "actor")),
        ("edge_a2a", ("actor", "a2a", "actor")),
        ("edge_t2a", ("traj", "t2a", "actor")),
    ]
)


class CoopHeteroData(HeteroData):
    """``HeteroData`` whose ``owner_index`` (path and traj nodes → actor) is shifted by the
    actor count when PyG batches graphs; every ``edge_index`` shifts as usual."""

    def __inc__(self, key: str, value: Any, store: Any = None, *args: Any, **kwargs: Any) -> Any:
        if key == "owner_index":
            return self["actor"].num_nodes
        return super().__inc__(key, value, store, *args, **kwargs)


def to_hetero_data(arrays: Mapping[str, Any]) -> CoopHeteroData:
    """A sample or batch as a :class:`CoopHeteroData` with node types actor, lane, path and traj
    and one edge type per edge set (``edge_index``, plus ``edge_attr`` where the set has
    features). ``torch_geometric.data.Batch.from_data_list`` batches these with every index
    shifted, as ``cooptraj.collate`` does."""
    t = to_torch(arrays)
    data = CoopHeteroData()
    a, lane, p, tr = data["actor"], data["lane"], data["path"], data["traj"]
    a.num_nodes = int(t["actor_pos"].shape[0])
    a.pos, a.seq, a.is_aoi, a.kind = (
        t["actor_pos"],
        t["actor_seq"],
        t["actor_is_aoi"],
        t["actor_kind"],
    )
    a.gt_future, a.gt_valid = t["gt_future"], t["gt_valid"]
    lane.num_nodes = int(t["lane_ctr"].shape[0])
    lane.ctr, lane.vec, lane.turn = t["lane_ctr"], t["lane_vec"], t["lane_turn"]
    lane.control, lane.intersect = t["lane_control"], t["lane_intersect"]
    p.num_nodes = int(t["path_pos"].shape[0])
    p.pos, p.vec, p.owner_index = t["path_pos"], t["path_vec"], t["path_owner"]
    tr.num_nodes = int(t["traj_pos"].shape[0])
    tr.pos, tr.t, tr.owner_index = t["traj_pos"], t["traj_t"], t["traj_owner"]
    for name, edge_type in EDGE_TYPES:
        store = data[edge_type]
        store.edge_index = t[name]
        if f"{name}_attr" in t:
            store.edge_attr = t[f"{name}_attr"]
    origin, rotation = t["origin"], t["rotation"]
    data.origin = origin.unsqueeze(0) if origin.dim() == 1 else origin
    data.rotation = rotation.unsqueeze(0) if rotation.dim() == 2 else rotation
    return data
