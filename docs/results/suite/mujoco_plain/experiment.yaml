# The hidden-task suite (issue 18), its control: plain MuJoCo, where nothing is hidden. The paper's
# Fig. 5 claim is that the context costs nothing there (target: LC-SAC >= 0.9 x SAC).
name: suite_mujoco_plain
steps: 200000
eval_every: 10000
seeds: 5   # HalfCheetah-v5 ran seeds 0-4 (bimodal: 3 seeds could not tell 0.77x from level); Hopper-v5 seeds 0-2
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 10, checkpoint_every: 25000}
envs: [HalfCheetah-v5, Hopper-v5]
variants:
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  # screen 10's hinge on the tanh's input: seeds 0 and 4 of LC-SAC end with `saturated` 0.66 and 0.60 (the suite's
  # limit 0.5): does the hinge keep HalfCheetah's context live at no cost? (seed 4, HalfCheetah-v5 only)
  LC-SAC-presquash-1: {algo: lcsac, beta_presquash: 1.0, seeds: [4]}
scale: 1.0
