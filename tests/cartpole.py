"""A CartPole set-up for the trainer, with an MLP actor and critic (shared by tests)."""

from __future__ import annotations

import functools

from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.envs import EnvBase, GymEnv, RewardSum, TransformedEnv
from torchrl.modules import MLP, ProbabilisticActor, ValueOperator

from torchrl_saev.objectives import TBA3CLoss
from torchrl_saev.training.trainer import TrainingParts


def cartpole_env(*, num_envs: int, seed: int) -> EnvBase:
    env = GymEnv("CartPole-v1", num_envs=num_envs, categorical_action_encoding=True)
    env = TransformedEnv(env, RewardSum(in_keys=["reward"], out_keys=["episode_score"]))
    env.set_seed(seed)
    return env


def cartpole_parts(gamma: float = 0.99, entropy_coeff: float = 0.01) -> TrainingParts:
    actor_net = MLP(in_features=4, out_features=2, num_cells=[64, 64], activation_class=nn.Tanh)
    critic_net = MLP(in_features=4, out_features=1, num_cells=[64, 64], activation_class=nn.Tanh)
    actor = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=["observation"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=Categorical,
    )
    critic = ValueOperator(critic_net, in_keys=["observation"])
    loss = TBA3CLoss(actor, critic, entropy_coeff=entropy_coeff, critic_coeff=0.5)
    loss.make_value_estimator(gamma=gamma)
    network = nn.ModuleDict({"actor": actor, "critic": critic})
    return TrainingParts(
        network=network,
        actor=actor,
        loss_module=loss,
        make_env=functools.partial(cartpole_env),
        game_over_key=("next", "done"),
    )
