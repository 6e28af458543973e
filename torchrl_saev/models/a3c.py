"""The paper's feed-forward A3C network and its TorchRL actor / critic.

conv1 32x8x8/4, conv2 64x4x4/2, conv3 64x3x3/1 (ReLU, SAME padding), fc1 512
(ReLU); fc2 gives the policy logits, fc3 the state value. With an 88x88x4 input
the feature map is 11x11x64, so fc1 takes 7744 inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ActorValueOperator, ProbabilisticActor, ValueOperator

from torchrl_saev.models.precision import FullPrecisionLinear
from torchrl_saev.models.same_padding import Conv2dSame

#: Names of the network's layers, in order; transfer copies layers by these names.
LAYER_NAMES = ("conv1", "conv2", "conv3", "fc1", "fc2", "fc3")
TRUNK_LAYERS = ("conv1", "conv2", "conv3", "fc1")


def feature_size(input_size: int) -> int:
    """Spatial size of conv3's output under SAME padding (88 -> 11, 84 -> 11)."""
    return math.ceil(math.ceil(input_size / 4) / 2)


class A3CTrunk(nn.Module):
    """conv1-conv3 and fc1: uint8 frames ``[*B, C, H, W]`` -> features ``[*B, 512]``.

    The 1/255 scaling is done here so that every caller (actors, learners,
    pre-training) feeds the raw uint8 frames stored in replay and demonstrations.
    """

    def __init__(self, input_size: int = 88, frame_stack: int = 4, hidden: int = 512):
        super().__init__()
        self.input_size = input_size
        self.frame_stack = frame_stack
        self.conv1 = Conv2dSame(frame_stack, 32, 8, stride=4)
        self.conv2 = Conv2dSame(32, 64, 4, stride=2)
        self.conv3 = Conv2dSame(64, 64, 3, stride=1)
        self.fc1 = nn.Linear(64 * feature_size(input_size) ** 2, hidden)

    def forward(self, pixels: torch.Tensor) -> torch.Tensor:
        batch = pixels.shape[:-3]
        x = pixels.reshape(-1, *pixels.shape[-3:])
        # channels-last, as the conv weights (reset_parameters): oneDNN's convolutions
        # ran a 21-state forward+backward in 19.7 instead of 22.6 ms (conv1 3.0 vs 6.0)
        # on one thread; flatten below reads the logical (C, H, W) order either way.
        # In place only on the fresh copy a uint8 -> float conversion makes
        if x.is_floating_point():
            x = x.contiguous(memory_format=torch.channels_last) / 255.0
        else:
            x = x.to(torch.float32, memory_format=torch.channels_last).div_(255.0)
        x = torch.relu(self.conv1(x))
        x = torch.relu(self.conv2(x))
        x = torch.relu(self.conv3(x))
        x = torch.relu(self.fc1(x.flatten(1)))
        return x.reshape(*batch, x.shape[-1])


def orthogonal_init_(module: nn.Module, gain: float) -> None:
    nn.init.orthogonal_(module.weight, gain=gain)
    nn.init.zeros_(module.bias)


class A3CNetwork(nn.Module):
    """All six layers under their paper names: ``state_dict`` keys are
    ``trunk.conv1.weight`` ... ``trunk.fc1.bias``, ``fc2.*`` and ``fc3.*``, and
    :meth:`layer` finds a layer by its paper name. ``forward`` returns ``(logits, value)``."""

    def __init__(self, num_actions: int, input_size: int = 88, frame_stack: int = 4):
        super().__init__()
        self.trunk = A3CTrunk(input_size, frame_stack)
        # the heads compute in fp32 under a learner's bf16 autocast (models/precision.py)
        self.fc2 = FullPrecisionLinear(self.trunk.fc1.out_features, num_actions)
        self.fc3 = FullPrecisionLinear(self.trunk.fc1.out_features, 1)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for name in TRUNK_LAYERS:
            orthogonal_init_(getattr(self.trunk, name), math.sqrt(2.0))
        orthogonal_init_(self.fc2, 1.0)
        orthogonal_init_(self.fc3, 1.0)
        self.trunk.to(memory_format=torch.channels_last)  # see A3CTrunk.forward

    def layer(self, name: str) -> nn.Module:
        """The layer called ``name`` (one of :data:`LAYER_NAMES`)."""
        if name not in LAYER_NAMES:
            raise KeyError(f"unknown layer {name!r}; expected one of {LAYER_NAMES}")
        return getattr(self.trunk, name) if name in TRUNK_LAYERS else getattr(self, name)

    def forward(self, pixels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        hidden = self.trunk(pixels)
        return self.fc2(hidden), self.fc3(hidden)


@dataclass
class A3CModules:
    """What :func:`make_a3c_modules` builds; all parts share ``network``'s parameters.

    - ``actor``: ``pixels -> hidden, logits, action (, sample_log_prob)``; a
      :class:`~torchrl.modules.ProbabilisticActor` with a Categorical over ``logits``.
    - ``critic``: ``hidden -> state_value``, the value head on the actor's
      features. Our losses always run the actor first on the same tensordict, so
      the trunk is evaluated once per batch instead of twice (which halved the
      learner's speed when the critic carried its own copy of the trunk).
    - ``value_operator``: ``pixels -> state_value``, standalone (trunk + fc3).
    - ``actor_critic``: the :class:`~torchrl.modules.ActorValueOperator` over
      trunk, policy head and value head.
    """

    network: A3CNetwork
    actor: ProbabilisticActor
    critic: ValueOperator
    value_operator: ValueOperator
    actor_critic: ActorValueOperator


def make_a3c_modules(
    num_actions: int,
    input_size: int = 88,
    frame_stack: int = 4,
    *,
    pixels_key: str = "pixels",
    device: torch.device | str = "cpu",
) -> A3CModules:
    """Builds the paper's A3C network as TorchRL modules sharing one trunk.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> modules = make_a3c_modules(num_actions=6)
        >>> td = TensorDict({"pixels": torch.zeros(2, 4, 88, 88, dtype=torch.uint8)}, [2])
        >>> td = modules.critic(modules.actor(td))
        >>> td["logits"].shape, td["state_value"].shape, td["action"].shape
        (torch.Size([2, 6]), torch.Size([2, 1]), torch.Size([2]))
    """
    network = A3CNetwork(num_actions, input_size, frame_stack).to(device)
    common = TensorDictModule(network.trunk, in_keys=[pixels_key], out_keys=["hidden"])
    policy_head = TensorDictModule(network.fc2, in_keys=["hidden"], out_keys=["logits"])
    critic = ValueOperator(network.fc3, in_keys=["hidden"], out_keys=["state_value"])
    actor = ProbabilisticActor(
        TensorDictSequential(common, policy_head),
        in_keys=["logits"],
        out_keys=["action"],
        distribution_class=Categorical,
        return_log_prob=False,
    )
    value_operator = ValueOperator(
        nn.Sequential(network.trunk, network.fc3), in_keys=[pixels_key], out_keys=["state_value"]
    )
    actor_critic = ActorValueOperator(common, policy_head, critic)
    return A3CModules(network, actor, critic, value_operator, actor_critic)
