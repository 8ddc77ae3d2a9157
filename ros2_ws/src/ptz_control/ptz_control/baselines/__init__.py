"""Baseline policies every claim is compared against: fixed views and the rule-based baselines."""
