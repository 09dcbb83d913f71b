"""Offline analysis: Tacview ACMI export (:mod:`bvr_nodes.analysis.acmi`), plots, tables."""
