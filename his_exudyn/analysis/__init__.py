"""Analyses over one model: the coupled state space, linearisation, modes."""
