"""The autoencoder decoder of [AE] and [SL+V+AE] pre-training (the paper's Figure 4).

fc 512 -> 7744 (ReLU), reshape to 64x11x11, deconv 3x3/1 64 (ReLU), deconv
4x4/2 32 (ReLU), deconv 8x8/4 4 (linear), all with TensorFlow SAME padding.
The decoder mirrors the trunk: each transposed convolution produces the size
that the matching convolution of :class:`~torchrl_saev.models.A3CTrunk` reads,
so the output has the input's shape ``[4, S, S]``: 11 -> 11 -> 22 -> 88 for the
paper's 88x88 input, and 11 -> 11 -> 21 -> 84 for an 84x84 input.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_saev.models.a3c import A3CModules, A3CNetwork, feature_size, orthogonal_init_


class ConvTranspose2dSame(nn.ConvTranspose2d):
    """A transposed convolution with TensorFlow SAME semantics and a fixed output size.

    TensorFlow's ``conv2d_transpose(..., padding="SAME")`` is the gradient of a
    SAME convolution from ``output_size`` down to the input's size: the full
    transposed output ``(n - 1) * stride + kernel`` is cropped by the SAME
    padding of that convolution (the extra pixel on the right/bottom). Sizes
    that no SAME convolution maps to the input's size raise ``ValueError``.
    """

    def __init__(
        self, in_channels: int, out_channels: int, kernel: int, stride: int, output_size: int
    ):
        super().__init__(in_channels, out_channels, kernel, stride=stride)
        self.output_size = output_size

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        size, kernel, stride = x.shape[-1], self.kernel_size[0], self.stride[0]
        if math.ceil(self.output_size / stride) != size or x.shape[-2] != size:
            raise ValueError(
                f"ConvTranspose2dSame({kernel}x{kernel}/{stride}) cannot map a "
                f"{tuple(x.shape[-2:])} input to {self.output_size}x{self.output_size}: "
                f"a SAME convolution of {self.output_size} gives "
                f"{math.ceil(self.output_size / stride)}"
            )
        full = super().forward(x)
        crop = full.shape[-1] - self.output_size
        # a negative crop (kernel < stride) pads zeros after, as TF's gradient does
        before = max(crop, 0) // 2
        after = crop - before
        return F.pad(full, (-before, -after, -before, -after))


class A3CDecoder(nn.Module):
    """Features ``[*B, 512]`` -> reconstruction ``[*B, frame_stack, S, S]`` (linear output,
    to be compared with the input scaled to [0, 1]).

    Layers are named in the order they are applied: ``fc``, ``deconv1`` (3x3/1,
    64), ``deconv2`` (4x4/2, 32), ``deconv3`` (8x8/4, ``frame_stack``).
    Initialisation follows the network's: orthogonal with gain sqrt(2) before a
    ReLU, 1.0 for the linear output, zero biases.
    """

    def __init__(self, input_size: int = 88, frame_stack: int = 4, hidden: int = 512):
        super().__init__()
        size1 = math.ceil(input_size / 4)  # conv1's output size, conv2's input
        size3 = feature_size(input_size)
        self.input_size = input_size
        self.size3 = size3
        self.fc = nn.Linear(hidden, 64 * size3 * size3)
        self.deconv1 = ConvTranspose2dSame(64, 64, 3, 1, output_size=size3)
        self.deconv2 = ConvTranspose2dSame(64, 32, 4, 2, output_size=size1)
        self.deconv3 = ConvTranspose2dSame(32, frame_stack, 8, 4, output_size=input_size)
        for layer in (self.fc, self.deconv1, self.deconv2):
            orthogonal_init_(layer, math.sqrt(2.0))
        orthogonal_init_(self.deconv3, 1.0)

    def forward(self, hidden: torch.Tensor) -> torch.Tensor:
        batch = hidden.shape[:-1]
        x = torch.relu(self.fc(hidden.reshape(-1, hidden.shape[-1])))
        x = x.reshape(-1, 64, self.size3, self.size3)
        x = torch.relu(self.deconv1(x))
        x = torch.relu(self.deconv2(x))
        x = self.deconv3(x)
        return x.reshape(*batch, *x.shape[1:])


def make_decoder(
    modules: A3CModules | A3CNetwork,
    *,
    hidden_key: str = "hidden",
    out_key: str = "reconstruction",
) -> TensorDictModule:
    """The decoder as a ``TensorDictModule`` reading the shared trunk's features.

    The decoder reads ``hidden`` as written by ``modules.actor`` (the output of
    fc1), so run the actor first; its input size and frame stack are those of
    the trunk.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_saev.models import make_a3c_modules
        >>> modules = make_a3c_modules(num_actions=9)
        >>> decoder = make_decoder(modules)
        >>> td = TensorDict({"pixels": torch.zeros(2, 4, 88, 88, dtype=torch.uint8)}, [2])
        >>> decoder(modules.actor(td))["reconstruction"].shape
        torch.Size([2, 4, 88, 88])
    """
    network = modules.network if isinstance(modules, A3CModules) else modules
    if not isinstance(network, A3CNetwork):
        raise TypeError(f"make_decoder expects A3CModules or A3CNetwork, got {type(modules)}")
    trunk = network.trunk
    decoder = A3CDecoder(trunk.input_size, trunk.frame_stack, trunk.fc1.out_features)
    device = trunk.fc1.weight.device
    return TensorDictModule(decoder.to(device), in_keys=[hidden_key], out_keys=[out_key])
