name: map_ensemble
description: >
  240 maps drawn from what the paper's text fixes (aql.world.mapgen: 60 from each of its four
  families), both algorithms, the readings that matter most on the reconstruction
  (notebooks/readings.ipynb), 50 seeds per map and reading. Too large for make reproduce:
  make study-map-ensemble runs it; its per-run table (data/sweeps/map_ensemble.parquet) is
  committed and read by notebooks/map_ensemble.ipynb and notebooks/inference.ipynb.
maps:
  - {generate: {count: 60, root_seed: 2008, families: [scattered, walls, mixed, anywhere]}}
algorithms: [ql, aql]
seeds: 0-49
root_seed: 2008
readings:
  - {name: "default readings"}
  - {name: "#3 a fail state does not end the episode", fail_ends_episode: false}
  - {name: "#4 QN also updated on a fail move", q_normal_on_fail: true}
  - {name: "#3 and #4", fail_ends_episode: false, q_normal_on_fail: true}
  - {name: "#9 1,000 training steps count as a failure", max_steps: 1000, max_steps_is_failure: true}
  - {name: "#10 greedy run over QN", greedy_values: normal}
batch_seeds: 25
