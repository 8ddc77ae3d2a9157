"""Ilie-Welch 2012 PTZ network planner and the other papers' policies."""
