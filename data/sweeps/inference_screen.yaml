name: inference_screen
description: 'The inference''s screen (aql.analysis.inference screen): the full factorial of the accelerated
  algorithm''s readings that stage one cannot settle (METHOD.md #4 to #8 and #10: 96 combinations) on
  8 of stage two''s 525 maps, drawn uniformly with seed 2008, each under the Q-learning readings (#3,
  #9) its Q-learning runs allow. It measures how far each factor moves the predictive (data/sweeps/inference_screen_effects.csv),
  and the notebook checks on these maps what leaving the factors stage two does not cross at their defaults
  changes. Written by make study-inference.'
maps:
- generate:
    count: 250
    root_seed: 2008
    families:
    - scattered
    - walls
    - mixed
    - anywhere
    only:
    - anywhere_028
    - anywhere_069
    - scattered_064
    - walls_044
    - walls_053
    - walls_093
    - walls_155
    - walls_179
  options:
    fail_ends_episode: true
    max_steps_is_failure: false
    max_steps: 10000
- generate:
    count: 250
    root_seed: 2008
    families:
    - scattered
    - walls
    - mixed
    - anywhere
    only:
    - anywhere_028
    - walls_053
    - walls_093
  options:
    fail_ends_episode: true
    max_steps_is_failure: true
    max_steps: 1000
algorithms:
- aql
seeds: 0-4
root_seed: 2008
options:
  q_normal_on_fail:
  - false
  - true
  greedy_values:
  - total
  - normal
  q_fail_tau:
  - current
  - frozen
  reblame:
  - replace
  - max
  - noisy_or
  p_fail_decay:
  - 1.0
  - 0.99
  blamed_pairs:
  - l+1
  - l
batch_seeds: 5
