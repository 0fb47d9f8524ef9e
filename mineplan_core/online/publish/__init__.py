"""Publication: movement authorities, why trains wait, what changed, the replay files."""
