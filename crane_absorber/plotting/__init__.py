"""Figures (matplotlib, Agg backend chosen here once)."""
