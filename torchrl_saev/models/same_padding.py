"""TensorFlow-style SAME padding for convolutions.

The paper's network was built with TensorFlow's SAME padding, which pads
asymmetrically (the extra pixel goes right/bottom) when the total padding is odd.
PyTorch's ``padding="same"`` refuses strides above 1, so the padding is computed
here from the input size.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def same_padding(size: int, kernel: int, stride: int) -> tuple[int, int]:
    """(before, after) padding of TensorFlow SAME for one spatial dimension."""
    out = math.ceil(size / stride)
    total = max((out - 1) * stride + kernel - size, 0)
    return total // 2, total - total // 2


class Conv2dSame(nn.Conv2d):
    """A ``Conv2d`` with TensorFlow SAME padding; state-dict keys are those of ``Conv2d``."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        top, bottom = same_padding(x.shape[-2], self.kernel_size[0], self.stride[0])
        left, right = same_padding(x.shape[-1], self.kernel_size[1], self.stride[1])
        if top == bottom and left == right:
            # symmetric (every layer at 88x88): the convolution pads by itself; an
            # explicit F.pad copied the input and took ~14% of a forward+backward
            padding = (top, left)
        else:
            x, padding = F.pad(x, (left, right, top, bottom)), (0, 0)
        return F.conv2d(x, self.weight, self.bias, self.stride, padding, self.dilation, self.groups)
