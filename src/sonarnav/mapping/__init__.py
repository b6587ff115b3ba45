"""Mapping: the certainty grid of chapter 3 (voting and de-voting) and map quality."""
