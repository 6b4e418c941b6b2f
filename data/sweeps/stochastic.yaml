name: stochastic
description: >
  The paper's further work, "verifying the proposed algorithm in nondeterministic environment":
  Q-learning and the accelerated algorithm in a grid whose moves slip (METHOD.md #19-#21).
  Slip p in {0, 0.05, 0.1, 0.2, 0.3} under both slip models (p = 0 is the paper's deterministic
  world, computed once), on the reconstruction of Fig. 3 and on four generated maps (two of the
  'scattered' family, two of 'walls'; the first maps of those families in map_ensemble.yaml).
  Readings: the defaults, the two that matter most on the reconstruction (#3, #4), and the
  learning rate alpha at 0.5 and 0.1 beside the paper's 0.9 (defaults otherwise), for the
  paper's remark that a high alpha "might cause an oscillatory behavior for finding the optimal
  Q values in nondeterministic environment". After each episode, 20 greedy runs from S (#20).
  Too large for make reproduce: make study-stochastic runs it; its per-run table
  (data/sweeps/stochastic.parquet) and the tables aql.analysis.stochastic writes from the store
  (data/sweeps/stochastic_curves.parquet, data/sweeps/stochastic_measures.parquet) are
  committed and read by notebooks/stochastic.ipynb.
maps:
  - fig3_reconstruction
  - {generate: {count: 2, root_seed: 2008, families: [scattered, walls]}}
algorithms: [ql, aql]
seeds: 0-29
root_seed: 2008
readings:
  - {name: "default readings"}
  - {name: "#3 a fail state does not end the episode", fail_ends_episode: false}
  - {name: "#4 QN also updated on a fail move", q_normal_on_fail: true}
  - {name: "alpha 0.5", alpha: 0.5}
  - {name: "alpha 0.1", alpha: 0.1}
options:
  slip: [0.0, 0.05, 0.1, 0.2, 0.3]
  slip_model: [uniform, perpendicular]
  greedy_rollouts: 20
record_episodes: [greedy_success, greedy_mean_steps, tracked_q]
# The paper's Fig. 5 pairs, with every move out of 394 (a top-row state next to a goal on every
# map: East, West or South enters it), so the pair into the goal is tracked on every map.
track: [[394, 1], [394, 2], [394, 3], [191, 4], [67, 1]]
batch_seeds: 10
