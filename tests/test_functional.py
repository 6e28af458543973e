"""Return targets against hand-computed numbers and TorchRL's TD(1)."""

from __future__ import annotations

import math

import pytest
import torch
from torchrl.objectives.value.functional import td1_return_estimate

from torchrl_saev.functional import (
    paper_value_transform,
    transformed_episode_return,
    transformed_nstep_return,
)


def h(z: float) -> float:
    """The paper's h, written out independently of TorchRL's transform."""
    return math.copysign(math.sqrt(abs(z) + 1) - 1, z) + 1e-2 * z


def col(*values, dtype=torch.float32) -> torch.Tensor:
    return torch.tensor(values, dtype=dtype).unsqueeze(-1)


H = paper_value_transform()


def test_h_is_torchrls_signed_hyperbolic_with_paper_epsilon():
    z = torch.tensor([-30.0, -1.0, 0.0, 3.0, 100.0])
    torch.testing.assert_close(H(z), torch.tensor([h(v) for v in z.tolist()]))
    torch.testing.assert_close(H.inverse(H(z)), z)


def test_nstep_plain_by_hand():
    # r = 1, 2; bootstrap 4; gamma 0.5: R1 = 2 + 2 = 4, R0 = 1 + 2 = 3
    out = transformed_nstep_return(col(1, 2), col(0, 0, dtype=torch.bool), col(4), gamma=0.5)
    torch.testing.assert_close(out, col(3, 4))


def test_nstep_transformed_by_hand():
    # V(s_2) = h(4) in h-space: R1 = h(2 + 0.5 * 4) = h(4), R0 = h(1 + 0.5 * 4) = h(3) = 1.03
    out = transformed_nstep_return(
        col(1, 2), col(0, 0, dtype=torch.bool), col(h(4)), gamma=0.5, value_transform=H
    )
    torch.testing.assert_close(out, col(1.03, h(4)))


def test_nstep_restarts_after_a_terminal_inside_the_segment():
    done = col(0, 1, 0, dtype=torch.bool)
    plain = transformed_nstep_return(col(1, 2, 3), done, col(4), gamma=0.5)
    torch.testing.assert_close(plain, col(2, 2, 5))
    tb = transformed_nstep_return(col(1, 2, 3), done, col(h(4)), gamma=0.5, value_transform=H)
    torch.testing.assert_close(tb, col(h(2), h(2), h(5)))


def test_nstep_bootstraps_on_a_truncation_inside_the_segment():
    done = col(0, 1, 0, dtype=torch.bool)
    terminated = col(0, 0, 0, dtype=torch.bool)
    next_value = col(9, 6, 4)
    out = transformed_nstep_return(col(1, 2, 3), done, next_value, gamma=0.5, terminated=terminated)
    # R1 = 2 + 0.5 * V(s_2 of the old episode) = 5; R0 = 1 + 0.5 * 5
    torch.testing.assert_close(out, col(3.5, 5, 5))
    with pytest.raises(ValueError, match="per-step bootstrap values"):
        transformed_nstep_return(col(1, 2, 3), done, col(4), gamma=0.5, terminated=terminated)


@pytest.mark.parametrize("seed", [0, 1])
def test_nstep_plain_equals_torchrl_td1(seed):
    g = torch.Generator().manual_seed(seed)
    reward = torch.randn(3, 20, 1, generator=g)
    done = torch.rand(3, 20, 1, generator=g) < 0.15
    terminated = done & (torch.rand(3, 20, 1, generator=g) < 0.5)
    next_value = torch.randn(3, 20, 1, generator=g)
    ours = transformed_nstep_return(reward, done, next_value, gamma=0.99, terminated=terminated)
    theirs = td1_return_estimate(0.99, next_value, reward, done, terminated)
    torch.testing.assert_close(ours, theirs)
    # with h, the targets are h of the raw targets bootstrapped on h^-1(V)
    tb = transformed_nstep_return(
        reward, done, next_value, gamma=0.99, terminated=terminated, value_transform=H
    )
    raw = td1_return_estimate(0.99, H.inverse(next_value), reward, done, terminated)
    torch.testing.assert_close(tb, H(raw), rtol=1e-4, atol=1e-4)


def test_nstep_rejects_bad_shapes():
    with pytest.raises(ValueError, match=r"\[\*B, T, 1\]"):
        transformed_nstep_return(torch.zeros(5), torch.zeros(5), torch.zeros(1), gamma=0.9)
    with pytest.raises(ValueError, match="bootstrap_value must have 3 or 1"):
        transformed_nstep_return(col(1, 2, 3), col(0, 0, 0, dtype=torch.bool), col(1, 2), gamma=0.9)


def test_episode_return_plain_by_hand():
    reward = col(1, 1, 3, 4, 5)
    terminated = col(0, 1, 0, 1, 0, dtype=torch.bool)
    out = transformed_episode_return(reward, terminated, gamma=0.5)
    # segments [1, 1] and [3, 4] end at terminals; [5] is cut off and gets G = r
    torch.testing.assert_close(out, col(1.5, 1, 5, 4, 5))


def test_episode_return_transformed_by_hand():
    # G2 = h(2); G1 = h(0 + 0.5 h^-1(G2)) = h(1); G0 = h(1 + 0.5 * 1) = h(1.5)
    out = transformed_episode_return(
        col(1, 0, 2), col(0, 0, 1, dtype=torch.bool), gamma=0.5, value_transform=H
    )
    torch.testing.assert_close(out, col(0.5961388, 0.4242136, 0.7520508))
    assert h(1.5) == pytest.approx(0.5961388, abs=1e-6)


def test_episode_return_batched_rows_and_long_segments():
    g = torch.Generator().manual_seed(3)
    reward = torch.randn(2, 300, 1, generator=g)
    terminated = torch.rand(2, 300, 1, generator=g) < 0.02
    out = transformed_episode_return(reward, terminated, gamma=0.99, value_transform=H)
    # reference: a plain per-row loop, h applied to the raw discounted return
    for row in range(2):
        future = 0.0
        for t in range(299, -1, -1):
            future = 0.0 if (terminated[row, t, 0] or t == 299) else future
            future = reward[row, t, 0].item() + 0.99 * future
            assert out[row, t, 0].item() == pytest.approx(h(future), rel=1e-4, abs=1e-4)


def test_episode_return_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="differs from reward shape"):
        transformed_episode_return(col(1, 2), col(1, dtype=torch.bool), gamma=0.9)
