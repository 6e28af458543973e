"""Return targets of the paper, with or without the transformed Bellman operator.

Tensors follow :mod:`torchrl.objectives.value.functional`: shape ``[*B, T, 1]``
with time at dim -2. ``value_transform`` is any
:class:`torchrl.modules.ValueTransform`; the paper uses
``SignedHyperbolicValueTransform(epsilon=1e-2)`` (the ``h`` of its equation 3).
Without a transform both functions give plain discounted returns.
"""

from __future__ import annotations

import torch
from torchrl.modules import SignedHyperbolicValueTransform, ValueTransform

#: epsilon of the paper's h (Table 2).
PAPER_EPSILON = 1e-2


def paper_value_transform() -> SignedHyperbolicValueTransform:
    """The paper's h: ``sign(z)(sqrt(|z|+1)-1) + 1e-2 z``."""
    return SignedHyperbolicValueTransform(epsilon=PAPER_EPSILON)


def _check_time_major(name: str, tensor: torch.Tensor) -> None:
    if tensor.ndim < 2 or tensor.shape[-1] != 1:
        raise ValueError(
            f"{name} must be shaped [*B, T, 1] (time at dim -2), got {tuple(tensor.shape)}"
        )


def _backup(reward: torch.Tensor, future: torch.Tensor, gamma: float, transform) -> torch.Tensor:
    """One backward step: ``r + gamma * R`` in raw space, ``h(r + gamma h^-1(R))`` with h."""
    if transform is None:
        return reward + gamma * future
    return transform(reward + gamma * transform.inverse(future))


def transformed_nstep_return(
    reward: torch.Tensor,
    done: torch.Tensor,
    bootstrap_value: torch.Tensor,
    *,
    gamma: float,
    value_transform: ValueTransform | None = None,
    terminated: torch.Tensor | None = None,
) -> torch.Tensor:
    r"""A3C's n-step targets over a ``t_max`` segment, optionally transformed.

    Backwards over the segment, starting from ``R = bootstrap``:

    .. math::
        R \leftarrow h\big(r_t + \gamma\, h^{-1}(R)\big)

    where ``R`` restarts from 0 after a terminal step and from the step's own
    bootstrap value after a step that is ``done`` but not ``terminated`` (a
    truncation). With ``value_transform=None`` (``h`` the identity) this is the
    plain n-step return, identical to TorchRL's
    :func:`~torchrl.objectives.value.functional.td1_return_estimate`.

    Args:
        reward: ``[*B, T, 1]`` raw rewards.
        done: ``[*B, T, 1]`` end of a trajectory after step ``t``.
        bootstrap_value: value of the next state, in the transformed space when a
            transform is given: either ``[*B, T, 1]`` (``V(s_{t+1})`` for every
            step, as TorchRL's ``("next", "state_value")``) or ``[*B, 1, 1]``
            (the value after the last step only; then a ``done`` step inside the
            segment must be terminal).
        gamma: discount factor.
        value_transform: ``h``; ``None`` for plain returns.
        terminated: ``[*B, T, 1]`` true terminals (no bootstrap). Defaults to ``done``.

    Returns:
        ``[*B, T, 1]`` targets, in the transformed space when a transform is given.

    Examples:
        >>> import torch
        >>> from torchrl_saev.functional import paper_value_transform, transformed_nstep_return
        >>> reward = torch.tensor([[1.0], [0.0], [2.0]])
        >>> done = torch.zeros(3, 1, dtype=torch.bool)
        >>> transformed_nstep_return(reward, done, torch.tensor([[0.0]]), gamma=0.5)
        tensor([[1.5000],
                [1.0000],
                [2.0000]])
    """
    _check_time_major("reward", reward)
    terminated = done if terminated is None else terminated
    time = reward.shape[-2]
    done, terminated = done.bool(), terminated.bool()
    per_step = bootstrap_value.shape[-2] == time
    if not per_step and bootstrap_value.shape[-2] != 1:
        raise ValueError(
            f"bootstrap_value must have {time} or 1 entries at dim -2, "
            f"got shape {tuple(bootstrap_value.shape)}"
        )
    if not per_step and bool((done & ~terminated)[..., :-1, :].any()):
        raise ValueError(
            "a truncated (done but not terminated) step inside the segment needs "
            "per-step bootstrap values shaped like reward"
        )
    returns = torch.empty_like(reward)
    future = bootstrap_value.select(-2, time - 1 if per_step else 0).to(reward.dtype)
    for t in range(time - 1, -1, -1):
        if per_step and t < time - 1:
            # after a truncation the next state belongs to the old episode: bootstrap on it
            future = torch.where(done[..., t, :], bootstrap_value[..., t, :], future)
        future = torch.where(terminated[..., t, :], torch.zeros_like(future), future)
        future = _backup(reward[..., t, :], future, gamma, value_transform)
        returns[..., t, :] = future
    return returns


