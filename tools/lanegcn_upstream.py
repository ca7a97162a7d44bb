"""LaneGCN's own preprocessing, run from its checkout: :class:`LaneGCN` imports
uber-research/LaneGCN and argoverse/argoverse-api from the folders given and runs the data flow
of LaneGCN's ``preprocess_data.val()``/``modify()`` on one scene at a time (see
``tools/lanegcn_parity.py``, which sets numpy's threads to one before importing this, for what
is run, the recipe and the output).

Deviations from running LaneGCN verbatim (all outside the lane-graph computation):

* ``ArgoverseMap`` is replaced by a subclass whose ``__init__`` only builds the centerline index
  and the hallucinated-bbox index (argoverse-api's own ``build_centerline_index`` and
  ``build_hallucinated_lane_bbox_index``), because the driveable-area / ground-height rasters are
  not available. All query methods LaneGCN calls (``get_lane_ids_in_xy_bbox``,
  ``get_lane_segment_polygon``, ``city_lane_centerlines_dict``) are argoverse-api's, unmodified;
  only ``get_ground_height_at_xy`` returns NaN (the value the real one gives outside its raster).
  That z column is dropped by LaneGCN (``polygon[:, :2]``) and the polygon is never used in the
  graph. The subclass also records the ids passed to ``get_lane_segment_polygon``: LaneGCN calls
  it exactly once per kept lane, in its lane order, which is how the cropped lane ids (not
  returned by ``get_lane_graph``) are recovered.
* ``fractions.gcd`` (removed in Python 3.9, imported by ``lanegcn.py``/``layers.py``) is aliased
  to ``math.gcd`` so that ``lanegcn.config`` can be imported; nothing here uses it.
* ``gpu()`` is skipped in the ``modify()`` data flow: everything runs on CPU, with one thread.
* ``preprocess_data`` calls ``os.umask(0)`` at import; :class:`LaneGCN` restores the previous
  umask.
"""

from __future__ import annotations

import fractions
import math
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np

# Keys that preprocess_data.val() stores per scene.
STORE_KEYS = ["idx", "city", "feats", "ctrs", "orig", "theta", "rot"]
STORE_KEYS += ["gt_preds", "has_preds", "graph"]


