# Issue 18: cheetah-vel's context saturates with today's defaults (seed 1: `saturated` 0.51 at 100k, 0.60 at
# 300k; the suite asks for < 0.5) while it tracks the target (velocity slope 1.05). beta_presquash puts
# E[max(|z| - 2, 0)^2] on the tanh's input so entries stay off its flat ends. Seed 1, read against the
# suite's LC-SAC seed 1 (screens/critic_norm_vel.yaml's ln-first) at the same steps. (An L2 form, E[z^2] at
# 0.1, shrank context_std from 0.23 to 0.06 by 50k: the decoders rescale; so the hinge.) At 100k the hinge at
# 1 kept `saturated` at 0 (the defaults 0.42-0.51) with context_std 0.25-0.29, and neither run had learned to
# run yet (-306 against -248, both near standing still's -300): so it goes on to the row's 300k.
name: presquash_vel
steps: 300000
eval_every: 10000
seeds: [1]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  presquash-1: {beta_presquash: 1.0}
