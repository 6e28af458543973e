MsPacman_sl_v_ae_s0:
  file: MsPacman_sl_v_ae_s0.pt
  game: MsPacman
  variant: '[SL+V+AE]'
  pretraining: sl_v_ae
  updates: 50000
  cache_key: e52c4fd2bec76a43
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 7950
  accuracy: 0.9313
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_v_ae_all seed=0
    demos.root=/work/shared/atari_human_demo demos.download=false run_dir=/work/runs_pre/MsPacman_sl_v_ae_s0
  commit: 120fea66a1a959b3b7add59a691c7078e55dc48b
  machine: 2 cores, AMD EPYC
  size_bytes: 16201983
  sha256: 936a1c91812e132ba8ae7aac4b5f98bfa73bf79116233e6d0f58bb2eaf71053a
  step0_score: 664.5
  step0_games: 38
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_v_s0:
  file: MsPacman_sl_v_s0.pt
  game: MsPacman
  variant: '[SL+V]'
  pretraining: sl_v
  updates: 50000
  cache_key: 25038096b28183b1
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 6782
  accuracy: 0.9031
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_v_all seed=0 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_pre2/MsPacman_sl_v_s0
  commit: f19384160ff46f9d38028800269a297ba9643133
  machine: 2 cores, AMD EPYC
  size_bytes: 16201919
  sha256: 3589b0bdbf46a0ed75831ede63cdd81aff91639b1e89891ecc993e92ebf33c62
  step0_score: 475.2
  step0_games: 42
  step0_test: 25,000 agent steps, 1 env, seed 10000
Pong_sl_v_s0:
  file: Pong_sl_v_s0.pt
  game: Pong
  variant: '[SL+V]'
  pretraining: sl_v
  updates: 50000
  cache_key: d57c350cabcc210a
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 4172
  accuracy: 0.9531
  command: python -m torchrl_saev.pretrain game=Pong +method=sl_v_all seed=0 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_pre3/Pong_sl_v_s0
  commit: f202244416bf5f32dc1464a6e1a7b617dd199edc
  machine: 2 cores, AMD EPYC
  size_bytes: 16195263
  sha256: d3fc0ddd6e24c97126568ce07e5b10e0c0c0fb6aecdb8bb0cd7034459b854422
  step0_score: -17.5
  step0_games: 13
  step0_test: 25,000 agent steps, 1 env, seed 10000
