# Issue 18: cheetah-vel's context saturates with today's defaults (seed 1: `saturated` 0.51 at 100k, 0.60 at
# 300k; the suite asks for < 0.5) while it tracks the target (velocity slope 1.05). beta_presquash puts
# E[max(|z| - 2, 0)^2] on the tanh's input so entries stay off its flat ends. Seed 1, 100k, read against the
# suite's LC-SAC seed 1 (screens/critic_norm_vel.yaml's ln-first) at the same steps. (An L2 form, E[z^2] at
# 0.1, shrank context_std from 0.25 to 0.06 by 50k: the decoders rescale; so the hinge.)
name: presquash_vel
steps: 100000
eval_every: 10000
seeds: [1]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  presquash-1: {beta_presquash: 1.0}
  presquash-0.1: {beta_presquash: 0.1}
