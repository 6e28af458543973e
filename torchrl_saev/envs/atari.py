"""The Atari environment, with frames made exactly like the human demonstrations.

One agent step repeats the action for 4 ALE frames and sums the rewards; the
observation is ``frames.observe`` of the last two frames (max, RGB2GRAY, area
resize to 84), resized to ``input_size`` and stacked ``frame_stack`` deep.

A new game starts with 1..``noop_max`` single no-op frames, the reset after a lost
life with one no-op step. Then, where the game has FIRE, a reset plays a FIRE step
and a step of the game's action 2 (its minimal set's index 2: RIGHT in Pong and
Breakout), as the authors' FireResetEnv does; it wraps their EpisodicLifeEnv, so
this follows every life loss too, and a FIRE or action-2 step that ends the game
(or, with episodic life, a life) is followed by the reset it wraps: a new game, or
the no-op step.

With ``episodic_life`` a lost life is ``terminated`` for learning while the game
goes on; besides ``"pixels"`` the env reports ``"episode_score"`` (the whole game's
raw score, valid where ``"game_over"`` is set), ``"game_over"`` and ``"lives"``, so
testing scores are always over whole games.

Why a ``gymnasium.Wrapper`` under TorchRL's ``GymWrapper`` and not TorchRL transforms:
the per-frame work (skip, max, grey, resize, stack, no-ops, FIRE, episodic life) ran at
~580 env steps/s as TorchRL transforms against ~2,300 env steps/s in a numpy + cv2
gymnasium wrapper on this machine, so TorchRL only converts the finished frames.
"""

from __future__ import annotations

import functools

import ale_py
import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from torchrl.data import Categorical, Unbounded
from torchrl.envs import EnvBase, GymWrapper, default_info_dict_reader

from torchrl_saev.envs.frames import observe, resize_to_input
from torchrl_saev.envs.games import make_game_env, minimal_action_set, resolve_game

ACTION_REPEAT = 4
NOOP = ale_py.Action.NOOP.value
FIRE = ale_py.Action.FIRE.value
INFO_KEYS = ("episode_score", "game_over", "lives")


