"""Recording one's own human demonstrations in the public data's layout."""

from torchrl_saev.recording.keymap import Keymap
from torchrl_saev.recording.keys import KeyboardKeys, KeySource, ScriptedKeys
from torchrl_saev.recording.session import RecordingSession
from torchrl_saev.recording.states import FRAMES_PER_STATE, EpisodeMemory, RecordedEpisode
from torchrl_saev.recording.writer import DemoWriter, WrittenEpisode, game_folder

__all__ = [
    "FRAMES_PER_STATE",
    "DemoWriter",
    "EpisodeMemory",
    "KeySource",
    "KeyboardKeys",
    "Keymap",
    "RecordedEpisode",
    "RecordingSession",
    "ScriptedKeys",
    "WrittenEpisode",
    "game_folder",
]
