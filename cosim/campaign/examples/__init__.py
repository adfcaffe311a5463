"""Example campaign specs (data only)."""
