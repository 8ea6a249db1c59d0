# Issue 18, part 2 on the slow row: Meta-World reach with the object start fixed (nothing in the observation
# names the goal). With the state decoder's variance floored (state_var_floor, this screen's base) LC-SAC's
# context lives on reach, but SAC then collapses on it (seed 0: success 0.45 at 20k, 0 from 30k on, the
# policy's entropy falling to -5, return 270 at 40k). One lever at a time against that, 50k steps, seed 0,
# the suite's protocol (20 evaluation episodes every 10k); the base is LC-SAC seed 0 of suite/reach_fixed.yaml
# (the same configuration) and SAC and the oracle come from there too, read at 50k.
name: reach_levers
steps: 50000
eval_every: 10000
seeds: 1
# the defaults these runs were made with, before standardized targets and the LayerNorm critic became them
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 10000, state_targets: raw, critic_layer_norm: "false"}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  encoder-ema: {encoder_ema: 0.002}        # SAC sees a slowly moving encoder's contexts, not a jump per burst
  critic-layer-norm: {critic_layer_norm: true}  # RLPD's and BRO's stable critic
  # the offline screen (scripts/encoder_screen.py on LC-SAC's D_c at 25k): with raw state targets the reward is
  # not learned at all (loss 11.8, MAE 2.96); standardized, it is (0.7), but a tanh context then saturates
  # within 500 updates unless the encoder lr is 3x smaller or there is no squash
  std-lr1e-3: {state_targets: standardized, encoder_lr: 0.001}
  std-no-squash: {state_targets: standardized, context_squash: none}
  # on top of the best so far (std-lr1e-3: reward learned, context alive, entropy still falls to -4.5 by 40k,
  # 0.05 at 10k against SAC's 2.4): a tuned alpha, a noisy (bottlenecked) context as PEARL's, the LayerNorm critic
  std-lr1e-3-autotune: {state_targets: standardized, encoder_lr: 0.001, autotune_alpha: true}
  std-lr1e-3-kl: {state_targets: standardized, encoder_lr: 0.001, context_type: probabilistic, beta_kl: 0.01}
  std-lr1e-3-ln: {state_targets: standardized, encoder_lr: 0.001, critic_layer_norm: true, seeds: 2}
  # the critic's loss grows 5-6x SAC's (80 against 12.5 at 50k) and Q runs above SAC's and the oracle's while the
  # return is lower: overestimation. Two ways to a context that is a steadier belief: decode only the window's own
  # rewards (not the next 30, which reward a context that predicts the behaviour policy), or carry the LSTM's state
  # from the episode start (the goal is fixed for the episode)
  std-lr1e-3-h0: {state_targets: standardized, encoder_lr: 0.001, decode_horizon: 0}
  # on std-lr1e-3's D_rl at 50k the TD error is 3x smaller (61 -> 20 past step 20 of the episode) when V(s', .)
  # takes c instead of c': the critic reads the small step-to-step change of c as noise. PEARL's one z for s, s'
  std-lr1e-3-current: {state_targets: standardized, encoder_lr: 0.001, bootstrap_context: current}
  std-lr1e-3-episode: {state_targets: standardized, encoder_lr: 0.001, context_mode: episode}
  # std-lr1e-3-ln costs PointGoal (seed 0: -14.92 against -9.10): is it the 3x slower encoder? (seeds 0 and 1)
  std-ln: {state_targets: standardized, critic_layer_norm: true, seeds: 2}
  # SAC's second seed, and is it the LayerNorm critic alone? SAC with it (seeds 0 and 1)
  SAC: {algo: sac, seeds: [1]}
  SAC-ln: {algo: sac, critic_layer_norm: true, seeds: 2}
