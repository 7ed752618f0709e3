"""``ucpr evaluate``: trained models and every scripted baseline on the same held-out seeds."""
