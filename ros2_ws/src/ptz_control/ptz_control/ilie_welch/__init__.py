"""The Ilie & Welch 2012 planner, a module per algorithm of the paper (docs/ARCHITECTURE.md)."""
