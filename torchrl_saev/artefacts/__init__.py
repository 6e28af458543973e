"""What a run leaves on disk: its directory's layout (``run_dir``), atomic checkpoints
(``checkpoint``), where it came from (``provenance``) and its videos (``game_video``).

The run's logger is :mod:`torchrl_saev.loggers`, kept at the top for its public import.
"""
