"""Plots and animations (matplotlib, imported inside the functions)."""
