"""Accuracy, shadows, equal-time and performance studies that write docs/."""
