"""A one-hot-state actor and critic with fixed tables, for hand-computed loss values."""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ProbabilisticActor, ValueOperator


def tabular_actor_critic(
    logits: torch.Tensor, values: torch.Tensor
) -> tuple[ProbabilisticActor, ValueOperator]:
    """``logits`` ``[states, actions]`` and ``values`` ``[states]`` read by a one-hot
    ``observation``, so each state's log-probabilities and value are known exactly."""
    states, actions = logits.shape
    policy = nn.Linear(states, actions, bias=False)
    value = nn.Linear(states, 1, bias=False)
    with torch.no_grad():
        policy.weight.copy_(logits.T)
        value.weight.copy_(values[None])
    actor = ProbabilisticActor(
        TensorDictModule(policy, in_keys=["observation"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=Categorical,
    )
    return actor, ValueOperator(value, in_keys=["observation"])
