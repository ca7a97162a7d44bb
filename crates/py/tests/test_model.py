"""The network (SPEC 4), its loss (SPEC 5) and metrics (SPEC 7), against hand-counted parameter
totals, hand-computed loss and metric values, and batches on the edges of the domain."""

from __future__ import annotations

import math
import re
from pathlib import Path

import cooptraj
import pytest
import torch
from conftest import MAPS, REPO, SCENES
from cooptraj.evaluate.metrics import aoi_errors, summarise
from cooptraj.nn import (
    ARCHITECTURE_RANGES,
    CoopTrajNet,
    ModelConfig,
    Prediction,
    config_from_preset,
    count_parameters,
)
from cooptraj.train.loss import best_mode, loss_counts, trajectory_loss


def test_parameter_counts_follow_section_4() -> None:
    # Hand count (SPEC 4, d = 256): TCN 297,344; lane encoder 134,656; path encoder 133,632;
    # MapNet and L2L 4,198,400 each; P2P 2,625,536; 5 fusion modules with 3 edge features
    # 529,920 each and 2 with 4 features 530,432 each; head 2,552,174.
    assert count_parameters(CoopTrajNet(ModelConfig())) == 17_850_606
    # Baseline: minus the path encoder, P2P, L2P, P2A, T2L and T2A.
    assert count_parameters(CoopTrajNet(config_from_preset("paper", baseline=True))) == 12_970_734


def test_config_round_trip_and_unknown_keys(tmp_path: Path) -> None:
    for name in ("paper", "small", "tiny"):
        c = config_from_preset(name)
        c.save(tmp_path / f"{name}.json")
        assert ModelConfig.load(tmp_path / f"{name}.json") == c
    (tmp_path / "bad.json").write_text('{"d": 64, "heads": 2, "head_dim": 32, "widht": 3}')
    with pytest.raises(ValueError, match="widht"):
        ModelConfig.load(tmp_path / "bad.json")
    with pytest.raises(ValueError, match="heads \\* head_dim"):
        ModelConfig(d=64, heads=3, head_dim=32)
    with pytest.raises(ValueError, match="order"):
        ModelConfig(modules=("a2a", "l2a"))
    base = config_from_preset("tiny", baseline=True)
    assert base.modules == ("a2l", "l2l", "l2a", "a2a") and not base.uses_paths


@pytest.mark.parametrize(
    "field,value",
    [
        ("lane_layers", 1 << 40),
        ("fusion_layers", 9),
        ("head_width", 16385),
        ("modes", 0),
        ("path_layers", -3),
        ("lane_dilations", 7),
        ("tcn_dilations", (1, 1 << 40, 9)),
        ("heads", True),
    ],
)
def test_architecture_sizes_outside_their_ranges_name_the_field(field: str, value: object) -> None:
    # Once, such a configuration allocated until std::bad_alloc; now it is refused before any
    # module is built, with the range of docs/export-format.md (the engine's own table).
    lo, hi = ARCHITECTURE_RANGES[field]
    with pytest.raises(ValueError, match=rf"ModelConfig: {field} = .* is outside {lo}\.\.{hi}"):
        ModelConfig(**{field: value})  # type: ignore[arg-type]


def test_architecture_ranges_are_the_documented_ones_and_hold_the_presets() -> None:
    # The table the trainer and the Rust loader check (one definition) is the one
    # docs/export-format.md lists, and every preset lies inside it.
    doc = (REPO / "docs" / "export-format.md").read_text()
    documented = {}
    for names, lo, hi in re.findall(
        r"^\| (`\w+`(?:, `\w+`)*) \| (?:three values, each )?(\d+)\.\.=(\d+)", doc, re.M
    ):
        for name in re.findall(r"`(\w+)`", names):
            documented[name] = (int(lo), int(hi))
    assert documented == ARCHITECTURE_RANGES
    for name in ("paper", "small", "tiny"):
        c = config_from_preset(name)
        for field, (lo, hi) in ARCHITECTURE_RANGES.items():
            values = c.tcn_dilations if field == "tcn_dilations" else (getattr(c, field),)
            assert all(lo <= v <= hi for v in values), (name, field)


