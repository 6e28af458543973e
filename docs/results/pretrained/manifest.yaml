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
  size_bytes: 16202047
  sha256: b597ddfabd27c1842cfe8462bfa7bd86dca7dd2a8757fa789f282afab86feb32
  step0_score: 664.5
  step0_games: 38
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 7bfaf45fdf25db64bd47410a4db1f5cfc270b9c0fe22460be3043b9f6d31a32a
  sha256_before_digest: 936a1c91812e132ba8ae7aac4b5f98bfa73bf79116233e6d0f58bb2eaf71053a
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
  size_bytes: 16201983
  sha256: e9b676ce65d15484d70d42c407efabb8460c9fa402c45120d194000186920fbe
  step0_score: 475.2
  step0_games: 42
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 7654e1b476eb0453d668e93a84c768ec902eb499891cac230f4db2c2d9958cb3
  sha256_before_digest: 3589b0bdbf46a0ed75831ede63cdd81aff91639b1e89891ecc993e92ebf33c62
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
  size_bytes: 16195327
  sha256: 3136c4fb2de04c3e166d2a957ee69c18ec5f26aef2e42118e7b74202252e7860
  step0_score: -17.5
  step0_games: 13
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 4e15759b6854eba956420e37bc1386c446e7930095dd040ee78828e5d255002d
  sha256_before_digest: d3fc0ddd6e24c97126568ce07e5b10e0c0c0fb6aecdb8bb0cd7034459b854422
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
  size_bytes: 16195391
  sha256: 56f93e9191e61fa912c6fadf3b5b34496a05dd2cf06a3a5031dfc7d11e86df4b
  step0_score: -19.0
  step0_games: 18
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 0caa2c3b09e04b9480f964bf3a16d338367467bcb2606ca3146a9e7823db003a
  sha256_before_digest: 6142cb4d0ad0c3e449c0bd48ce6ad0e7aec01d9d4e1832346e90fd723629c4a3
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
  size_bytes: 16201471
  sha256: 901ca863b34bf4ab266935302d16a04e2f004a8bebc0ca8c058cf10da732cb81
  step0_score: 792.1
  step0_games: 39
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 3ec7bc35021df0015d98a70e809577036bb1dd30581b95dc2096e864f22d5802
  sha256_before_digest: 0be33439ad7e0358a071443147bc347d7459858da3b85ac720d4fafcc6af66b6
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
  size_bytes: 16201471
  sha256: 77d692d1565d32363cec5d312ffe8feb20d21db810fe5ba9a3b3c8da5dee2eb6
  step0_score: 836.7
  step0_games: 36
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 6f870739296c1a6c04be893625ad6a1d1aff6a1a14cc792c4595a03f1eaf7a0d
  sha256_before_digest: 9903b7ba503079c8edf16a711aa6a5eaf3f5530beb125e568d84afd79a567ac2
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
  size_bytes: 16201471
  sha256: 96c36053e1578d60ecc1751235d3a0699cef40ebc354e835324fd3fdf221f846
  step0_score: 818.0
  step0_games: 41
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 796cf5135fe13731cf8e968eef27b71f78f1c4576f7de2503d7ba2ca027a0975
  sha256_before_digest: bb913654d53d83f9b6fe92d90f8ae9902a6e02529ac824e34f95c4b6247eb046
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
  size_bytes: 16201599
  sha256: 57f4b5473c51ffffad9522881409e786e5a6028daed36de7cc7168d74a84f224
  step0_score: 884.9
  step0_games: 39
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: dc11eef51985c7946842cfb8a1518647db21c311abbfb8a3bdf48f7596cf9eab
  sha256_before_digest: 01b760feb2f92fdb6e6dc94038551049e828bc8c6abb7688cc7451cf5ddc10cd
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
  size_bytes: 16201599
  sha256: 92755e8d1a2ab89190501db1199b36e44c319aac4599e2b0cae795aa3107940b
  step0_score: 930.0
  step0_games: 37
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: 33863a0fe23298c4938a2ce07905d5c07f266300ef331795cb8bc387451fcf83
  sha256_before_digest: 4b53e7ab4fd2e4fb728e6391b5f69f9026c0bc70dce205b596c110ae8e9fbfb5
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
  size_bytes: 16201599
  sha256: cdc5a4c71f209060b993d920e93fc61245897a095b97355d7c87a79f1116e9b4
  step0_score: 977.1
  step0_games: 38
  step0_test: 25,000 agent steps, 1 env, seed 10000
  content_sha256: a239e96d130bf2279b2383579008ead0c8a2c46b1dad2aa7c492b96100259c25
  sha256_before_digest: 0fce5ed5eec8bcd47ed63c833010a7cc6c0d7f9ab075cf4ab522fa4d72859123
