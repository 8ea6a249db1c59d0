# The recurrent-SAC issue's design choices, on PointGoal (50k steps, 1 seed, the pointgoal study's
# protocol), against rsac's defaults in experiments/pointgoal.yaml (one critic encoder shared by the twin
# critics, segments of 64 steps, i.e. whole 50-step episodes, 8 segments an update):
# one encoder per critic; windows of 16 steps with 16 steps of burn-in; 16 segments an update.
name: rsac_design
steps: 50000
eval_every: 2000
seeds: 1
# context_squash: tanh, what these runs ran with (auto is none for rsac since the cheetah-vel row)
base: {algo: rsac, context_squash: tanh, eval_episodes: 20, checkpoint_every: 10000}
envs: [lcsac/PointGoal-v0]
variants:
  rsac-separate-critic-encoders: {critic_encoder: separate}
  rsac-segments-16-burn-in-16: {segment_length: 16, burn_in: 16}
  rsac-16-segments: {segment_batch_size: 16}
scale: 1.0
