"""Timing and feasibility of a reference: cable rates, actuator checks, time-optimal timing
(TOPP)."""
