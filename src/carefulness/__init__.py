"""carefulness."""
