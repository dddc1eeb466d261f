"""pytest plugin: golden fixture and --regenerate-goldens (placeholder)."""
