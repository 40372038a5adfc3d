"""A toy roomflow stage plugin (tests only)."""
