"""Comparison layer: metrics, paper reproduction tables, reports."""
