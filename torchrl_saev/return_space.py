"""The reward and return scale every learner of a run works in, decided once.

Plain A3C learns on clipped rewards ``sign(r)`` with plain discounted returns; A3CTB
on raw rewards with the paper's ``h`` (the transformed Bellman operator); the
authors' code optionally shifts rewards by ``c * sign(r)``. The actors' env, the
demonstrations' returns for pre-training, the SIL memory's returns and the A3C
loss's targets must all agree on it, or a pre-trained value head predicts another
quantity than the critic regresses to. :class:`ReturnSpace` is that one decision:
built from the config by the entry points, handed to each of them, and stored in
every checkpoint so that a pre-training of another space is refused on transfer.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import torch
from torchrl.modules import ValueTransform

from torchrl_saev.functional import paper_value_transform, transformed_episode_return


class ReturnSpaceError(ValueError):
    """A network trained for one return space is used in another."""


@dataclass(frozen=True)
class ReturnSpace:
    """Rewards and returns as the learners see them.

    Args:
        gamma: the discount factor.
        transformed: returns and values in ``h``-space (the paper's ``h``,
            :func:`~torchrl_saev.functional.paper_value_transform`), as A3CTB.
        clip_rewards: rewards clipped to ``sign(r)``, as plain A3C.
        reward_shift: ``c`` of the authors' optional ``r + c * sign(r)`` (after
            clipping); 0 is off.

    Examples:
        >>> import torch
        >>> space = ReturnSpace(gamma=0.99, transformed=False, clip_rewards=True)
        >>> space.reward(torch.tensor([-3.0, 0.0, 10.0]))
        tensor([-1.,  0.,  1.])
        >>> space.value_transform is None
        True
    """

    gamma: float = 0.99
    transformed: bool = True
    clip_rewards: bool = False
    reward_shift: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"ReturnSpace: gamma must be in [0, 1], got {self.gamma}")

    @property
    def value_transform(self) -> ValueTransform | None:
        """``h`` when the returns are transformed, else ``None`` (the identity)."""
        return paper_value_transform() if self.transformed else None

    def reward(self, raw: torch.Tensor) -> torch.Tensor:
        """The learner's reward for raw game points ``raw``: ``sign(r)`` when clipped,
        then ``+ c * sign(r)``; what the actors' env hands the learners."""
        reward = raw.sign() if self.clip_rewards else raw
        return reward + self.reward_shift * reward.sign()

    def episode_returns(self, raw: torch.Tensor, ends: torch.Tensor) -> torch.Tensor:
        """Monte-Carlo returns ``[*B, T, 1]`` of segments of raw rewards ending at ``ends``
        (:func:`~torchrl_saev.functional.transformed_episode_return` on :meth:`reward`)."""
        return transformed_episode_return(
            self.reward(raw), ends, gamma=self.gamma, value_transform=self.value_transform
        )

    def to_dict(self) -> dict[str, Any]:
        """What a checkpoint stores (:meth:`from_dict` reads it back)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, stored: Mapping[str, Any]) -> ReturnSpace:
        return cls(
            gamma=float(stored["gamma"]),
            transformed=bool(stored["transformed"]),
            clip_rewards=bool(stored["clip_rewards"]),
            reward_shift=float(stored.get("reward_shift", 0.0)),
        )

    @classmethod
    def of_settings(cls, loss: Mapping[str, Any], algo: Mapping[str, Any]) -> ReturnSpace:
        """The learners' space from the ``loss`` and ``algo`` settings: ``loss.gamma``,
        ``algo.transformed``, ``algo.clip_rewards`` and ``loss.reward_shift``."""
        return cls(
            gamma=float(loss["gamma"]),
            transformed=bool(algo.get("transformed", False)),
            clip_rewards=bool(algo.get("clip_rewards", False)),
            reward_shift=float(loss.get("reward_shift") or 0.0),
        )

    def cache_key(self) -> dict[str, Any]:
        """The pre-training cache key's ``"returns"`` entry; ``reward_shift`` only when
        used, so that the caches written before it existed stay valid."""
        key: dict[str, Any] = {
            "gamma": self.gamma,
            "transformed": self.transformed,
            "clip_rewards": self.clip_rewards,
        }
        if self.reward_shift:
            key["reward_shift"] = self.reward_shift
        return key

    def describe(self) -> str:
        """One line for messages, e.g. ``raw rewards, h-transformed returns, gamma 0.99``."""
        rewards = "clipped rewards" if self.clip_rewards else "raw rewards"
        if self.reward_shift:
            rewards += f" shifted by {self.reward_shift:g} sign(r)"
        returns = "h-transformed returns" if self.transformed else "plain returns"
        return f"{rewards}, {returns}, gamma {self.gamma:g}"


def check_same_space(learner: ReturnSpace, trained: ReturnSpace, what: str) -> None:
    """Raises :class:`ReturnSpaceError` naming both spaces when they differ."""
    if learner != trained:
        raise ReturnSpaceError(
            f"{what} learned values in another return space ({trained.describe()}) than "
            f"this run's learner ({learner.describe()}): pre-train with this run's algo and "
            "loss settings, or transfer with pretrain.value=false"
        )
