steps: 1000000
wall_time_s: 1916.5
steps_per_s: 615.6
sil_sample_ratio: 1.461
command: python -m torchrl_saev.train game=MsPacman +method=baseline seed=3 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: 'editing and git; at nice 19 a few CPU-seconds: ruff, two targeted tests of
  the results page (about 20 s), one pages regeneration (about 15 s), hydra-free doc
  edits'
