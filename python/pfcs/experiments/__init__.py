"""The paper's experiments, runnable end to end (`pfcs reproduce`, `pfcs demo`)."""
