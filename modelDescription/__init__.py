"""Source model descriptions of the vsensor FMUs (package data)."""
