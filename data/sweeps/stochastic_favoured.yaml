name: stochastic_favoured
description: >
  The paper's further work under the accelerated reading the inference's joint posterior
  favours (notebooks/inference.ipynb): METHOD.md #4's alternative (QN also updated on a fail
  move) with #10's (the greedy run over QN), beside Q-learning and the accelerated algorithm
  under the default readings, with the slips of data/sweeps/stochastic.yaml (p in {0, 0.05,
  0.1, 0.2, 0.3}, both slip models; p = 0 computed once) and its 20 greedy runs from S after
  each episode (METHOD.md #19-#21), 30 seeds. On the main study's five maps and on the
  inference's most consistent map (aql/maps/consistent/, rank 1), whose own #9 (a safety cut
  at 10,000 training steps) it keeps as saved: that map under that reading is the paper's
  most probable world. make study-stochastic runs it after the main study; its tables
  (data/sweeps/stochastic_favoured*.parquet) are committed and read by
  notebooks/stochastic.ipynb.
maps:
  - fig3_reconstruction
  - {generate: {count: 2, root_seed: 2008, families: [scattered, walls]}}
  - map: ../../aql/maps/consistent/consistent_1_scattered_180.txt
    options: {max_steps: 10000}
algorithms: [ql, aql]
seeds: 0-29
root_seed: 2008
readings:
  - {name: "default readings"}
  - {name: "#4 and #10 QN updated on a fail move, greedy run over QN", q_normal_on_fail: true,
     greedy_values: normal}
options:
  slip: [0.0, 0.05, 0.1, 0.2, 0.3]
  slip_model: [uniform, perpendicular]
  greedy_rollouts: 20
record_episodes: [greedy_success, greedy_mean_steps, tracked_q]
track: [[394, 1], [394, 2], [394, 3], [191, 4], [67, 1]]
batch_seeds: 10
