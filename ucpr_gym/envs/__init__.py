"""Gymnasium environments of the UCPR (registered on ``import ucpr_gym``)."""
