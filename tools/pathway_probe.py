"""Where does the leader's transmitted trajectory go on its way to the AGENT's prediction? (Issue
"Cooperative trajectories must reach the prediction", section 3.) On held-out leader-event
scenes at configuration III (every other actor transmits its trajectory, beta 1), with the
leader known from the generator (``cooptraj._native.leader_events``):

1. **TCN input**: the leader's future steps carry ``q(t)`` with valid flags 1, in the frame of
   its history (their displacements add up to its ground-truth future from its present place).
2. **Trajectory nodes**: the leader has 10, at ``q(3), q(6), ..., q(30)`` with time ``t / 30``,
   and each one's feature is the leader's TCN output at step ``19 + t``; T2A edges from them
   into the AGENT, counted per scene.
3. **Attention**: the share of the AGENT's T2A attention (first layer, averaged over heads) that
   falls on the leader's points, against their share of its incoming edges, for the model and
   for the same architecture untrained (seed 0).
4. **Gradients**: on training-mode batches of the same scenes (the paper's random draws), the
   norm of the loss gradient of each module's parameters, relative to the parameters' norm.
5. **Signal and gain**: how far each event moved the AGENT's end point (the counterfactual
   simulation without it), by event kind; with ``--per-scene`` (``evaluate``'s
   ``per_scene.csv`` on the same scenes), III - I by kind and by that shift.

    python tools/pathway_probe.py models/tiny-leader-event --synthetic 200 \\
        --generator-seed 1001 [--per-scene EVAL/per_scene.csv] [--out probe.md]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
from typing import Dict, List, Optional, Sequence

import cooptraj
import numpy as np
import torch
from cooptraj import _native
from cooptraj.atomic_io import write_text_atomic
from cooptraj.nn import CoopTrajNet
from cooptraj.paired_interval import paired_interval
from cooptraj.train.loss import trajectory_loss
from torch import Tensor

#: The step offsets of trajectory nodes (SPEC 3).
NODE_STEPS = np.arange(3, 31, 3)


def leader_rows(batch: Dict[str, Tensor], leader_ids: Sequence[str]) -> List[int]:
    """The row of each graph's leader among the batch's actors (-1 where it was not kept)."""
    ptr = batch["actor_ptr"].tolist()
    rows = []
    for g, leader in enumerate(leader_ids):
        ids = [str(i) for i in batch["actor_ids"][ptr[g] : ptr[g + 1]]]
        rows.append(ptr[g] + ids.index(leader) if leader in ids else -1)
    return rows


def check_inputs(b: Dict[str, Tensor], leader: int, tcn: Tensor) -> Dict[str, float]:
    """Parts 1 and 2 for one leader: errors in metres (0 means the SPEC holds) and counts."""
    seq, now = b["actor_seq"][leader], _native.NOW_STEP
    future = seq[:2, now + 1 :].T.cumsum(0) + b["actor_pos"][leader]
    nodes = (b["traj_owner"] == leader).nonzero()[:, 0]
    steps = torch.round(b["traj_t"][nodes] * 30).long()
    feat_err = (tcn[leader][:, now + steps].T - node_features(b, tcn)[nodes]).abs().max()
    aoi = int(b["actor_is_aoi"].nonzero()[0, 0]) if b["actor_is_aoi"].any() else -1
    src, dst = b["edge_t2a"]
    into_aoi = (dst == aoi) & torch.isin(src, nodes)
    return {
        "valid": float(seq[2, now + 1 :].min()),
        "future_err_m": float((future - b["gt_future"][leader]).abs().max()),
        "nodes": float(len(nodes)),
        "node_steps_ok": float(steps.tolist() == NODE_STEPS.tolist()),
        "node_pos_err_m": float(
            (b["traj_pos"][nodes] - b["gt_future"][leader, steps - 1]).abs().max()
        ),
        "node_feature_err": float(feat_err),
        "t2a_edges_to_aoi": float(into_aoi.sum()),
    }


def node_features(b: Dict[str, Tensor], tcn: Tensor) -> Tensor:
    """The trajectory node features as SPEC 4.1 defines them, computed independently of
    ``CoopTrajNet._traj_features``: owner's TCN output at step 19 + t, t = round(30 t/H)."""
    out = torch.empty(len(b["traj_owner"]), tcn.shape[1])
    for i, (owner, t) in enumerate(zip(b["traj_owner"].tolist(), b["traj_t"].tolist())):
        out[i] = tcn[owner, :, _native.NOW_STEP + round(t * 30)]
    return out


