name: factorial_ensemble
description: >
  The factorial of data/sweeps/factorial_reconstruction.yaml (the readings that can change the
  accelerated algorithm, METHOD.md #3 to #10: 384 combinations) on the generated maps whose
  Q-learning runs match the paper's Q-learning observations, with at least 3 of the 4 pairs it
  "never visited" untouched (stage one of the inference: data/sweeps/candidate_maps/, written by
  `python -m aql.analysis.inference candidates`), and on the reconstruction. The safety limit that truncates a training episode without blame is
  10,000 steps here (100,000 on the reconstruction's own factorial), which the readings
  notebook checks against the reconstruction's 100,000. make study-factorial-ensemble runs it;
  its per-run table (data/sweeps/factorial_ensemble.parquet) is committed.
maps:
  - fig3_reconstruction
  - {glob: "candidate_maps/*.txt"}
algorithms: [ql, aql]
seeds: 0-9
root_seed: 2008
readings:
  - {name: "#9 no step limit counts (a safety cut at 10,000 steps)", max_steps: 10000}
  - {name: "#9 1,000 training steps count as a failure", max_steps: 1000, max_steps_is_failure: true}
options:
  fail_ends_episode: [true, false]
  q_normal_on_fail: [false, true]
  q_fail_tau: [current, frozen]
  reblame: [replace, max, noisy_or]
  p_fail_decay: [1.0, 0.99]
  blamed_pairs: [l+1, l]
  greedy_values: [total, normal]
batch_seeds: 10