class AtariFrames(gym.Wrapper):
    """Action repeat, frame max/grey/resize/stack, no-op + FIRE resets and episodic life.

    It drives the ALE directly (``ale.act``/``getScreenRGB`` into reused buffers): the
    ``AtariEnv.step`` path would build an observation for every one of the 4 frames.

    Args:
        env: a ``<Game>NoFrameskip-v4`` env (frameskip 1, no sticky actions).
        game: canonical game name; its minimal action set maps action indices to ALE ids.
        input_size: side of the square network input (84 keeps the demonstration size).
        frame_stack: number of stacked grey frames.
        episodic_life: mark a life loss as terminal while the game continues.
        noop_max: reset plays ``randint(1, noop_max)`` no-op frames (none if 0).
        clip_rewards: return ``sign(reward)``; ``episode_score`` stays raw.
    """

    def __init__(
        self,
        env: gym.Env,
        *,
        game: str,
        input_size: int = 88,
        frame_stack: int = 4,
        episodic_life: bool = True,
        noop_max: int = 30,
        clip_rewards: bool = False,
    ) -> None:
        super().__init__(env)
        _check_positive("input_size", input_size)
        _check_positive("frame_stack", frame_stack)
        if noop_max < 0:
            raise ValueError(f"atari.py: noop_max must be >= 0, got {noop_max}")
        self._ale = env.unwrapped.ale
        self._actions = minimal_action_set(game)
        # the authors' FireResetEnv asserts these; every ALE game with FIRE has them
        self._fire_reset = len(self._actions) >= 3 and self._actions[1] == FIRE
        self._input_size = input_size
        self._frame_stack = frame_stack
        self._episodic_life = episodic_life
        self._noop_max = noop_max
        self._clip_rewards = clip_rewards
        height, width = self._ale.getScreenDims()
        self._screens = np.zeros((2, height, width, 3), dtype=np.uint8)
        self._rng = np.random.default_rng()
        self._stack = np.zeros((frame_stack, input_size, input_size), dtype=np.uint8)
        self._score = 0.0
        self._lives = 0
        self._life_lost = False
        self.action_space = gym.spaces.Discrete(len(self._actions))
        self.observation_space = gym.spaces.Dict(
            {"pixels": gym.spaces.Box(0, 255, self._stack.shape, dtype=np.uint8)}
        )

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self.env.reset(seed=seed)  # re-seeds the ALE and reloads the ROM
            self._start_game()
        elif self._life_lost:
            self._continue_after_life_loss()
        else:
            self._ale.reset_game()
            self._start_game()
        if self._ale.game_over():  # the game ended inside the reset steps: start afresh
            self._ale.reset_game()
            self._start_game()
        self._life_lost = False
        self._lives = self._ale.lives()
        frame = self._frame()
        self._stack = np.repeat(frame[None], self._frame_stack, axis=0)
        return {"pixels": self._stack}, self._info(game_over=False)

    def step(
        self, action: int | np.integer
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, np.ndarray]]:
        index = int(action)
        if not 0 <= index < len(self._actions):
            raise ValueError(
                f"atari.py: action {index} is outside the minimal action set "
                f"of size {len(self._actions)}"
            )
        reward = self._repeat(self._actions[index])
        game_over = self._ale.game_over()
        lives = self._ale.lives()
        # lives > 0: some games (Qbert) sit at 0 lives for a few frames before game over
        self._life_lost = self._episodic_life and not game_over and 0 < lives < self._lives
        self._lives = lives
        # a new array every step: TorchRL wraps it without copying
        self._stack = np.concatenate((self._stack[1:], self._frame()[None]))
        terminated = self._ale.game_over(with_truncation=False) or self._life_lost
        truncated = self._ale.game_truncated()
        if self._clip_rewards:
            reward = float(np.sign(reward))
        return {"pixels": self._stack}, reward, terminated, truncated, self._info(game_over)

    def _start_game(self) -> None:
        self._noops()
        self._fire()

    def _noops(self) -> None:
        self._score = 0.0
        noops = int(self._rng.integers(1, self._noop_max + 1)) if self._noop_max else 0
        for _ in range(noops):
            self._score += self._ale.act(NOOP)
            if self._ale.game_over():
                self._ale.reset_game()
        # the first observation is the last no-op frame alone (no earlier frame to max with)
        self._ale.getScreenRGB(self._screens[1])
        self._screens[0] = self._screens[1]

    def _continue_after_life_loss(self) -> None:
        self._repeat(NOOP)
        self._fire()

    def _fire(self) -> None:
        # games like Breakout stay frozen until FIRE, after every life loss too
        if not self._fire_reset or self._ale.game_over():
            return
        for index in (1, 2):
            lives = self._ale.lives()
            self._repeat(self._actions[index])
            if self._ale.game_over():
                self._ale.reset_game()
                self._noops()
            elif self._episodic_life and 0 < self._ale.lives() < lives:
                self._repeat(NOOP)

    def _repeat(self, ale_action: int) -> float:
        """Plays ``ale_action`` for ACTION_REPEAT frames, keeping the last two screens."""
        reward = 0.0
        for i in range(ACTION_REPEAT):
            reward += self._ale.act(ale_action)
            if self._ale.game_over():
                # the terminal observation is never learnt from: show the final screen
                self._ale.getScreenRGB(self._screens[1])
                self._screens[0] = self._screens[1]
                break
            if i >= ACTION_REPEAT - 2:
                self._ale.getScreenRGB(self._screens[i - (ACTION_REPEAT - 2)])
        self._score += reward
        return reward

    def screen(self) -> np.ndarray:
        """The last step's raw RGB screen, ``[210, 160, 3]`` uint8: the max of its last two
        frames, as the observation takes them (MsPacman's ghosts flicker)."""
        return np.maximum(self._screens[0], self._screens[1])

    def _frame(self) -> np.ndarray:
        return resize_to_input(observe(self._screens[0], self._screens[1]), self._input_size)

    def _info(self, game_over: bool) -> dict[str, np.ndarray]:
        # shape [1] like TorchRL's reward/done so the trainer can mask one with the other
        return {
            "episode_score": np.array([self._score], dtype=np.float32),
            "game_over": np.array([game_over], dtype=bool),
            "lives": np.array([self._lives], dtype=np.int64),
        }


def _check_positive(name: str, value: int) -> None:
    if value < 1:
        raise ValueError(f"atari.py: {name} must be a positive integer, got {value}")


def make_gym_atari_env(
    game: str,
    *,
    input_size: int = 88,
    frame_stack: int = 4,
    episodic_life: bool = True,
    noop_max: int = 30,
    clip_rewards: bool = False,
) -> AtariFrames:
    """The plain gymnasium env (no TorchRL) behind :func:`make_atari_env`, made without
    ALE's banner unless verbose (:mod:`torchrl_saev.quiet`)."""
    game = resolve_game(game)
    env = make_game_env(
        game,
        frameskip=1,
        repeat_action_probability=0.0,
        full_action_space=False,
        disable_env_checker=True,
    )
    return AtariFrames(
        env,
        game=game,
        input_size=input_size,
        frame_stack=frame_stack,
        episodic_life=episodic_life,
        noop_max=noop_max,
        clip_rewards=clip_rewards,
    )


