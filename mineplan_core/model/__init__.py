"""The model: scenario -> network -> legs -> time-space network -> formulation."""