class LaneGCN:
    """Imports LaneGCN and argoverse-api from their checkouts and runs LaneGCN's preprocessing."""

    def __init__(self, lanegcn: Path, argoverse_api: Path, scenes: Path, maps: Path) -> None:
        sys.path.insert(0, str(argoverse_api))
        sys.path.insert(0, str(lanegcn))
        if not hasattr(fractions, "gcd"):  # removed in Python 3.9; lanegcn.py imports it
            fractions.gcd = math.gcd  # type: ignore[attr-defined]
        warnings.filterwarnings("ignore", category=DeprecationWarning)  # np.bool
        import torch

        torch.set_num_threads(1)
        self.torch = torch
        umask = os.umask(0o022)
        os.umask(umask)
        import data as lanegcn_data  # LaneGCN/data.py
        import lanegcn as lanegcn_model  # LaneGCN/lanegcn.py (for its config only)
        import preprocess_data  # LaneGCN/preprocess_data.py

        os.umask(umask)  # preprocess_data sets os.umask(0) at import
        from argoverse.data_loading import argoverse_forecasting_loader
        from argoverse.map_representation.map_api import ArgoverseMap

        self.data = lanegcn_data
        self.pp = preprocess_data
        self.loader_module = argoverse_forecasting_loader
        self._check_preprocess_call(Path(preprocess_data.__file__))

        class RasterlessArgoverseMap(ArgoverseMap):  # type: ignore[misc, valid-type]
            """argoverse-api's ArgoverseMap without the (absent) rasters; records polygon calls."""

            def __init__(self, root: Path) -> None:
                self.root = root
                self.city_name_to_city_id_dict = {"PIT": 10314, "MIA": 10316}
                self.render_window_radius = 150
                self.im_scale_factor = 50
                self.city_lane_centerlines_dict = self.build_centerline_index()
                (
                    self.city_halluc_bbox_table,
                    self.city_halluc_tableidx_to_laneid_map,
                ) = self.build_hallucinated_lane_bbox_index()
                self.polygon_calls: List[int] = []

            def get_ground_height_at_xy(
                self, point_cloud: np.ndarray, city_name: str
            ) -> np.ndarray:
                return np.full((point_cloud.shape[0],), np.nan)

            def get_lane_segment_polygon(self, lane_segment_id: int, city_name: str) -> np.ndarray:
                self.polygon_calls.append(lane_segment_id)
                return super().get_lane_segment_polygon(lane_segment_id, city_name)

        self.am = RasterlessArgoverseMap(maps)
        lanegcn_data.ArgoverseMap = lambda: self.am  # what ArgoDataset.__init__ instantiates

        config = dict(lanegcn_model.config)
        # The overrides of preprocess_data.main():
        config["preprocess"] = False
        config["val_workers"] = 32
        config["workers"] = 32
        config["cross_dist"] = 6
        config["cross_angle"] = 0.5 * np.pi
        self.config = config
        # preprocess_data.val() uses train=False (rot_aug is False either way).
        self.dataset = lanegcn_data.ArgoDataset(str(scenes), config, train=False)
        self.index = {p.stem: i for i, p in enumerate(self.dataset.avl.seq_list)}

    @staticmethod
    def _check_preprocess_call(path: Path) -> None:
        """Fail loudly if the checkout's preprocess_data no longer uses the config assumed here."""
        src = path.read_text()
        for needle in (
            "config['cross_dist'] = 6",
            "config['cross_angle'] = 0.5 * np.pi",
            "preprocess(to_long(gpu(data[j])), config['cross_dist'])",
        ):
            assert needle in src, f"{path} does not contain {needle!r}"

    def scenes(self) -> List[str]:
        return sorted(self.index, key=lambda s: (len(s), s))

    def core(self, idx: int) -> Tuple[Dict[str, Any], Dict[str, Any]]:
        """The timed part: read + obj feats + lane graph (+ dilations) + left/right."""
        data = self.dataset.read_argo_data(idx)
        data = self.dataset.get_obj_feats(data)
        data["graph"] = self.dataset.get_lane_graph(data)
        graph = data["graph"]
        pgraph = {k: graph[k] for k in ["lane_idcs", "ctrs", "pre_pairs", "suc_pairs"]}
        pgraph.update({k: graph[k] for k in ["left_pairs", "right_pairs", "feats"]})
        pgraph["idx"] = idx
        pgraph = self.pp.to_long(self.data.from_numpy(pgraph))
        out = self.pp.preprocess(pgraph, self.config["cross_dist"])
        return data, out

    def run(self, scene: str) -> Dict[str, Any]:
        """LaneGCN's full val() + modify() data flow for one scene (CPU, no gpu())."""
        idx = self.index[scene]
        self.am.polygon_calls = []
        item = self.dataset[idx]  # ArgoDataset.__getitem__
        lane_ids = list(self.am.polygon_calls)
        lanes = self.am.city_lane_centerlines_dict[item["city"]]
        sizes = np.bincount(item["graph"]["lane_idcs"], minlength=len(lane_ids))
        assert sizes.tolist() == [len(lanes[i].centerline) - 1 for i in lane_ids], scene
        agent_pre = np.asarray(item["trajs"][0][18] - item["orig"])  # LaneGCN's heading vector
        batch = self.data.collate_fn([item])
        store = {k: self.pp.to_numpy(batch[k][0]) for k in STORE_KEYS}
        store["graph"] = self.pp.to_int16(store["graph"])
        pds = self.pp.PreprocessDataset([store], self.config, train=False)
        pgraph = self.data.from_numpy([pds[0]])[0]  # DataLoader(collate_fn=from_numpy)
        out = self.pp.preprocess(self.pp.to_long(pgraph), self.config["cross_dist"])
        store["graph"]["left"] = out["left"]
        store["graph"]["right"] = out["right"]
        store["lane_ids"] = lane_ids
        store["agent_pre"] = agent_pre
        return store

    def time_scene(self, scene: str, repeat: int) -> List[float]:
        idx = self.index[scene]
        ms = []
        for _ in range(repeat):
            self.loader_module._read_csv.cache_clear()  # the CSV read is part of the time
            t0 = time.perf_counter()
            self.core(idx)
            ms.append((time.perf_counter() - t0) * 1e3)
        return ms
