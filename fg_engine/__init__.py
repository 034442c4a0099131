"""fg_engine package."""