def attention_share(model: CoopTrajNet, b: Dict[str, Tensor], leader: int) -> tuple:
    """(share of the AOI's first-layer T2A attention on the leader's points, averaged over
    heads; the leader's share of the AOI's incoming T2A edges)."""
    captured: Dict[str, tuple] = {}
    hook = model.t2a.register_forward_pre_hook(lambda _m, args: captured.setdefault("in", args))
    with torch.no_grad():
        model(b)
        hook.remove()
        x_src, x_dst, edges, attr = captured["in"]
        _, (index, alpha) = model.t2a.att[0](
            (x_src, x_dst), edges, attr, return_attention_weights=True
        )
    aoi = int(b["actor_is_aoi"].nonzero()[0, 0])
    into = index[1] == aoi
    on_leader = b["traj_owner"][index[0]] == leader
    mass = alpha[into & on_leader].sum(0) / alpha[into].sum(0).clamp_min(1e-12)
    return float(mass.mean()), float((into & on_leader).sum() / into.sum().clamp_min(1))


def gradient_norms(model: CoopTrajNet, batches: List[Dict[str, Tensor]]) -> Dict[str, float]:
    """Per top-level module: |dL/dtheta| / |theta| summed over ``batches`` (training mode)."""
    model.train()
    model.zero_grad()
    for b in batches:
        pred = model(b)
        trajectory_loss(pred, b).total.backward()
    out = {}
    for name, module in model.named_children():
        params = [p for p in module.parameters() if p.grad is not None]
        if params:
            g = torch.sqrt(sum((p.grad**2).sum() for p in params))
            w = torch.sqrt(sum((p.detach() ** 2).sum() for p in params))
            out[name] = float(g / w.clamp_min(1e-12))
    model.zero_grad()
    model.eval()
    return out


