steps: 1000000
wall_time_s: 2198.6
steps_per_s: 577.0
sil_sample_ratio: 1.417
command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=2 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing by four helpers; at nice 19 their targeted test files and snippets
  (about 10 CPU-min in all, 00:08-00:38: tests of intervals, head-start goal, report,
  results page, network digest, pretrain, published networks, quiet start), pip installs
  of rliable and pandas 2.3 (00:04-00:07)'
