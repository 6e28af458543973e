"""What the A3C network looks at: Grad-CAM and gradient saliency maps, and their grid.

For a batch of states and the action the policy chooses in each (the argmax of its
logits), three maps at the input size, each a float32 NumPy array ``[N, S, S]``:

- ``gradcam_action``: Grad-CAM (Selvaraju et al., 2017) on conv3 for the chosen action's
  logit: ``ReLU(sum_k alpha_k A_k)``, ``A_k`` conv3's k-th output channel (11x11, before its
  ReLU) and ``alpha_k`` the mean over space of ``d logit / d A_k``, upsampled bilinearly;
- ``gradcam_value``: the same for the value output;
- ``saliency``: the plain gradient (Simonyan et al., 2014) ``|d logit / d input|`` of the
  chosen action's logit, the max over the stacked frames.

captum (the ``inspect`` extra) computes them; :func:`import_captum` names the extra when
it is missing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np
import torch
from matplotlib.figure import Figure

from torchrl_saev.models import A3CNetwork
from torchrl_saev.reporting.runs import ReportError

EXTRA_HINT = "pip install 'torchrl_saev[inspect]'"
#: the three maps of each network, in the grid's column order
MAP_TITLES = ("Grad-CAM action", "Grad-CAM value", "saliency action")
DEFAULT_TITLE = (
    "Grad-CAM on conv3 for the chosen (argmax) action's logit and for the value\n"
    "saliency: |d logit / d input| of the chosen action, max over the stacked frames\n"
    "each map scaled to its own maximum"
)
_CELL_INCHES = 1.5


class SaliencyError(ReportError):
    """The maps cannot be computed (captum missing)."""


def import_captum() -> ModuleType:
    """``captum.attr``, or :class:`SaliencyError` naming the extra to install."""
    try:
        import captum.attr
    except ImportError:
        raise SaliencyError(
            f"saliency maps need the captum package, which is not installed: {EXTRA_HINT}"
        ) from None
    return captum.attr


@dataclass(frozen=True)
class SaliencyMaps:
    """One network's maps on ``N`` states of input size ``S``.

    ``frames`` uint8 ``[N, S, S]``: each state's newest frame, the one the maps are drawn
    on; ``actions`` int64 ``[N]``: the chosen actions (argmax of the logits); the maps
    float32 ``[N, S, S]``, >= 0, unscaled (see the module docstring).
    """

    frames: np.ndarray
    actions: np.ndarray
    gradcam_action: np.ndarray
    gradcam_value: np.ndarray
    saliency: np.ndarray

    def maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The three maps in the order of :data:`MAP_TITLES`."""
        return self.gradcam_action, self.gradcam_value, self.saliency


def _as_input(pixels: torch.Tensor) -> torch.Tensor:
    # the trunk scales a float input by 1/255 as it does uint8 frames, so the network sees
    # what it was trained on, and the gradient with respect to the input exists; detached,
    # so that asking for that gradient leaves the caller's tensor as it is
    return pixels.detach().to(torch.float32).requires_grad_()


def _logits(network: A3CNetwork) -> Callable[[torch.Tensor], torch.Tensor]:
    return lambda x: network(x)[0]


def _value(network: A3CNetwork) -> Callable[[torch.Tensor], torch.Tensor]:
    return lambda x: network(x)[1]


def chosen_actions(network: A3CNetwork, pixels: torch.Tensor) -> torch.Tensor:
    """int64 ``[N]``: the argmax of the policy logits on uint8 ``pixels`` ``[N, C, S, S]``."""
    with torch.no_grad():
        return network(pixels)[0].argmax(-1)


def grad_cam(
    network: A3CNetwork, pixels: torch.Tensor, actions: torch.Tensor | None = None
) -> np.ndarray:
    """Grad-CAM on conv3, float32 ``[N, S, S]``: for the logit of ``actions`` (int64
    ``[N]``), or for the value when ``actions`` is None."""
    attr = import_captum()
    forward, target = (_value(network), 0) if actions is None else (_logits(network), actions)
    cam = attr.LayerGradCam(forward, network.trunk.conv3).attribute(
        _as_input(pixels), target=target, relu_attributions=True
    )
    size = tuple(pixels.shape[-2:])
    cam = attr.LayerAttribution.interpolate(cam, size, interpolate_mode="bilinear")
    return cam[:, 0].detach().numpy()


