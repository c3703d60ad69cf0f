"""Studies over many designs (Monte-Carlo)."""
