"""Results: a solved vector as timetables, the validator, KPIs and the output files."""
