"""A trained agent: evaluation by the paper's protocol, acting step by step, export, rollouts."""
