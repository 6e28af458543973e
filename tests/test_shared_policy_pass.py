"""A loss added to an update reuses the policy's pass of the loss before it: TransferKLLoss
after TBA3CLoss (the A3C updates), DemoSupervisedLoss after SILLoss (the SIL minibatches).
The values are their formulas written out in NumPy, the gradients are those of running the
policy again, and the policy runs once."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tabular import tabular_actor_critic
from tensordict import TensorDict

from torchrl_saev.functional import paper_value_transform
from torchrl_saev.models import make_a3c_modules
from torchrl_saev.objectives import DemoSupervisedLoss, SILLoss, TBA3CLoss, TransferKLLoss
from torchrl_saev.objectives.common import total_loss

LOGITS = np.array([[0.5, -1.0, 2.0], [1.0, 1.0, 0.0], [-0.5, 0.3, 0.1], [2.0, 0.0, -2.0]])
REFERENCE = np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, -1.0]])
ACTIONS = [2, 0, 1, 0]
DEMO = [True, False, True, True]


def log_softmax(x: np.ndarray) -> np.ndarray:
    top = x.max(-1, keepdims=True)
    return x - top - np.log(np.exp(x - top).sum(-1, keepdims=True))


def counted(module: torch.nn.Module) -> list[int]:
    calls = [0]
    module.register_forward_hook(lambda *_: calls.__setitem__(0, calls[0] + 1))
    return calls


def sil_batch() -> TensorDict:
    return TensorDict(
        {
            "observation": torch.eye(4),
            "action": torch.tensor(ACTIONS),
            "return": torch.tensor([[3.0], [3.0], [-5.0], [3.0]]),
            "is_demo": torch.tensor(DEMO),
        },
        [4],
    )


def sil_update(reuse: bool):
    """SILLoss, then the KL to a reference policy and the demonstrations' NLL, on one
    tabular minibatch; returns the losses, the policy table's gradient and its calls."""
    actor, critic = tabular_actor_critic(
        torch.tensor(REFERENCE, dtype=torch.float32), torch.zeros(4)
    )
    kl = TransferKLLoss(actor, kl_coeff=0.5, reuse_logits=reuse)
    kl.set_reference()  # the REFERENCE table is pi_0, then the policy moves to LOGITS
    table = actor.module[0].module.weight
    with torch.no_grad():
        table.copy_(torch.tensor(LOGITS.T, dtype=torch.float32))
    demo = DemoSupervisedLoss(actor, demo_coeff=0.3, reuse_logits=reuse)
    calls = counted(actor.module[0].module)
    batch = sil_batch()
    losses = SILLoss(actor, critic)(batch)
    losses.update(kl(batch))
    losses.update(demo(batch))
    (grad,) = torch.autograd.grad(total_loss(losses), [table])
    return losses, grad, calls[0]


def test_after_sil_the_kl_and_the_demonstrations_term_are_their_formulas_from_one_pass():
    losses, grad, calls = sil_update(reuse=True)
    logp, ref = log_softmax(LOGITS), log_softmax(REFERENCE)
    kl = (np.exp(ref) * (ref - logp)).sum(-1).mean()
    nll = -logp[np.arange(4), ACTIONS][np.array(DEMO)].mean()
    assert float(losses["loss_transfer_kl"]) == pytest.approx(0.5 * kl, rel=1e-6)
    assert float(losses["loss_demo_supervised"]) == pytest.approx(0.3 * nll, rel=1e-6)
    assert calls == 1  # SILLoss's pass only: neither added loss ran the policy
    again, grad_again, calls_again = sil_update(reuse=False)
    assert calls_again == 3
    for key in ("loss_transfer_kl", "loss_demo_supervised", "loss_sil_policy"):
        assert float(losses[key]) == pytest.approx(float(again[key]), rel=1e-6)
    torch.testing.assert_close(grad, grad_again, rtol=1e-6, atol=1e-7)


def test_logits_without_a_graph_are_not_reused():
    """A collector's logits (stored under no_grad) are another policy's: the loss runs its
    own, as it does under no_grad."""
    actor, _ = tabular_actor_critic(torch.tensor(LOGITS, dtype=torch.float32), torch.zeros(4))
    demo = DemoSupervisedLoss(actor, demo_coeff=1.0, reuse_logits=True)
    batch = sil_batch()
    batch["logits"] = torch.zeros(4, 3)  # uniform: another NLL than the table's
    nll = -log_softmax(LOGITS)[np.arange(4), ACTIONS][np.array(DEMO)].mean()
    assert float(demo(batch)["demo_nll"]) == pytest.approx(nll, rel=1e-6)
    batch["logits"] = torch.zeros(4, 3, requires_grad=True)  # with a graph: used
    assert float(demo(batch)["demo_nll"]) == pytest.approx(np.log(3), rel=1e-6)
    with torch.no_grad():
        assert float(demo(batch)["demo_nll"]) == pytest.approx(nll, rel=1e-6)


def segment() -> TensorDict:
    generator = torch.Generator().manual_seed(3)
    pixels = torch.randint(0, 256, (6, 4, 88, 88), generator=generator, dtype=torch.uint8)
    done = torch.tensor([False, False, True, False, False, False])[:, None]
    return TensorDict(
        {
            "pixels": pixels,
            "action": torch.randint(0, 4, (6,), generator=generator),
            # a collector's logits, without a graph
            "logits": torch.randn(6, 4, generator=generator),
            "next": {
                "pixels": torch.roll(pixels, -1, 0),
                "reward": torch.randn(6, 1, generator=generator),
                "done": done,
                "terminated": done,
                "truncated": torch.zeros_like(done),
            },
        },
        [6],
    )


def a3c_update(reuse: bool):
    torch.manual_seed(0)
    modules = make_a3c_modules(4)
    loss = TBA3CLoss(modules.actor, modules.critic)
    loss.make_value_estimator(value_transform=paper_value_transform())
    kl = TransferKLLoss(modules.actor, kl_coeff=0.7, reuse_logits=reuse)
    kl.set_reference()
    with torch.no_grad():
        modules.network.fc2.bias.add_(torch.tensor([0.5, 0.0, -0.5, 0.2]))
    calls = counted(modules.network.trunk)
    params = [p for p in modules.network.parameters() if p.requires_grad]
    batch = segment()
    losses = loss(batch)
    losses.update(kl(batch))
    grads = torch.autograd.grad(total_loss(losses), params)
    return losses, grads, calls[0]


def test_after_tba3c_the_kl_reads_its_pass_with_the_same_penalty_and_gradients():
    losses, grads, calls = a3c_update(reuse=True)
    again, grads_again, calls_again = a3c_update(reuse=False)
    # TBA3CLoss's one pass over the segment and its bootstrap state; the KL runs the
    # policy a second time only without reuse (the reference is a copy, not counted)
    assert (calls, calls_again) == (1, 2)
    assert float(losses["loss_transfer_kl"]) > 0
    for key in ("loss_transfer_kl", "loss_objective", "loss_critic"):
        assert float(losses[key]) == pytest.approx(float(again[key]), rel=1e-5)
    for grad, grad_again in zip(grads, grads_again, strict=True):
        torch.testing.assert_close(grad, grad_again, rtol=1e-4, atol=1e-6)