def gain_table(per_scene: str, events: Dict[str, list]) -> List[str]:
    """III - I (minFDE@6, @1) by event kind and by the AGENT's shift, from ``per_scene``."""
    with open(per_scene, newline="") as f:
        rows = {int(r["scene"]): r for r in csv.DictReader(f)}
    lines = ["| scenes | n | III − I @6 (cm) | III − I @1 (cm) |", "|---|---:|---:|---:|"]
    shift = np.array(events["agent_shift_m"])
    groups = {f"kind {k}": np.array(events["kind"]) == k for k in sorted(set(events["kind"]))}
    groups |= {"shift < 0.5 m": shift < 0.5, "shift 0.5–2 m": (shift >= 0.5) & (shift < 2)}
    groups |= {"shift ≥ 2 m": shift >= 2, "all": shift >= 0}
    for label, mask in groups.items():
        idx = [i for i in np.nonzero(mask)[0] if i in rows]
        cells = []
        for k in (6, 1):
            none = np.array([float(rows[i][f"I minFDE@{k}"]) for i in idx])
            trajectories = np.array([float(rows[i][f"III minFDE@{k}"]) for i in idx])
            mean, half = paired_interval(trajectories, none)
            cells.append(f"{100 * mean:+.1f} ± {100 * half:.1f}" if idx else "–")
        lines.append(f"| {label} | {len(idx)} | {cells[0]} | {cells[1]} |")
    return lines


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", help="an export folder or a checkpoint")
    ap.add_argument("--synthetic", type=int, default=200, metavar="N", help="8..100000")
    ap.add_argument("--generator-seed", type=int, default=1001, metavar="S")
    ap.add_argument("--per-scene", metavar="CSV", help="evaluate's per_scene.csv of these scenes")
    ap.add_argument("--grad-batches", type=int, default=4, metavar="N", help="batches of 8, 1..N/8")
    ap.add_argument("--threads", type=int, default=1, help="1..1024")
    ap.add_argument("--out", metavar="FILE", help="also write the report there (Markdown)")
    args = ap.parse_args(argv)
    if not 8 <= args.synthetic <= 100_000:
        ap.error(f"--synthetic {args.synthetic}: must be in 8..100000 scenes")
    if not 1 <= args.grad_batches <= args.synthetic // 8:
        ap.error(
            f"--grad-batches {args.grad_batches}: must be in 1..{args.synthetic // 8} (batches "
            f"of 8 of the {args.synthetic} scenes)"
        )
    if not 1 <= args.threads <= 1024:
        ap.error(f"--threads {args.threads}: must be in 1..1024")
    torch.set_num_threads(args.threads)
    model = cooptraj.load_model(args.model).eval()
    torch.manual_seed(0)
    untrained = CoopTrajNet(dataclasses.replace(model.config)).eval()
    events = _native.leader_events(args.synthetic, args.generator_seed)
    common = dict(scenes=args.synthetic, generator_seed=args.generator_seed, family="leader-event")
    ds = cooptraj.SyntheticDataset(
        **common, mode="eval", theta_gt=1.0, theta_type=1.0, theta_aoi=False, beta=1.0
    )
    checks: List[Dict[str, float]] = []
    shares: Dict[str, List[float]] = {"trained": [], "untrained": [], "edges": []}
    for i in range(len(ds)):
        b = cooptraj.to_torch(ds.batch([i]))
        (leader,) = leader_rows(b, [events["leader_id"][i]])
        if leader < 0 or int(b["actor_kind"][leader]) != _native.TRAJECTORY_KIND:
            continue
        with torch.no_grad():
            tcn = model.tcn(b["actor_seq"])
        checks.append(check_inputs(b, leader, tcn))
        if checks[-1]["t2a_edges_to_aoi"] > 0:
            for name, net in (("trained", model), ("untrained", untrained)):
                mass, edge_share = attention_share(net, b, leader)
                shares[name].append(mass)
            shares["edges"].append(edge_share)
    train_ds = cooptraj.SyntheticDataset(**common, mode="train", seed=0)
    batches = [
        cooptraj.to_torch(train_ds.batch(range(8 * k, 8 * k + 8))) for k in range(args.grad_batches)
    ]
    grads = {
        name: gradient_norms(net, batches)
        for name, net in (("trained", model), ("untrained", untrained))
    }

    n = len(checks)
    col = {k: np.array([c[k] for c in checks]) for k in checks[0]} if n else {}
    lines = [
        f"# Pathway probe: {args.model}, {args.synthetic} leader-event scenes of seed "
        f"{args.generator_seed}, III",
        "",
    ]
    lines += [f"Leaders transmitting a trajectory: {n} of {args.synthetic}.", ""]
    if n:
        lines += [
            "1. TCN input: future valid flags all 1 in "
            f"{int((col['valid'] == 1).sum())} of {n}; largest error of the summed future "
            f"displacements against the ground truth {col['future_err_m'].max():.2e} m.",
            f"2. Trajectory nodes: {int((col['nodes'] == 10).sum())} of {n} leaders have 10, "
            f"at the SPEC's steps in {int(col['node_steps_ok'].sum())}; largest position error "
            f"{col['node_pos_err_m'].max():.2e} m; largest feature error against the TCN output "
            f"at 19 + t {col['node_feature_err'].max():.2e}. T2A edges from the leader into the "
            "AGENT: "
            f"median {np.median(col['t2a_edges_to_aoi']):.0f}, none in "
            f"{int((col['t2a_edges_to_aoi'] == 0).sum())}.",
        ]
    if shares["edges"]:
        lines.append(
            "3. Attention on the leader's points (first T2A layer, mean over heads and scenes): "
            f"trained {np.mean(shares['trained']):.3f}, "
            f"untrained {np.mean(shares['untrained']):.3f}; "
            f"their share of the AGENT's T2A edges {np.mean(shares['edges']):.3f}."
        )
    lines += ["", "4. Gradient norm / parameter norm per module (training-mode batches):", ""]
    lines += ["| module | trained | untrained |", "|---|---:|---:|"]
    for name in grads["untrained"]:
        lines.append(
            f"| {name} | {grads['trained'].get(name, 0.0):.2e} | {grads['untrained'][name]:.2e} |"
        )
    shift = np.array(events["agent_shift_m"])
    lines += ["", "5. How far the event moved the AGENT's end point (m):", ""]
    lines += ["| kind | scenes | mean | median | 90 % | > 2 m |", "|---|---:|---:|---:|---:|---:|"]
    for kind in sorted(set(events["kind"])) + ["all"]:
        d = shift if kind == "all" else shift[np.array(events["kind"]) == kind]
        lines.append(
            f"| {kind} | {len(d)} | {d.mean():.2f} | {np.median(d):.2f} | "
            f"{np.quantile(d, 0.9):.2f} | {100 * (d > 2).mean():.0f} % |"
        )
    if args.per_scene:
        lines += ["", f"III − I from {args.per_scene}:", ""] + gain_table(args.per_scene, events)
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
