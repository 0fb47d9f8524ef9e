"""One re-planning cycle: the railway's state as a model, commitments, pins, warm start."""
