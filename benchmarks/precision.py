"""What ``precision=bf16`` gains and changes on this machine; prints one JSON object.

For fp32 and bf16, interleaved ``--repeats`` times (a shared machine drifts), the best of
each:
- ``a3c_samples_per_s``: A3CTB learner updates (TBA3CLoss + the authors' RMSProp) of one
  actor's 20-step segment of 88x88 frames, as :class:`A3CLearner` runs them;
- ``sil_samples_per_s``: SIL minibatches of 512 (SILLoss, forward and backward);
- ``pretrain_<variant>_updates_per_s``: pre-training updates of minibatches of 32
  (SAEVLoss + Adam, :func:`update_step`) for [SL], [SL+V], [SL+V+AE] and [AE];
and ``*_bf16_vs_fp32``, their ratios. ``errors`` holds, per loss, bf16's relative error
against fp32 on one fixed batch: each loss term's and, over all layers, the largest and
the median of ``|g_bf16 - g_fp32| / |g_fp32|`` (a layer's gradient norm).

bf16 runs here whatever the CPU; ``cpu_bf16_units`` says whether it has native bf16
(``avx512_bf16`` or ``amx_bf16``). Without them torch emulates bf16, and the training
commands refuse ``precision=bf16`` (:func:`torchrl_saev.models.precision.precision_problem`).

Usage: ``python benchmarks/precision.py [--seconds 5] [--repeats 2] [--device cpu]``
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics

import torch
from pretrain import rate  # benchmarks/ is on sys.path: it is this script's directory
from tensordict import TensorDict

from torchrl_saev.models import make_a3c_modules
from torchrl_saev.models.decoder import make_decoder
from torchrl_saev.models.precision import CPU_BF16_FEATURES, PRECISIONS, precision_autocast
from torchrl_saev.objectives import SAEVLoss, SILLoss, TBA3CLoss
from torchrl_saev.objectives.common import total_loss
from torchrl_saev.pretraining.loop import Pretrainer, update_step
from torchrl_saev.return_space import ReturnSpace
from torchrl_saev.training.a3c_learner import A3CLearner
from torchrl_saev.training.config import OptimConfig
from torchrl_saev.training.shared_parameters import SharedParameters

NUM_ACTIONS = 6
T_MAX = 20
VARIANTS = {  # supervised, value, reconstruction
    "sl": (True, False, False),
    "sl_v": (True, True, False),
    "sl_v_ae": (True, True, True),
    "ae": (False, False, True),
}


def frames(n: int, gen: torch.Generator, device: str) -> torch.Tensor:
    return torch.randint(0, 256, (n, 4, 88, 88), generator=gen, dtype=torch.uint8).to(device)


def segment(device: str) -> TensorDict:
    gen = torch.Generator().manual_seed(1)
    done = torch.zeros(T_MAX, 1, dtype=torch.bool)
    done[7] = True
    data = {
        "pixels": frames(T_MAX, gen, device),
        "action": torch.randint(0, NUM_ACTIONS, (T_MAX,), generator=gen),
        ("next", "pixels"): frames(T_MAX, gen, device),
        ("next", "reward"): torch.randn(T_MAX, 1, generator=gen) * 5,
        ("next", "done"): done,
        ("next", "terminated"): done.clone(),
    }
    return TensorDict(data, [T_MAX]).to(device)


def demo_batch(size: int, device: str) -> TensorDict:
    gen = torch.Generator().manual_seed(2)
    data = {
        "pixels": frames(size, gen, device),
        "action": torch.randint(0, NUM_ACTIONS, (size,), generator=gen),
        "return": torch.randn(size, 1, generator=gen) * 3,
    }
    return TensorDict(data, [size]).to(device)


def a3c_loss(modules) -> TBA3CLoss:
    loss = TBA3CLoss(modules.actor, modules.critic)
    return loss.make_value_estimator(gamma=0.99, value_transform=ReturnSpace().value_transform)


def saev_loss(modules, variant: str) -> tuple[SAEVLoss, list[torch.nn.Parameter]]:
    supervised, value, reconstruction = VARIANTS[variant]
    decoder = make_decoder(modules) if reconstruction else None
    loss = SAEVLoss(
        modules.actor,
        modules.critic,
        decoder,
        supervised_coeff=1.0 if supervised else None,
        value_coeff=1.0 if value else None,
        reconstruction_coeff=1.0 if reconstruction else None,
    )
    params = list(modules.network.parameters())
    return loss, params + ([] if decoder is None else list(decoder.parameters()))


def speeds(precision: str, device: str, seconds: float) -> dict[str, float]:
    out = {}
    modules = make_a3c_modules(NUM_ACTIONS, device=device)
    optim = OptimConfig(compile_step=False)
    shared = SharedParameters.from_config(modules.network.parameters(), optim)
    learner = A3CLearner(a3c_loss(modules), shared, precision=precision, device=device)
    data = segment(device)
    out["a3c_samples_per_s"] = T_MAX * rate(lambda: learner.update(data), seconds)

    sil = SILLoss(modules.actor, modules.critic)
    batch = demo_batch(512, device)
    autocast = precision_autocast(precision, device)

    def sil_step() -> None:
        with autocast():
            losses = sil(batch)
        total_loss(losses).backward()

    out["sil_samples_per_s"] = 512 * rate(sil_step, seconds, warmup=1)
    for variant in VARIANTS:
        modules = make_a3c_modules(NUM_ACTIONS, device=device)
        loss, params = saev_loss(modules, variant)
        trainer = Pretrainer(modules, None, loss, torch.optim.Adam(params, lr=5e-4), autocast)
        minibatch = demo_batch(32, device)
        step = rate(lambda t=trainer, b=minibatch: update_step(t, b), seconds)
        out[f"pretrain_{variant}_updates_per_s"] = step
    return out


def losses_and_grads(loss_module, params, data, precision: str, device: str):
    for p in params:
        p.grad = None
    with precision_autocast(precision, device)():
        out = loss_module(data.clone())
    total_loss(out).backward()
    terms = {k: v.detach() for k, v in out.items() if k.startswith("loss_") and v.abs() > 0}
    # a variant's unused head has no gradient
    return terms, [p.grad.clone() for p in params if p.grad is not None]


def errors(loss_module, params, data, device: str) -> dict[str, float]:
    terms32, grads32 = losses_and_grads(loss_module, params, data, "fp32", device)
    terms16, grads16 = losses_and_grads(loss_module, params, data, "bf16", device)
    out = {k: ((terms16[k] - v).abs() / v.abs()).item() for k, v in terms32.items()}
    layers = [
        (a - b).norm().item() / b.norm().item() for a, b in zip(grads16, grads32, strict=True)
    ]
    out["grad_max"] = max(layers)
    out["grad_median"] = statistics.median(layers)
    return out


def all_errors(device: str) -> dict[str, dict[str, float]]:
    torch.manual_seed(0)
    modules = make_a3c_modules(NUM_ACTIONS, device=device)
    params = list(modules.network.parameters())
    out = {
        "a3c": errors(a3c_loss(modules), params, segment(device), device),
        "sil": errors(
            SILLoss(modules.actor, modules.critic), params, demo_batch(512, device), device
        ),
    }
    for variant in VARIANTS:
        loss, params = saev_loss(modules, variant)
        out[f"pretrain_{variant}"] = errors(loss, params, demo_batch(32, device), device)
    return out


def cpu_facts() -> dict:
    """The CPU, torch's threads and version, and whether the CPU has native bf16."""
    capabilities = torch.cpu.get_capabilities()
    return {
        "machine": f"{capabilities.get('cpu_name') or platform.processor()}, "
        f"{torch.get_num_threads()} threads, torch {torch.__version__}",
        "cpu_bf16_units": any(capabilities.get(f) for f in CPU_BF16_FEATURES),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per speed measurement")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    result: dict = {**cpu_facts(), "device": args.device}
    if args.device.startswith("cuda"):
        result["gpu"] = torch.cuda.get_device_name(args.device)
    runs: dict[str, list[dict[str, float]]] = {p: [] for p in PRECISIONS}
    for _ in range(args.repeats):
        for precision in PRECISIONS:
            runs[precision].append(speeds(precision, args.device, args.seconds))
    best = {p: {k: max(r[k] for r in rs) for k in rs[0]} for p, rs in runs.items()}
    for key, fp32 in best["fp32"].items():
        result[f"{key}_fp32"] = fp32
        result[f"{key}_bf16"] = best["bf16"][key]
        result[f"{key}_bf16_vs_fp32"] = best["bf16"][key] / fp32
    result["errors"] = all_errors(args.device)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
