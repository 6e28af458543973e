# python -m torchrl_saev.record game=MsPacman: play and record human demonstrations
# in the public data's layout (<root>/<Game>NoFrameskip_v4/{demo.db,data,log}).
defaults:
  - override hydra/job_logging: none       # the recorder writes its own log/<host>/<datetime>.log
  - override hydra/hydra_logging: none
  - _self_

game: MsPacman
root: ${oc.env:TORCHRL_SAEV_RECORDINGS,"~/.local/share/torchrl_saev/recordings"}
host: null                 # data/<host>/ and log/<host>/ folder; null = this machine's hostname
episodes: 1                # episodes to play in this session (each starts paused: press P)
fps: 60                    # emulator frames per second, one frame per display frame
time_limit_minutes: 20     # per episode, as in the original collection
realtime: true             # false: no frame-rate limiter (scripted runs, tests)
seed: 0                    # episode k resets the emulator with seed + k
scale: 3                   # window pixels per Atari pixel

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
