name: factorial_reconstruction
description: >
  The readings that can change the accelerated algorithm (METHOD.md #3 to #10), jointly: their
  full factorial (2 x 2 x 2 x 3 x 2 x 2 x 2 x 2 = 384 combinations) on the reconstruction of
  Fig. 3, with Q-learning under the combinations of the ones that can change it (#3, #9).
  Too large for make reproduce: make study-factorial-reconstruction runs it; its per-run table
  (data/sweeps/factorial_reconstruction.parquet) is committed.
maps: [fig3_reconstruction]
algorithms: [ql, aql]
seeds: 0-19
root_seed: 2008
readings:
  - {name: "#9 no step limit counts"}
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