def transformed_episode_return(
    reward: torch.Tensor,
    terminated: torch.Tensor,
    *,
    gamma: float,
    value_transform: ValueTransform | None = None,
) -> torch.Tensor:
    r"""Monte-Carlo returns of whole episodes, for demonstrations and SIL.

    Backwards per segment ending at each ``terminated`` step ``T``:

    .. math::
        G_T = h(r_T), \qquad G_t = h\big(r_t + \gamma\, h^{-1}(G_{t+1})\big)

    A segment cut off without a terminal (the end of a demonstration file, or a
    game stopped by a time limit) is treated as if it ended there: its last step
    gets ``G = h(r)``, i.e. nothing is assumed about rewards that were never
    recorded. This under-estimates the true return of a cut-off segment, which
    for SIL only makes imitation more conservative.

    Args:
        reward: ``[*B, T, 1]`` raw rewards.
        terminated: ``[*B, T, 1]`` end of a segment after step ``t`` (a life loss
            when life loss is terminal, or game over).
        gamma: discount factor.
        value_transform: ``h``; ``None`` for plain discounted returns.

    Returns:
        ``[*B, T, 1]`` returns, transformed when ``value_transform`` is given.

    Examples:
        >>> import torch
        >>> from torchrl_saev.functional import transformed_episode_return
        >>> reward = torch.tensor([[1.0], [1.0], [3.0], [4.0]])
        >>> terminated = torch.tensor([[False], [True], [False], [True]])
        >>> transformed_episode_return(reward, terminated, gamma=0.5)
        tensor([[1.5000],
                [1.0000],
                [5.0000],
                [4.0000]])
    """
    _check_time_major("reward", reward)
    _check_time_major("terminated", terminated)
    if terminated.shape != reward.shape:
        raise ValueError(
            f"terminated shape {tuple(terminated.shape)} differs from reward shape "
            f"{tuple(reward.shape)}"
        )
    time = reward.shape[-2]
    rows = reward.reshape(-1, time)
    ends = terminated.reshape(-1, time).bool().clone()
    ends[:, -1] = True  # a cut-off segment ends where the data does
    # One backward pass over all segments at once: each segment is right-aligned in a
    # [segments, longest] matrix so that the recursion over its columns runs every
    # segment in lock-step (a demo file of 14,504 steps and 26 lives: 2.5 s -> 0.1 s).
    ends = ends.flatten()
    segment = torch.cumsum(ends.long(), 0) - ends.long()
    end_index = ends.nonzero().flatten()
    from_end = end_index[segment] - torch.arange(segment.numel(), device=segment.device)
    longest = int(from_end.max()) + 1
    column = longest - 1 - from_end
    padded = reward.new_zeros(end_index.numel(), longest)
    padded[segment, column] = rows.flatten()
    out = torch.empty_like(padded)
    future = padded.new_zeros(end_index.numel())
    for j in range(longest - 1, -1, -1):
        future = _backup(padded[:, j], future, gamma, value_transform)
        out[:, j] = future
    return out[segment, column].reshape(reward.shape)
