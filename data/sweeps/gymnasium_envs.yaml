name: gymnasium_envs
description: >
  Both algorithms on Gymnasium's own fail-state worlds (aql.world.external): FrozenLake 8x8,
  deterministic, with the paper's rewards (reward_schedule 100 at the goal, -100 in a hole, 0
  otherwise); three 8x8 maps drawn by generate_random_map from seeds 0, 1 and 2 (the first
  three seeds), the same rewards; the 8x8 map slippery (the intended move with probability
  1/3, each perpendicular one with 1/3); and CliffWalking, whose cliff gives -100 and puts the
  agent back on the start without ending the episode (METHOD.md #3's alternative reading: the
  spec applies it to CliffWalking by itself, aql.runs.spec). The paper's 500 episodes and
  hyperparameters, 100 seeds, METHOD.md's default readings, #4's alternative (QN also
  updated on a fail move), and #4's with #10's (the greedy run over QN): the accelerated reading
  the inference's joint posterior favours (notebooks/inference.ipynb). In the slippery lake one greedy run succeeds or fails by chance, so
  20 follow each episode there (METHOD.md #20; that map's own options): their share reaching
  the goal has a standard error of at most 0.5 / sqrt(20) = 0.11 per episode and seed, 0.011 for
  the mean over 100 seeds. Run by notebooks/gymnasium_envs.ipynb into build/sweeps/.
maps:
  - {gym: {id: FrozenLake-v1, name: frozen_lake_8x8,
           kwargs: {map_name: 8x8, reward_schedule: [100, -100, 0]}}}
  - {gym: {id: FrozenLake-v1, name: frozen_lake_random_0,
           kwargs: {random_map_seed: 0, size: 8, reward_schedule: [100, -100, 0]}}}
  - {gym: {id: FrozenLake-v1, name: frozen_lake_random_1,
           kwargs: {random_map_seed: 1, size: 8, reward_schedule: [100, -100, 0]}}}
  - {gym: {id: FrozenLake-v1, name: frozen_lake_random_2,
           kwargs: {random_map_seed: 2, size: 8, reward_schedule: [100, -100, 0]}}}
  - gym: {id: FrozenLake-v1, name: frozen_lake_8x8_slippery,
          kwargs: {map_name: 8x8, is_slippery: true, reward_schedule: [100, -100, 0]}}
    options: {greedy_rollouts: 20}
  - {gym: {id: CliffWalking-v1, name: cliff_walking}}
algorithms: [ql, aql]
seeds: 0-99
root_seed: 2008
episodes: 500
readings:
  - {name: "default readings"}
  - {name: "METHOD.md #4 alternative (QN also updated on a fail move)", q_normal_on_fail: true}
  - {name: "METHOD.md #4 and #10 alternatives (QN also updated on a fail move, greedy run over QN)",
     q_normal_on_fail: true, greedy_values: normal}
record_episodes: [greedy_steps, greedy_end, greedy_success, greedy_mean_steps, outcome,
                  train_steps, train_fails]
batch_seeds: 25