def _batch(mode: str, indices: range, **kw: object) -> dict:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode=mode, seed=1, **kw)
    return cooptraj.to_torch(ds.batch(list(indices)))


@pytest.mark.parametrize("baseline", [False, True])
def test_forward_and_backward_on_edge_case_batches(baseline: bool) -> None:
    torch.manual_seed(0)
    net = CoopTrajNet(config_from_preset("tiny", baseline=baseline))
    cases = {
        "training draws": _batch("train", range(5)),
        "no paths, no trajectories": _batch("eval", range(5)),
        "every candidate a trajectory": _batch("train", range(2), theta_gt=1.0, theta_type=1.0),
        "every candidate a path, AOI too": _batch("eval", range(2), theta_gt=1.0, theta_aoi=True),
        "empty batch": _batch("eval", range(0)),
    }
    for name, batch in cases.items():
        pred = net(batch)
        a = batch["actor_pos"].shape[0]
        assert pred.traj.shape == (a, 6, 30, 2), name
        assert torch.isfinite(pred.traj).all() and torch.isfinite(pred.logits).all(), name
        assert torch.allclose(pred.probs.sum(dim=1), torch.ones(a)), name
        loss = trajectory_loss(pred, batch)
        assert torch.isfinite(loss.total), name
        net.zero_grad()
        loss.total.backward()
    # Zero lane nodes (what a scene far from every lane gets): lane arrays and every edge set
    # touching lanes emptied.
    batch = _batch("train", range(1), theta_gt=1.0, theta_type=0.5)
    lane_edges = [k for k in batch if k.startswith(("lane_pre", "lane_suc"))]
    lane_edges += ["lane_left", "lane_right", "edge_a2l", "edge_l2a", "edge_t2l", "edge_l2p"]
    for key in lane_edges:
        batch[key] = batch[key][:, :0]
        if f"{key}_attr" in batch:
            batch[f"{key}_attr"] = batch[f"{key}_attr"][:0]
    for key in ("lane_ctr", "lane_vec", "lane_turn", "lane_control", "lane_intersect"):
        batch[key] = batch[key][:0]
    pred = net(batch)
    assert torch.isfinite(pred.traj).all()


def test_a_target_without_edges_gets_the_bias() -> None:
    # SPEC 4.4: no incoming edge -> a = GATv2 bias, so the layer is a function of x_dst alone.
    torch.manual_seed(0)
    net = CoopTrajNet(config_from_preset("tiny"))
    fusion = net.a2a
    x_dst = torch.randn(3, 32)
    none = torch.zeros((2, 0), dtype=torch.long)
    out = fusion(torch.randn(4, 32), x_dst, none, torch.zeros((0, 3)))
    layer = fusion
    a = layer.att[0].bias
    h = torch.relu(layer.norm1[0](layer.self_proj[0](x_dst) + a))
    expected = torch.relu(layer.norm2[0](layer.out[0](h)) + x_dst)
    torch.testing.assert_close(out, expected)


def _one_actor(traj: torch.Tensor, logits: torch.Tensor, gt: torch.Tensor, valid: torch.Tensor):
    pred = Prediction(traj=traj, logits=logits, probs=torch.softmax(logits, dim=1))
    batch = {
        "gt_future": gt,
        "gt_valid": valid,
        "actor_kind": torch.zeros(traj.shape[0], dtype=torch.uint8),
        "actor_is_aoi": torch.ones(traj.shape[0], dtype=torch.bool),
    }
    return pred, batch