Pong_sl_v_ae_s0:
  file: Pong_sl_v_ae_s0.pt
  game: Pong
  variant: '[SL+V+AE]'
  pretraining: sl_v_ae
  updates: 50000
  cache_key: 886e7b20d05dd562
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 8363
  accuracy: 0.9812
  command: python -m torchrl_saev.pretrain game=Pong +method=sl_v_ae_all seed=0 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_pre4/Pong_sl_v_ae_s0
  commit: 5665f47399b058554ff925cf4b7a735164fc21f0
  machine: 2 cores, AMD EPYC
  size_bytes: 16195263
  sha256: 6142cb4d0ad0c3e449c0bd48ce6ad0e7aec01d9d4e1832346e90fd723629c4a3
  step0_score: -19.0
  step0_games: 18
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_s0:
  file: MsPacman_sl_s0.pt
  game: MsPacman
  variant: '[SL]'
  pretraining: sl
  updates: 50000
  cache_key: eb470070b14cd419
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 3244
  accuracy: 0.9844
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_all seed=0 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_s37/MsPacman_sl_s0
  commit: dd2e89fad195beb4e9f8f94138b66b6f0f175e0f
  machine: 2 cores, AMD EPYC
  size_bytes: 16201407
  sha256: 0be33439ad7e0358a071443147bc347d7459858da3b85ac720d4fafcc6af66b6
  step0_score: 792.1
  step0_games: 39
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_s1:
  file: MsPacman_sl_s1.pt
  game: MsPacman
  variant: '[SL]'
  pretraining: sl
  updates: 50000
  cache_key: b0d4695db8014829
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 1824
  accuracy: 0.9688
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_all seed=1 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_s39/MsPacman_sl_s1
  commit: 9d3931b95e8ffc39dd03a183cf0ded1175726f11
  machine: 2 cores, AMD EPYC
  size_bytes: 16201407
  sha256: 9903b7ba503079c8edf16a711aa6a5eaf3f5530beb125e568d84afd79a567ac2
  step0_score: 836.7
  step0_games: 36
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_s2:
  file: MsPacman_sl_s2.pt
  game: MsPacman
  variant: '[SL]'
  pretraining: sl
  updates: 50000
  cache_key: 6cc07fd717a7b8e9
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 0.0
  wall_time_s: 1310
  accuracy: 0.9875
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_all seed=2 demos.root=/work/shared/atari_human_demo
    demos.download=false run_dir=/work/runs_s42/MsPacman_sl_s2
  commit: 10f42241ba9a2119e9b636be0bff3bc3ee08343e
  machine: 2 cores, AMD EPYC
  size_bytes: 16201407
  sha256: bb913654d53d83f9b6fe92d90f8ae9902a6e02529ac824e34f95c4b6247eb046
  step0_score: 818.0
  step0_games: 41
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_v_code_s0:
  file: MsPacman_sl_v_code_s0.pt
  game: MsPacman
  variant: '[SL+V], the authors'' code'
  pretraining: sl_v_code
  updates: 50000
  cache_key: 6251ff732f8ff501
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 1.89
  wall_time_s: 2792
  accuracy: 0.9594
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_v_code_all seed=0
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s43/pre_sl_v_code_s0
  commit: e742b30308064110e54652212b4238e89ddfd2dd
  machine: 2 cores, AMD EPYC
  size_bytes: 16201471
  sha256: 01b760feb2f92fdb6e6dc94038551049e828bc8c6abb7688cc7451cf5ddc10cd
  step0_score: 884.9
  step0_games: 39
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_v_code_s1:
  file: MsPacman_sl_v_code_s1.pt
  game: MsPacman
  variant: '[SL+V], the authors'' code'
  pretraining: sl_v_code
  updates: 50000
  cache_key: fc24f17898c84dca
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 1.89
  wall_time_s: 2573
  accuracy: 0.9656
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_v_code_all seed=1
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s44/pre_sl_v_code_s1
  commit: 1bbd32bd5a13ebf256256cc3dfbd9309d6e1eda2
  machine: 2 cores, AMD EPYC
  size_bytes: 16201471
  sha256: 4b53e7ab4fd2e4fb728e6391b5f69f9026c0bc70dce205b596c110ae8e9fbfb5
  step0_score: 930.0
  step0_games: 37
  step0_test: 25,000 agent steps, 1 env, seed 10000
MsPacman_sl_v_code_s2:
  file: MsPacman_sl_v_code_s2.pt
  game: MsPacman
  variant: '[SL+V], the authors'' code'
  pretraining: sl_v_code
  updates: 50000
  cache_key: 77978b1c4a20bb14
  return_space:
    gamma: 0.99
    transformed: true
    clip_rewards: false
    reward_shift: 1.89
  wall_time_s: 3715
  accuracy: 0.9594
  command: python -m torchrl_saev.pretrain game=MsPacman +method=sl_v_code_all seed=2
    demos.root=/work/shared/atari_human_demo demos.download=false hydra.run.dir=/work/runs_s46/pre_sl_v_code_s2
  commit: 370cf1162e33ba6cedc0a9fa5b60956c8557e898
  machine: 2 cores, AMD EPYC
  size_bytes: 16201471
  sha256: 0fce5ed5eec8bcd47ed63c833010a7cc6c0d7f9ab075cf4ab522fa4d72859123
  step0_score: 977.1
  step0_games: 38
  step0_test: 25,000 agent steps, 1 env, seed 10000
