"""What the first A3C updates do to a transferred pre-trained policy (issue 9's head start).

Collects on-policy segments with the transferred network (16 actors, t_max 20), then
applies the A3CTB loss to them update by update, as the A3C learner does (one update
per segment, clipped to 0.5, the configured RMSProp), in variants that drop one term at
a time. After each budget of updates it reports the policy's KL divergence from the
transferred one and its accuracy on the human demonstrations, plus each term's share of
the gradient norm at the start. A variant whose policy drifts as far as the full loss
names the term that erases the head start. Prints one JSON object.

    python benchmarks/head_start.py --checkpoint <[SL] pre-training .pt> --updates 400
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import warnings

import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from torchrl_saev.checkpoint import load_checkpoint
from torchrl_saev.data import AtariHumanDemos
from torchrl_saev.envs import make_vector_atari_env, minimal_action_set
from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import TBA3CLoss
from torchrl_saev.training.optim import make_optimizer
from torchrl_saev.transfer import load_pretrained

TERMS = ("loss_objective", "loss_critic", "loss_entropy")


def collect(actor, game: str, segments: int, seed: int) -> list[TensorDict]:
    env = make_vector_atari_env(game, 16, seed=seed)
    out, td = [], None
    with torch.no_grad():
        while len(out) < segments:
            rollout = env.rollout(
                20, actor, auto_reset=td is None, tensordict=td, break_when_any_done=False
            )
            td = rollout[..., -1]["next"].exclude("reward", "done", "terminated", "truncated")
            out.extend(rollout[i] for i in range(16))
    env.close()
    return out[:segments]


def demo_states(game: str, root: str | None, count: int) -> TensorDict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Pong id 1 is incomplete in the public copy
        demos = AtariHumanDemos(game, root=root, download=False)
    index = torch.linspace(0, len(demos.data) - 1, count).long()
    return TensorDict(
        {"pixels": demos.frame_stacks(index, input_size=88), "action": demos.data["action"][index]},
        [count],
    )


def policy_stats(network, reference_logp, states) -> dict:
    with torch.no_grad():
        logits, _ = network(states["pixels"])
        logp = logits.log_softmax(-1)
        kl = (reference_logp.exp() * (reference_logp - logp)).sum(-1).mean()
        entropy = -(logp.exp() * logp).sum(-1).mean()
        accuracy = (logits.argmax(-1) == states["action"]).float().mean()
    return {"kl": float(kl), "entropy": float(entropy), "demo_accuracy": float(accuracy)}


def grad_shares(loss, network, segments) -> dict:
    norms = {term: 0.0 for term in TERMS}
    params = list(network.parameters())
    for segment in segments:
        out = loss(segment)
        for term in TERMS:
            grads = torch.autograd.grad(out[term], params, retain_graph=True, allow_unused=True)
            norms[term] += float(
                torch.linalg.vector_norm(torch.stack([g.norm() for g in grads if g is not None]))
            )
    return {term: value / len(segments) for term, value in norms.items()}


def run_variant(base, segments, states, reference_logp, *, kind, drop, budgets, eps) -> dict:
    modules = copy.deepcopy(base)
    loss = TBA3CLoss(
        modules.actor,
        modules.critic,
        entropy_coeff=0.0 if drop == "entropy" else 0.01,
        critic_coeff=0.0 if drop == "value" else 0.5,
    ).make_value_estimator(gamma=0.99, value_transform=paper_value_transform())
    cfg = OmegaConf.create(
        {
            "kind": kind,
            "lr": 7e-4,
            "alpha": 0.99,
            "eps": eps,
            "momentum": 0.0,
            "compile_step": False,
        }
    )
    params = list(modules.network.parameters())
    optimizer = make_optimizer(params, cfg)
    drop_pg = drop == "policy_gradient"
    stats = {}
    for update in range(1, max(budgets) + 1):
        out = loss(segments[(update - 1) % len(segments)])
        total = out["loss_critic"] + out["loss_entropy"] + (0 if drop_pg else out["loss_objective"])
        optimizer.zero_grad()
        total.backward()
        torch.nn.utils.clip_grad_norm_(params, 0.5)
        optimizer.step()
        if update in budgets:
            stats[update] = policy_stats(modules.network, reference_logp, states)
    return stats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True, help="an [SL] pre-training checkpoint")
    parser.add_argument("--game", default="Pong")
    parser.add_argument("--eps", type=float, default=1e-4, help="RMSProp eps (Pong: 1e-4)")
    parser.add_argument("--updates", type=int, default=400)
    parser.add_argument("--demo-root", default=os.environ.get("TORCHRL_SAEV_DEMO_ROOT"))
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    budgets = sorted({b for b in (10, 50, 100, 200, args.updates) if b <= args.updates})
    states = demo_states(args.game, args.demo_root, 2000)
    result = {"updates": budgets, "variants": {}}
    checkpoint = load_checkpoint(args.checkpoint)
    for normalize in (True, False):
        base = make_a3c_modules(len(minimal_action_set(args.game)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            load_pretrained(base, checkpoint, "all", normalize=normalize)
        with torch.no_grad():
            reference_logp = base.network(states["pixels"])[0].log_softmax(-1)
        key = "fc2_rescaled" if normalize else "fc2_as_trained"
        result[key] = policy_stats(base.network, reference_logp, states)
        segments = collect(base.actor, args.game, args.updates, seed=1)
        probe = TBA3CLoss(base.actor, base.critic, critic_coeff=0.5).make_value_estimator(
            gamma=0.99, value_transform=paper_value_transform()
        )
        result[key]["grad_norm_per_term"] = grad_shares(probe, base.network, segments[:16])
        for kind in ("tf", "torch"):
            for drop in ("none", "value", "entropy", "policy_gradient"):
                name = f"{key}/{kind}/drop_{drop}"
                result["variants"][name] = run_variant(
                    base,
                    segments,
                    states,
                    reference_logp,
                    kind=kind,
                    drop=drop,
                    budgets=budgets,
                    eps=args.eps,
                )
                print(name, json.dumps(result["variants"][name][budgets[-1]]), flush=True)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
