steps: 900160
wall_time_s: 5057.7
steps_per_s: 197.5
sil_sample_ratio: 1.504
command: python -m torchrl_saev.train game=Pong +method=baseline seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false
beside: editing, git, ruff, a nice-19 duplicates and one nice-19 python script (a
  few CPU-seconds); at about 620k (01:38-01:39) two test files and an import check
  at normal priority (66 s); stopped after its 900k test, at the end of the session
