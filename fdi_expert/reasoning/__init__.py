"""Fuzzification, the Bayesian network (pgmpy, for building and checking) and the compiled engine."""