def test_loss_hand_computed() -> None:
    # One actor, 2 modes, H = 3. gt = (1,0), (2,0), (3,0); step 3 unobserved, so the last valid
    # step is 2. Mode 0 ends at (2, 0.5) (0.5 m off), mode 1 at (2, 3) (3 m off): m* = 0.
    gt = torch.tensor([[[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]])
    valid = torch.tensor([[True, True, False]])
    traj = torch.tensor(
        [[[[1.0, 2.0], [2.0, 0.5], [9.0, 9.0]], [[1.0, 0.0], [2.0, 3.0], [3.0, 0.0]]]]
    )
    logits = torch.tensor([[0.0, math.log(3.0)]])
    pred, batch = _one_actor(traj, logits, gt, valid)
    assert best_mode(traj, gt, valid).tolist() == [0]
    terms = trajectory_loss(pred, batch)
    # SmoothL1 on mode 0: step 1 (0, 2): 0 + (2 - 0.5) = 1.5; step 2 (0, 0.5): 0.5 * 0.25 =
    # 0.125; over 2 valid steps: 0.8125. CE: -log(1 / (1 + 3)) = log 4.
    assert terms.pos.item() == pytest.approx(0.8125)
    assert terms.cls.item() == pytest.approx(math.log(4.0))
    assert (terms.actors, terms.steps) == (1, 2)
    # A trajectory actor carries no loss.
    batch["actor_kind"][0] = 2
    assert trajectory_loss(pred, batch).actors == 0


def test_rank_shares_of_the_batch_counts_give_the_whole_batchs_gradient() -> None:
    # DDP averages gradients over ranks. With each rank dividing by its share of the whole
    # batch's counts (loss_counts all-reduced, / world), the averaged gradient is that of the
    # SPEC 5 loss of the whole batch; dividing by each rank's own counts is not (the scenes
    # differ in valid steps). Two "ranks" here: the first 2 and the last 3 real scenes.
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("tiny"))
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", seed=1)
    parts = [cooptraj.to_torch(ds.batch(idx)) for idx in ([0, 1], [2, 3, 4])]
    whole = cooptraj.to_torch(ds.batch([0, 1, 2, 3, 4]))

    def grads(loss: torch.Tensor) -> torch.Tensor:
        model.zero_grad()
        loss.backward()
        return torch.cat(
            [
                torch.zeros(p.numel()) if p.grad is None else p.grad.flatten()
                for p in model.parameters()
            ]
        )

    want = grads(trajectory_loss(model(whole), whole).total)
    counts = sum(loss_counts(b) for b in parts) / 2
    totals = (float(counts[0]), float(counts[1]))
    ranks = [grads(trajectory_loss(model(b), b, totals).total) for b in parts]
    assert torch.allclose((ranks[0] + ranks[1]) / 2, want, rtol=1e-4, atol=1e-6)
    own = [grads(trajectory_loss(model(b), b).total) for b in parts]
    assert not torch.allclose((own[0] + own[1]) / 2, want, rtol=1e-3, atol=1e-5)


def test_metrics_hand_computed() -> None:
    # Two modes, H = 2; gt (0,0) -> (0,4). Mode 0 (p = 0.75): (0,1), (0,1): FDE 3, ADE 2.
    # Mode 1 (p = 0.25): (0,0), (0,3.5): FDE 0.5, ADE 0.25.
    gt = torch.tensor([[[0.0, 0.0], [0.0, 4.0]]])
    valid = torch.ones(1, 2, dtype=torch.bool)
    traj = torch.tensor([[[[0.0, 1.0], [0.0, 1.0]], [[0.0, 0.0], [0.0, 3.5]]]])
    logits = torch.log(torch.tensor([[0.75, 0.25]]))
    pred, batch = _one_actor(traj, logits, gt, valid)
    k1 = summarise(aoi_errors(pred, batch, 1))
    assert k1 == pytest.approx({"minADE": 2.0, "minFDE": 3.0, "MR": 1.0, "brier_minFDE": 3.0})
    k2 = summarise(aoi_errors(pred, batch, 2))
    # brier: 0.5 + (1 - 0.25)^2 = 1.0625
    assert k2 == pytest.approx({"minADE": 0.25, "minFDE": 0.5, "MR": 0.0, "brier_minFDE": 1.0625})
