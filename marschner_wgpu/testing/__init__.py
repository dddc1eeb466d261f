"""Image-regression helpers (filled in by the testing work)."""
