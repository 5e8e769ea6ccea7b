"""underactuated."""
