"""SBX (Stable Baselines Jax) as a second training framework: what its runs need beyond the SB3
code they share (the vector envs, callbacks, run folders and loaders are SB3's, SBX being
SB3's API on JAX). Part of the ``jax`` extra: its modules import sbx (and so jax and flax)."""
