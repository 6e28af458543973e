"""Measures what happens to a transferred policy during training (``transfer.probe``).

Every ``interval`` agent steps the probe writes one row of ``<run_dir>/head_start.csv``
(and the same values to the logger, under ``head_start/``):

- on fixed demonstration states: the policy's entropy, the KL divergence from the
  policy at the start of the run (the transferred one) and the accuracy on the human's
  actions;
- per learner (``a3c``, ``sil``) since the last row: the number of optimizer steps, and
  per layer the mean norm of the clipped gradient, the mean norm of the parameter
  change, and their ratio (the step size the optimizer gave that learner's gradients);
- the quantiles of RMSProp's elementwise step ``lr / sqrt(ms + eps)`` on a fixed
  sample of the parameters (one state for both learners: they share it). That is TF1's
  step (``optim.kind=tf``); torch's RMSprop divides by ``sqrt(ms) + eps`` instead.

For the per-learner norms it observes the steps of
:class:`~torchrl_saev.training.shared_parameters.SharedParameters`, which then copy the
parameters before each step: such a probed run is slower, so its agent steps/s and SIL
share are not those of an unprobed run. With ``updates=False`` (``transfer.probe.updates``)
the probe measures only the policy and RMSProp's step sizes, once per row: a few
forward passes every ``interval`` steps, nothing per step.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.record.loggers import Logger

from torchrl_saev.training.shared_parameters import SharedParameters, StepRecord

SOURCES = ("a3c", "sil")
QUANTILES = (0.05, 0.5, 0.95)
_SAMPLED_ENTRIES = 100_000


def layer_of(parameter_name: str) -> str:
    """``trunk.conv1.weight`` -> ``conv1``."""
    return parameter_name.split(".")[-2]


def policy_stats(logits: torch.Tensor, reference_logp: torch.Tensor, actions: torch.Tensor) -> dict:
    """Entropy of ``softmax(logits)``, KL from ``exp(reference_logp)`` and accuracy on
    ``actions``, each averaged over the states."""
    logp = logits.log_softmax(-1)
    return {
        "entropy": float(-(logp.exp() * logp).sum(-1).mean()),
        "kl": float((reference_logp.exp() * (reference_logp - logp)).sum(-1).mean()),
        "demo_accuracy": float((logits.argmax(-1) == actions).float().mean()),
    }


class HeadStartProbe:
    """Writes ``head_start.csv`` rows; attach it with :meth:`attach`, call :meth:`after_batch`.

    Args:
        network: the global network (``network(pixels) -> (logits, value)``).
        shared: the parameters the learners step, aligned with ``names``.
        names: ``shared.params``' names in ``network`` (e.g. ``trunk.conv1.weight``).
        states: fixed demonstration states: ``pixels`` and the human's ``action``.
        reference_logp: the start policy's log-probabilities on ``states`` (``None``: the
            network's now).
        path: the CSV file.
        interval: agent steps between rows.
        updates: whether to measure each learner's steps (observing every step); without
            them a row holds the policy's measurements and the step quantiles only.
    """

    def __init__(
        self,
        network: torch.nn.Module,
        shared: SharedParameters,
        names: Sequence[str],
        states: TensorDict,
        path: str | Path,
        interval: int,
        reference_logp: torch.Tensor | None = None,
        updates: bool = True,
    ):
        if len(names) != len(shared.params):
            raise ValueError(f"{len(names)} names for {len(shared.params)} shared parameters")
        self.network = network
        self.shared = shared
        self.layers = [layer_of(name) for name in names]
        self.layer_names = list(dict.fromkeys(self.layers))
        self.states = states
        self.path = Path(path)
        self.interval = interval
        self.updates = updates
        if reference_logp is None:
            reference_logp = self._logits().log_softmax(-1)
        self.reference_logp = reference_logp.to(states.device)
        # entries drawn in proportion to each parameter's size: the pooled quantiles
        # are those of all the network's entries, fc1's 4M weights dominating
        generator = torch.Generator().manual_seed(0)
        total = sum(p.numel() for p in shared.params)
        self._samples = [
            torch.randint(
                p.numel(), (math.ceil(_SAMPLED_ENTRIES * p.numel() / total),), generator=generator
            )
            for p in shared.params
        ]
        self.next_row = 0
        self._reset_sums()

    def _reset_sums(self) -> None:
        self._steps = dict.fromkeys(SOURCES, 0)
        self._sums: dict[tuple[str, str, str], float] = defaultdict(float)

    def attach(self) -> None:
        if self.updates:
            self.shared.observers.append(self.observe)

    def observe(self, record: StepRecord) -> None:
        """Adds one step's per-layer gradient and change norms (called under the lock)."""
        self._steps[record.source] += 1
        squares: dict[tuple[str, str], float] = defaultdict(float)
        for layer, grad, delta in zip(self.layers, record.grads, record.deltas, strict=True):
            if grad is not None:
                squares[layer, "grad"] += float(grad.square().sum())
            squares[layer, "update"] += float(delta.square().sum())
        for (layer, kind), square in squares.items():
            self._sums[record.source, layer, kind] += math.sqrt(square)

    def _logits(self) -> torch.Tensor:
        with torch.no_grad():
            return self.network(self.states["pixels"])[0]

    def step_quantiles(self) -> dict[str, float]:
        """Quantiles of ``lr / sqrt(ms + eps)`` over the sampled entries, pooled; with a
        floor under the mean square (``transfer.square_avg_floor_steps``), of the step it
        takes, ``lr / sqrt(max(ms, floor) + eps)``."""
        group = self.shared.optimizer.param_groups[0]
        lr, eps = float(group["lr"]), group["eps"]
        floor = group.get("square_avg_floor")
        state = self.shared.optimizer.state
        values = []
        for param, index in zip(self.shared.params, self._samples, strict=True):
            ms = state.get(param, {}).get("square_avg")
            ms = torch.ones(len(index)) if ms is None else ms.reshape(-1)[index].float().cpu()
            if floor is not None:
                ms = ms.clamp(min=float(floor))
            values.append(lr / (ms + eps).sqrt())
        pooled = torch.cat(values)
        return {f"eff_step_q{int(q * 100):02d}": float(pooled.quantile(q)) for q in QUANTILES}

    def row(self, step: int) -> dict[str, float]:
        """The measurements at ``step``; resets the per-learner sums."""
        with self.shared.lock:
            values: dict[str, float] = {"step": step}
            values.update(policy_stats(self._logits(), self.reference_logp, self.states["action"]))
            values.update(self.step_quantiles())
            for source in SOURCES if self.updates else ():
                steps = self._steps[source]
                values[f"{source}_steps"] = steps
                for layer in self.layer_names:
                    grad = self._sums[source, layer, "grad"] / max(steps, 1)
                    update = self._sums[source, layer, "update"] / max(steps, 1)
                    values[f"{source}_grad_{layer}"] = grad
                    values[f"{source}_update_{layer}"] = update
                    values[f"{source}_step_{layer}"] = update / grad if grad > 0 else 0.0
            self._reset_sums()
        return values

    def columns(self) -> list[str]:
        names = ["step", "entropy", "kl", "demo_accuracy"]
        names += [f"eff_step_q{int(q * 100):02d}" for q in QUANTILES]
        for source in SOURCES if self.updates else ():
            names.append(f"{source}_steps")
            for layer in self.layer_names:
                names += [f"{source}_{kind}_{layer}" for kind in ("grad", "update", "step")]
        return names

    def after_batch(self, step: int, logger: Logger | None = None) -> None:
        """Writes a row (and logs it) when ``step`` has reached the next one's step."""
        if step < self.next_row:
            return
        values = self.row(step)
        self.write(values)
        if logger is not None:
            for name, value in values.items():
                if name != "step":
                    logger.log_scalar(f"head_start/{name}", value, step=step)
        self.next_row = (step // self.interval + 1) * self.interval

    def write(self, values: dict[str, float]) -> None:
        new = not self.path.exists()
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns())
            if new:
                writer.writeheader()
            writer.writerow(values)

    def rewind(self, step: int) -> None:
        """Drops the rows after ``step`` (a resume from that step writes them again)."""
        self.next_row = step
        if not self.path.exists():
            return
        with open(self.path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if int(float(r["step"])) <= step]
        with open(self.path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns())
            writer.writeheader()
            writer.writerows(rows)
        if rows and int(float(rows[-1]["step"])) == step:
            # that row measured these same weights: the next one is an interval on
            self.next_row = (step // self.interval + 1) * self.interval
