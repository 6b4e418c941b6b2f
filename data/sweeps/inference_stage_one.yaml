name: inference_stage_one
description: >
  Stage one of the inference (aql.analysis.inference, notebooks/inference.ipynb): Q-learning on
  1,000 maps drawn from what the paper's text fixes (aql.world.mapgen: 250 from each of its four
  families; the first 60 of each are the map ensemble's), under every reading that can change
  Q-learning (METHOD.md #3, a fail state ends the episode or not; #9, a safety cut at 10,000
  training steps that truncates without blame, or 1,000 steps that count as a failure), 24 seeds
  each: 96,000 runs. Q-learning's likelihood of every (map, reading) cell comes from here; the
  maps where it is above 0 under some observation set go to stage two
  (data/sweeps/inference_stage_two_*.yaml). make study-inference runs it; the per-run table
  data/sweeps/inference_stage_one.parquet is committed.
maps:
  - {generate: {count: 250, root_seed: 2008, families: [scattered, walls, mixed, anywhere]}}
algorithms: [ql]
seeds: 0-23
root_seed: 2008
readings:
  - {name: "#9 no step limit counts (a safety cut at 10,000 steps)", max_steps: 10000}
  - {name: "#9 1,000 training steps count as a failure", max_steps: 1000, max_steps_is_failure: true}
options:
  fail_ends_episode: [true, false]
batch_seeds: 24