def _info_reader(batch_size: torch.Size) -> default_info_dict_reader:
    shape = (*batch_size, 1)
    spec = {
        "episode_score": Unbounded(shape=shape, dtype=torch.float32),
        "game_over": Categorical(2, shape=shape, dtype=torch.bool),
        "lives": Unbounded(shape=shape, dtype=torch.int64),
    }
    return default_info_dict_reader(list(INFO_KEYS), spec=spec)


def _wrap(gym_env: gym.Env, seed: int | None, device: str | torch.device) -> EnvBase:
    env = GymWrapper(gym_env, categorical_action_encoding=True, device=device)
    env.set_info_dict_reader(_info_reader(env.batch_size))
    if seed is not None:
        env.set_seed(seed)
    return env


def make_atari_env(
    game: str,
    *,
    input_size: int = 88,
    frame_stack: int = 4,
    episodic_life: bool = True,
    noop_max: int = 30,
    clip_rewards: bool = False,
    seed: int | None = None,
    device: str | torch.device = "cpu",
) -> EnvBase:
    """A TorchRL env of one Atari game with the demonstrations' frame pipeline.

    Args:
        game: "Pong", "MsPacman", "ALE/Pong-v5", "PongNoFrameskip-v4", ...
        input_size: side of ``"pixels"`` (88 in the paper, 84 = demonstration size).
        frame_stack: frames stacked in ``"pixels"``.
        episodic_life: a life loss sets ``terminated`` (the game continues on reset).
        noop_max: a new game starts with 1..noop_max random no-op frames.
        clip_rewards: ``reward = sign(raw reward)`` (plain A3C); ``episode_score`` stays raw.
        seed: seeds the ALE and the no-op counts.
        device: where the output tensors live.

    Returns:
        An ``EnvBase`` with ``"pixels"`` uint8 ``[frame_stack, input_size, input_size]``,
        ``"action"`` a ``Categorical`` index into the game's minimal action set, and
        ``"episode_score"`` float32 ``[1]``, ``"game_over"`` bool ``[1]``, ``"lives"``
        int64 ``[1]``.

    Raises:
        UnknownGameError: for an unknown game, listing the closest names.

    Examples:
        >>> env = make_atari_env("Pong", seed=0)
        >>> td = env.rollout(3)
        >>> td["pixels"].shape, td["next", "episode_score"].shape
        (torch.Size([3, 4, 88, 88]), torch.Size([3, 1]))
    """
    gym_env = make_gym_atari_env(
        game,
        input_size=input_size,
        frame_stack=frame_stack,
        episodic_life=episodic_life,
        noop_max=noop_max,
        clip_rewards=clip_rewards,
    )
    return _wrap(gym_env, seed, device)


def make_vector_atari_env(
    game: str,
    num_envs: int,
    *,
    seed: int | None = None,
    device: str | torch.device = "cpu",
    **kwargs,
) -> EnvBase:
    """``num_envs`` copies of :func:`make_atari_env` stepped together, batch size ``[num_envs]``.

    Env ``i`` is seeded with ``seed + i``. Finished envs are reset one by one through
    TorchRL's ``"_reset"`` mask (gymnasium's ``AutoresetMode.DISABLED`` + ``reset_mask``),
    which is what TorchRL collectors send.

    Why a gymnasium ``SyncVectorEnv`` under one ``GymWrapper`` and not a TorchRL
    ``SerialEnv`` of :func:`make_atari_env` (``benchmarks/env_speed.py``, 8 envs, random
    actions, env steps/s): Pong 1,310 vs 1,090 and MsPacman 380 vs 210 on an idle machine;
    323 vs 254 and 221 vs 92 under load. ``SerialEnv`` pays TorchRL's tensordict work per
    env and per partial reset; here TorchRL converts one stacked batch per step.

    Args:
        game: as in :func:`make_atari_env`.
        num_envs: number of envs.
        seed: env ``i`` gets ``seed + i``.
        device: where the output tensors live.
        **kwargs: the other keyword arguments of :func:`make_atari_env`.

    Examples:
        >>> env = make_vector_atari_env("Pong", 2, seed=0)
        >>> env.rollout(3)["pixels"].shape
        torch.Size([2, 3, 4, 88, 88])
    """
    _check_positive("num_envs", num_envs)
    game = resolve_game(game)
    vector = SyncVectorEnv(
        [functools.partial(make_gym_atari_env, game, **kwargs) for _ in range(num_envs)],
        autoreset_mode=AutoresetMode.DISABLED,
    )
    return _wrap(vector, seed, device)
