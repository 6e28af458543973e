"""Tags every step with the index of the actor (environment) that produced it.

TorchRL's multi-process collectors hand back batches without saying which
worker produced them; the SIL episode queue needs to join an actor's
consecutive ``t_max`` segments into whole episodes, so each environment writes
its global actor index into the data.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform


class ActorIndex(Transform):
    """Writes ``actor_id`` = ``first + i`` for the i-th environment of a batched env."""

    def __init__(self, first: int, out_key: str = "actor_id"):
        super().__init__(in_keys=[], out_keys=[out_key])
        self.first = first

    def _ids(self) -> torch.Tensor:
        batch = self.parent.batch_size
        ids = torch.arange(self.first, self.first + batch.numel(), device=self.parent.device)
        return ids.reshape(batch)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase):
        tensordict_reset.set(self.out_keys[0], self._ids())
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase):
        next_tensordict.set(self.out_keys[0], self._ids())
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.out_keys[0]] = Unbounded(
            shape=observation_spec.shape, dtype=torch.int64, device=observation_spec.device
        )
        return observation_spec
