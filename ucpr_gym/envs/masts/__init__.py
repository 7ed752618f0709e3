"""The mast tasks ``UCPR-Masts-v0`` and ``UCPR-Masts-v1``, single and batched."""