def gradient_saliency(
    network: A3CNetwork, pixels: torch.Tensor, actions: torch.Tensor
) -> np.ndarray:
    """``|d logit / d input|`` of ``actions``' logits, the max over the stacked frames:
    float32 ``[N, S, S]``."""
    attr = import_captum()
    grads = attr.Saliency(_logits(network)).attribute(_as_input(pixels), target=actions, abs=True)
    return grads.amax(dim=1).detach().numpy()


def saliency_maps(network: A3CNetwork, pixels: torch.Tensor) -> SaliencyMaps:
    """The three maps of ``network`` on uint8 ``pixels`` ``[N, C, S, S]`` (network inputs)."""
    actions = chosen_actions(network, pixels)
    return SaliencyMaps(
        frames=pixels[:, -1].numpy(),
        actions=actions.numpy(),
        gradcam_action=grad_cam(network, pixels, actions),
        gradcam_value=grad_cam(network, pixels),
        saliency=gradient_saliency(network, pixels, actions),
    )


def _scaled(saliency_map: np.ndarray) -> np.ndarray:
    top = float(saliency_map.max())
    return saliency_map / top if top > 0 else saliency_map


def _blank(ax) -> None:
    ax.set_xticks([])
    ax.set_yticks([])


def plot_saliency_grid(
    columns: Sequence[tuple[str, SaliencyMaps]],
    row_labels: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """One row per state: its frame, then for each ``(label, maps)`` of ``columns`` the
    three maps overlaid on the frame (each map scaled to its own maximum); the chosen
    action (``action_names[a]`` or its index) is written in the Grad-CAM action cell.
    The frame column shows the first network's frames."""
    if not columns:
        raise ValueError("plot_saliency_grid needs at least one network's maps")
    rows = len(columns[0][1].frames)
    width = _CELL_INCHES * (1 + len(MAP_TITLES) * len(columns))
    fig = Figure(figsize=(width, _CELL_INCHES * rows + 1.0), layout="constrained")
    ratios = [1] + [len(MAP_TITLES)] * len(columns)
    panels = fig.subfigures(1, 1 + len(columns), width_ratios=ratios, squeeze=False)[0]
    frames_axes = panels[0].subplots(rows, 1, squeeze=False)[:, 0]
    panels[0].suptitle("frame", fontsize=9)
    for i, ax in enumerate(frames_axes):
        ax.imshow(columns[0][1].frames[i], cmap="gray", vmin=0, vmax=255)
        _blank(ax)
        if row_labels is not None:
            ax.set_ylabel(row_labels[i], fontsize=7)
    for panel, (label, maps) in zip(panels[1:], columns, strict=True):
        panel.suptitle(label, fontsize=9)
        axes = panel.subplots(rows, len(MAP_TITLES), squeeze=False)
        for j, (map_title, saliency_map) in enumerate(zip(MAP_TITLES, maps.maps(), strict=True)):
            axes[0, j].set_title(map_title, fontsize=8)
            for i in range(rows):
                ax = axes[i, j]
                ax.imshow(maps.frames[i], cmap="gray", vmin=0, vmax=255)
                scaled = _scaled(saliency_map[i])
                # opaque where the map is high: the frame stays visible where it is low
                ax.imshow(scaled, cmap="jet", alpha=0.75 * scaled, vmin=0, vmax=1)
                _blank(ax)
                if j == 0:
                    action = int(maps.actions[i])
                    name = action_names[action] if action_names is not None else str(action)
                    ax.text(1, 1, name, color="white", fontsize=6, va="top", backgroundcolor="k")
    fig.suptitle(title or DEFAULT_TITLE, fontsize=8)
    return fig
