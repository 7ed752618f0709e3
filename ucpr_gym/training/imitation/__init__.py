"""Imitation of a scripted expert: rollouts, behaviour cloning and DAgger."""
