steps: 1000000
wall_time_s: 5519.5
steps_per_s: 200.3
sil_sample_ratio: 1.501
command: python -m torchrl_saev.train game=Pong +method=baseline seed=0 +sweep=evidence
  demos.root=/work/shared/atari_human_demo demos.download=false resume=auto
beside: '0-900k (00:34-02:01): editing, git and ruff, two nice-19 commands of a few
  CPU-seconds, and once (01:38-01:39, about 620k) two test files (15 passed) and an
  import check; 900k-1M (resumed from its 900k checkpoint 02:39-02:48, the next day''s
  session): nothing but editing, a pip install of py-spy and a 20 s py-spy check of a sleeping process'
