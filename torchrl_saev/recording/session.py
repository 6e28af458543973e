"""The play loop: a person plays ``<Game>NoFrameskip-v4`` in a pygame window at 60 Hz.

One emulator frame per display frame, no sticky actions, no frame skip; the
held keys pick the action of every frame and :class:`EpisodeMemory` keeps one
state per 4 frames. P pauses, Esc or Q quits (the episode so far is kept). The
time limit counts played frames (``minutes * 60 * fps``), which is wall-clock
time when the frame-rate limiter runs and stays exact when a test turns it off.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pygame

from torchrl_saev.envs.games import make_game_env, resolve_game
from torchrl_saev.recording.keymap import Keymap
from torchrl_saev.recording.keys import KeyboardKeys, KeySource
from torchrl_saev.recording.states import EpisodeMemory, RecordedEpisode

PAUSE_KEYS = frozenset({pygame.K_p})
QUIT_KEYS = frozenset({pygame.K_ESCAPE, pygame.K_q})
_HUD_HEIGHT = 14  # unscaled pixels of the score / time bar above the game


@dataclass
class _Controls:
    held: set[int]
    paused: bool
    quit: bool = False

    def handle(self, events: list[pygame.event.Event]) -> None:
        for event in events:
            if event.type == pygame.QUIT:
                self.quit = True
            elif event.type == pygame.KEYDOWN:
                if event.key in QUIT_KEYS:
                    self.quit = True
                elif event.key in PAUSE_KEYS:
                    self.paused = not self.paused
                else:
                    self.held.add(event.key)
            elif event.type == pygame.KEYUP:
                self.held.discard(event.key)


class RecordingSession:
    """A pygame window in which a person plays episodes of ``game`` to record them.

    Args:
        game: any name :func:`~torchrl_saev.envs.games.resolve_game` accepts.
        fps: emulator frames per second shown (60, as in the original collection).
        time_limit_minutes: an episode ends after this much play.
        scale: window pixels per Atari pixel.
        realtime: limit the loop to ``fps``; False runs as fast as possible (tests).
        keys: the event source, the keyboard by default (:class:`ScriptedKeys` in tests).

    Example:
        >>> import os
        >>> _ = os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # no window needed here
        >>> from torchrl_saev.recording.keys import ScriptedKeys
        >>> keys = ScriptedKeys([(0, "p", True), (0, "right", True), (40, "q", True)])
        >>> with RecordingSession("MsPacman", realtime=False, keys=keys) as session:
        ...     episode = session.play_episode(seed=0)
        >>> episode.size, episode.quit
        (10, True)
    """

    def __init__(
        self,
        game: str,
        *,
        fps: float = 60.0,
        time_limit_minutes: float = 20.0,
        scale: int = 3,
        realtime: bool = True,
        keys: KeySource | None = None,
    ) -> None:
        if fps <= 0 or time_limit_minutes <= 0 or scale < 1:
            raise ValueError(
                f"need fps > 0, time_limit_minutes > 0 and scale >= 1, got fps={fps}, "
                f"time_limit_minutes={time_limit_minutes}, scale={scale}"
            )
        self.game = resolve_game(game)
        self.fps = fps
        self.frame_limit = round(time_limit_minutes * 60 * fps)
        self.scale = scale
        self.realtime = realtime
        self.keys = keys if keys is not None else KeyboardKeys()
        self.keymap = Keymap(self.game)
        self.quit = False
        self._tick = 0
        self._env: gym.Env | None = None

    def __enter__(self) -> RecordingSession:
        pygame.init()
        width, height = 160 * self.scale, (210 + _HUD_HEIGHT) * self.scale
        self._screen = pygame.display.set_mode((width, height))
        pygame.display.set_caption(f"torchrl_saev record: {self.game}")
        self._font = pygame.font.Font(None, 10 * self.scale)
        self._clock = pygame.time.Clock()
        self._env = make_game_env(self.game)
        return self

    def __exit__(self, *exc) -> None:
        if self._env is not None:
            self._env.close()
        pygame.quit()

    def play_episode(self, seed: int | None = None, title: str = "") -> RecordedEpisode:
        """Plays one episode; it starts paused (press P) and ends at game over, time-out or quit.

        After a quit, :attr:`quit` is True and the caller should stop.
        """
        if self._env is None:
            raise RuntimeError("use the session as a context manager: with RecordingSession(...)")
        rgb, info = self._env.reset(seed=seed)
        ale = self._env.unwrapped.ale

        def snapshot() -> bytes:
            return ale.cloneState().serialize()

        memory = EpisodeMemory(lives=info["lives"])
        controls = _Controls(held=set(), paused=True)
        start = None  # the first played frame: the initial pause is not part of the episode
        score = 0.0
        game_over = False
        while not game_over and memory.frames < self.frame_limit:
            controls.handle(self.keys.events(self._tick))
            self._tick += 1
            if controls.quit:
                break
            if not controls.paused:
                start = start or dt.datetime.now()
                action = self.keymap.action(controls.held)
                rgb, reward, terminated, truncated, info = self._env.step(action)
                score += reward
                game_over = terminated or truncated
                memory.add_frame(
                    rgb, action=action, reward=reward, lives=info["lives"], state=snapshot
                )
            self._draw(rgb, score, memory.frames, controls.paused, title)
            if self.realtime:
                self._clock.tick(self.fps)
        memory.finish(snapshot)
        self.quit = controls.quit
        end = dt.datetime.now()
        return memory.episode(
            num_actions=len(self.keymap.meanings),
            start_time=start or end,
            end_time=end,
            quit=controls.quit,
        )

    def _draw(self, rgb: np.ndarray, score: float, frames: int, paused: bool, title: str) -> None:
        scale = self.scale
        game = pygame.surfarray.make_surface(rgb.swapaxes(0, 1))
        self._screen.fill((0, 0, 0))
        game = pygame.transform.scale(game, (160 * scale, 210 * scale))
        self._screen.blit(game, (0, _HUD_HEIGHT * scale))
        seconds_left = max(0, self.frame_limit - frames) / self.fps
        minutes, seconds = divmod(int(seconds_left), 60)
        hud = f"{title}  Score {score:.0f}  Time left {minutes:02d}:{seconds:02d}".strip()
        self._screen.blit(self._font.render(hud, True, (255, 255, 255)), (2 * scale, 2 * scale))
        if paused:
            banner = self._font.render("PAUSED - P to play, Esc/Q to quit", True, (255, 255, 0))
            self._screen.blit(banner, banner.get_rect(center=self._screen.get_rect().center))
        pygame.display.flip()
