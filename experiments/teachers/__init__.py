"""The research tactic teachers (superseded; none produced the shipped network): experiments/README.md."""
