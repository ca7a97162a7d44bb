"""The network (SPEC 4) against hand-counted parameter totals, its configuration's checks, and
forward and backward passes on batches on the edges of the domain."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import cooptraj
import pytest
import torch
from conftest import MAPS, REPO, SCENES
from cooptraj.nn import (
    ARCHITECTURE_RANGES,
    CoopTrajNet,
    ModelConfig,
    config_from_preset,
    count_parameters,
)
from cooptraj.nn.probe import without_lanes
from cooptraj.train.loss import trajectory_loss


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


def _arrays(mode: str, indices: range, **kw: object) -> dict:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode=mode, seed=1, **kw)
    return ds.batch(list(indices))


def _batch(mode: str, indices: range, **kw: object) -> dict:
    return cooptraj.to_torch(_arrays(mode, indices, **kw))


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
    arrays = _arrays("train", range(1), theta_gt=1.0, theta_type=0.5)
    pred = net(cooptraj.to_torch(without_lanes(arrays)))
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


@pytest.mark.parametrize("impl", ["plain", "fast"])
def test_a2a_layers_read_the_actors_as_the_architecture_says(impl: str) -> None:
    """SPEC 4.4: with ``a2a_reads="previous_layer"`` A2A's second layer attends over the actors
    as its first left them; with ``"module_entry"`` (format version 1) over the entry's. Checked
    against the layers called one by one, and through the whole network."""
    from cooptraj.nn.layers import FusionModule, set_impl

    torch.manual_seed(0)
    fusion = FusionModule(32, 2, 16, 3, 2)
    set_impl(fusion, impl)
    x = torch.randn(5, 32)
    edges = torch.tensor([[0, 1, 2, 3, 4, 0], [1, 0, 3, 2, 0, 4]])
    attr = torch.randn(edges.shape[1], 3)

    def layer(i: int, src: torch.Tensor, dst: torch.Tensor) -> torch.Tensor:
        a = fusion.att[i]((src, dst), edges, attr)
        h = torch.relu(fusion.norm1[i](fusion.self_proj[i](dst) + a))
        return torch.relu(fusion.norm2[i](fusion.out[i](h)) + dst)

    with torch.no_grad():
        first = layer(0, x, x)
        torch.testing.assert_close(fusion(None, x, edges, attr), layer(1, first, first))
        torch.testing.assert_close(fusion(x, x, edges, attr), layer(1, x, first))
        assert not torch.allclose(layer(1, first, first), layer(1, x, first), atol=1e-3)

    two = dataclasses.replace(config_from_preset("tiny"), fusion_layers=2)
    batch = cooptraj.to_torch(_arrays("train", range(2), theta_gt=0.5, theta_type=0.5))
    torch.manual_seed(1)
    updated = CoopTrajNet(two).eval()
    entry = CoopTrajNet(dataclasses.replace(two, a2a_reads="module_entry")).eval()
    entry.load_state_dict(updated.state_dict())
    with torch.no_grad():
        assert not torch.allclose(updated(batch).traj, entry(batch).traj, atol=1e-3)
    with pytest.raises(ValueError, match="a2a_reads = 'frozen' is not one of"):
        ModelConfig(a2a_reads="frozen")
